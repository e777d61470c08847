"""The learning side of pepper_mj: Double DQN agent, replay buffer, trainer, configs."""
