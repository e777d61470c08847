"""Pepper's numbers and the paper's numbers, each in one place.

Pepper figures come from the public URDF kinematics (ros-naoqi
``pepper_description``) and the NAOqi 2.5/2.9 documentation; the sources are
listed in ``assets/pepper_mjcf/README.md``. Paper figures are from Tseng & Lin,
Sections III.B-D and IV.B. Angles are degrees unless the name says ``_RAD``.
"""

from __future__ import annotations

import math

# --- Pepper: head joints (NAOqi signs: positive yaw = left, positive pitch = down)
HEAD_YAW_LIMIT_RAD = 2.08567
HEAD_YAW_MAX_SPEED_RAD_S = 7.33998
HEAD_PITCH_MIN_RAD = -0.706858  # looking up
HEAD_PITCH_MAX_RAD = 0.637045  # looking down
HEAD_PITCH_MAX_SPEED_RAD_S = 9.22756
HEAD_YAW_AXIS_HEIGHT_M = 0.99
HEAD_JOINT_MAX_TORQUE_NM = 5.428  # ALMotion.getLimits' fourth value for HeadYaw and HeadPitch
HEAD_SPEED_FRACTION = 0.15  # fractionMaxSpeed of the head steps, on the robot and in MuJoCo

# --- Pepper: top camera (OV5640)
CAMERA_OFFSET_IN_HEAD_M = (0.0868, 0.0, 0.1631)
CAMERA_HEIGHT_M = 1.15
CAMERA_RESOLUTION = (640, 480)
CAMERA_HFOV_DEG = 56.3
CAMERA_VFOV_DEG = 43.7

FACE_DETECTION_MAX_TURN_DEG = 70.0  # a face turned further from the camera is not detected (frontal detector)
FACE_DETECTION_IMAGE_WIDTH_PX = 320  # ALFaceDetection works on the top camera's QVGA image
FACE_DETECTION_MIN_PX = 20.0  # assumed: the smallest face width the detector finds (docs/camera.md)
FACE_WIDTH_M = 0.15  # a face's width (about the bizygomatic breadth of an adult)
PEOPLE_PERCEPTION_MAX_RANGE_M = 3.5  # ALPeoplePerception's default maximum detection range

# --- Pepper: front sonar
SONAR_HEIGHT_M = 0.23
SONAR_FORWARD_M = 0.225  # in front of the base's axis
SONAR_TILT_UP_DEG = 18.5
SONAR_CONE_DEG = 60.0
SONAR_MIN_RANGE_M = 0.15
SONAR_MAX_RANGE_M = 2.5  # "operational" range
SONAR_TOO_CLOSE_READING_M = 0.3  # what an object closer than the minimum reads
SONAR_NORMALISER_M = 3.0  # d = clip(r / 3.0, 0, 1); nothing in range reads d = 1
SONAR_NOTHING_READING_M = 5.0  # what the sonar memory key holds when nothing is in range

# --- Pepper: base rotation
BASE_ANGULAR_SPEED_DEFAULT_RAD_S = 1.0
BASE_ANGULAR_SPEED_MAX_RAD_S = 2.0

# --- Pepper: sound localisation and engagement
SOUND_PERIOD_S = 0.17
ENGAGEMENT_ZONE_1_M = 1.5
ENGAGEMENT_ZONE_2_M = 2.5

# --- Paper: the panorama (Section III.B.1)
PANORAMA_WIDTH_DEG = 360.0
PANORAMA_HEIGHT_DEG = 135.0
VIEW_REFERENCE_Y_DEG = 65.0  # mu_y when looking straight ahead
VIEW_WIDTH_DEG = 55.7
VIEW_HEIGHT_DEG = 43.7
OFFSET_NORMALISER_X_DEG = 56.0  # Eq. 1-2 denominators
OFFSET_NORMALISER_Y_DEG = 44.0
PAPER_HEAD_YAW_LIMIT_DEG = 90.0  # the paper restricts the head to +-90 (Eq. 3)
BODY_TURN_LIMIT_DEG = 180.0  # Eq. 3
INTERACTION_DISTANCE = 0.5  # normalised sonar d (= 1.5 m)
MAX_EPISODE_STEPS = 300

# --- Paper: Table V, the best network's test results (percent): scenarios 1-5, total, positive reward rate
PAPER_TABLE_V = ((93.0, 92.0, 92.0, 82.0, 100.0), 91.8, 90.5)

# --- What one scene may hold (the MuJoCo scene's slots; every world keeps to them, so a scene runs in both)
MAX_PEOPLE = 4
MAX_SOUNDS = 2
MAX_OBSTACLES = 4

# --- People (anthropometry shared by the panorama projection and the 3-D figures)
FACE_HEIGHT_FRACTION = 0.93  # face centre height / stature
BODY_HEIGHT_FRACTION = 0.60  # torso centre height / stature
BODY_DETECTION_BAND = 0.10
"""A person detector finds the body while the middle of the torso, within this fraction of stature
of its centre, is in view; when the image edge cuts that band, the body is reported at the edge."""


def rad(deg: float) -> float:
    """Degrees to radians: the one conversion at the MuJoCo and NAOqi boundaries."""
    return deg * (math.pi / 180.0)


def deg(rad_: float) -> float:
    """Radians to degrees."""
    return rad_ * (180.0 / math.pi)


def wrap_deg(angle: float) -> float:
    """Wrap an angle to [-180, 180)."""
    return (angle + 180.0) % 360.0 - 180.0
