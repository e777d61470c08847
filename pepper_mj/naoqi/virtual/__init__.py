"""A virtual Pepper: NAOqi's services on a qi standalone session, backed by the MuJoCo simulator.

* :mod:`~pepper_mj.naoqi.virtual.staging`: which scene is shown and how each one is judged;
* :mod:`~pepper_mj.naoqi.virtual.robot`: the physics thread, ALMemory and motion;
* :mod:`~pepper_mj.naoqi.virtual.services`: NAOqi's API over them, and ``serve``.
"""

from pepper_mj.naoqi.virtual.robot import VirtualPepper
from pepper_mj.naoqi.virtual.services import serve, services
from pepper_mj.naoqi.virtual.staging import VirtualConfig, episode_summary

__all__ = ["VirtualConfig", "VirtualPepper", "episode_summary", "serve", "services"]
