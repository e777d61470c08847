"""NAOqi's names: memory keys, joint groups and postures, shared by the bridge and the virtual robot."""

from __future__ import annotations

SOUND_LOCATED = "ALSoundLocalization/SoundLocated"
FACE_DETECTED = "FaceDetected"
PEOPLE_DETECTED = "PeoplePerception/PeopleDetected"
SONAR_FRONT = "Device/SubDeviceList/Platform/Front/Sonar/Sensor/Value"
SPEECH_DETECTED = "SpeechDetected"  # ALSpeechRecognition: 1 while it hears a voice, 0 after (the voice cue)
MOVE_FAILED = "ALMotion/MoveFailed"
ROBOT_HAS_FALLEN = "robotHasFallen"
PERCEPT_KEYS = (SOUND_LOCATED, FACE_DETECTED, PEOPLE_DETECTED, SONAR_FRONT, SPEECH_DETECTED)
HALT_KEYS = (MOVE_FAILED, ROBOT_HAS_FALLEN)

# The extractors a client subscribes to so that the keys above are written (ALSonar before NAOqi 2.9).
EXTRACTORS = ("ALSoundLocalization", "ALFaceDetection", "ALPeoplePerception", "ALSonar", "ALSpeechRecognition")

# pepper_mj's own keys on the virtual robot (a real robot has none of these).
SAID = "PepperMJ/Said"  # every text said, in order: how a client sees that an interaction happened
EPISODES = "PepperMJ/Episodes"  # one record per staged scene that ended

HEAD_JOINTS = ("HeadYaw", "HeadPitch")
STAND_POSTURES = ("StandInit", "Stand", "StandZero")
LIFE_STATES = ("solitary", "interactive", "disabled", "safeguard")
