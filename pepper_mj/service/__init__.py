"""The robot in continuous service, once: the Robot protocol, the clocks, and the loop that drives
any robot with a policy (a Pepper over qi, the MuJoCo world's episodes, a hall)."""
