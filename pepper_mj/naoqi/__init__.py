"""The robot side: the Robot protocol, the qi backend, the control loop, and a virtual Pepper."""
