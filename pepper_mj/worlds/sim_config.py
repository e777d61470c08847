"""The simulated robot's physical parameters: its hearing, servos and camera (a scene file's
``[scene.sensors]`` and the MuJoCo world's ``sim`` table)."""

from __future__ import annotations

from dataclasses import dataclass, field

from pepper_mj import pepper, settings
from pepper_mj.hearing import HEARINGS, AcousticModel, Room
from pepper_mj.sensors import SoundModel


@dataclass(frozen=True)
class SimConfig:
    """The simulated robot's physical parameters."""

    sound: SoundModel = field(default_factory=SoundModel)
    hearing: str = "model"
    """``model``: each reading's error drawn from ``sound``; ``acoustic``: the microphones in ``room``."""
    acoustic: AcousticModel = field(default_factory=AcousticModel)
    room: Room = field(default_factory=Room)
    """The room a scene without its own stands in (acoustic hearing; default the free field)."""
    base_speed_rad_s: float = settings.knob(pepper.BASE_ANGULAR_SPEED_DEFAULT_RAD_S, above=0.0,
                                            high=pepper.BASE_ANGULAR_SPEED_MAX_RAD_S)
    """Base rotation speed (ALMotion's default 1 rad/s)."""
    head_speed_fraction: float = settings.knob(pepper.HEAD_SPEED_FRACTION, above=0.0, high=1.0)
    """Head speed as a fraction of the joints' maximum (as ALMotion.setAngles' fractionMaxSpeed)."""
    settle_tolerance_deg: float = settings.knob(0.3, above=0.0)
    """A motion ends when every servo is this close to its target and nearly still."""
    face_max_turn_deg: float = settings.knob(pepper.FACE_DETECTION_MAX_TURN_DEG, above=0.0, high=180.0)
    """A face turned further than this from the camera is not detected (frontal face detector)."""
    camera_range: bool = True
    """Faces only when ``face_min_px`` wide in ALFaceDetection's image, bodies within ALPeoplePerception's
    3.5 m (off: the paper's camera, which sees both at any distance)."""
    face_min_px: float = settings.knob(pepper.FACE_DETECTION_MIN_PX, above=0.0)

    def __post_init__(self) -> None:
        settings.check(self)
        if self.hearing not in HEARINGS:
            raise ValueError(f"unknown hearing {self.hearing!r}: use one of {', '.join(HEARINGS)}")
