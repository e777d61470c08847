"""What Pepper's head camera sees of the scene's people: a face and a body, as a detector reports them.

A face is seen when it is in the camera's frustum, wide enough in the
detector's image (with ``SimConfig.camera_range``, docs/camera.md), turned to
the camera closely enough for a frontal detector, and not occluded (a ray);
a body at its torso's centre, or at the image edge while the edge cuts the
middle of the torso (``pepper.BODY_DETECTION_BAND``), within
ALPeoplePerception's range. Of several people, the nearest is reported.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from pepper_mj import pepper
from pepper_mj.observation import Angles
from pepper_mj.scenes.people import Person
from pepper_mj.sensors import body_in_range, camera_angles, face_resolved, horizontal_fov_deg, in_frustum, line_of_sight
from pepper_mj.worlds.mjcf import RAY_GROUPS, PersonSlot, mujoco
from pepper_mj.worlds.sim_config import SimConfig

TORSO_OFFSETS = tuple(sorted(np.linspace(-pepper.BODY_DETECTION_BAND, pepper.BODY_DETECTION_BAND, 9).tolist(), key=abs))


class HeadCamera:
    """The top camera of ``model`` (its field of view) and what ``config`` lets its detectors find."""

    def __init__(self, model: mujoco.MjModel, config: SimConfig) -> None:
        self.model, self.config = model, config
        self.id = model.camera("CameraTop").id
        self._vfov = float(model.cam_fovy[self.id])
        width, height = model.cam_resolution[self.id]
        self._hfov = horizontal_fov_deg(self._vfov, width / height)

    def detections(self, d: mujoco.MjData, slots: Sequence[PersonSlot], people: Sequence[Person]
                   ) -> tuple[Angles | None, Angles | None, int | None]:
        """Camera angles (alpha, beta) in degrees of the face and body seen in ``d``, if any, and the
        index of their person (``slots`` show ``people``).

        Of several people, the nearest to the camera is reported (the paper's state holds one face
        and one body; the who-to-greet rule attends the nearest person in view).
        """
        m = self.model
        cam_pos, cam_mat = d.cam_xpos[self.id], d.cam_xmat[self.id]
        best: tuple[float, Angles | None, Angles | None, int] | None = None
        for i, slot in enumerate(slots):
            face_point, body_point = d.site_xpos[slot.face_site], d.site_xpos[slot.body_site]
            face = camera_angles(face_point, cam_pos, cam_mat)
            face_ok = (
                in_frustum(face, self._hfov, self._vfov)
                and self._large_enough(face_point, cam_pos, cam_mat)
                and self._faces_camera(d, slot.mocap, face_point, cam_pos)
                and line_of_sight(m, d, cam_pos, face_point, slot.body, RAY_GROUPS)
            )
            body = self._body_angles(d, slot, people[i].height_m, cam_pos, cam_mat)
            body_ok = body is not None
            if not (face_ok or body_ok):
                continue
            distance = float(np.linalg.norm((face_point if face_ok else body_point) - cam_pos))
            if best is None or distance < best[0]:
                best = (distance, face if face_ok else None, body if body_ok else None, i)
        return (None, None, None) if best is None else best[1:]

    def _large_enough(self, face_point: np.ndarray, cam_pos: np.ndarray, cam_mat: np.ndarray) -> bool:
        """The face is at least the detector's minimum width in its image (with ``camera_range``)."""
        depth = float(-(cam_mat.reshape(3, 3).T @ (face_point - cam_pos))[2])
        return not self.config.camera_range or face_resolved(depth, self._hfov, self.config.face_min_px)

    def _body_angles(self, d: mujoco.MjData, slot: PersonSlot, height_m: float, cam_pos: np.ndarray,
                     cam_mat: np.ndarray) -> Angles | None:
        """The body as a person detector reports it: the torso's centre; when the top or bottom edge
        of the image cuts the middle of the torso (``pepper.BODY_DETECTION_BAND``), the box of the part
        in view reaches that edge, so the body is reported there while some of that middle is in view
        and unoccluded (docs/paper-interpretation.md, close range)."""
        m = self.model
        centre = d.site_xpos[slot.body_site]
        angles = camera_angles(centre, cam_pos, cam_mat)
        if angles is None or (self.config.camera_range and not body_in_range(float(np.linalg.norm(centre - cam_pos)))):
            return None
        if in_frustum(angles, self._hfov, self._vfov):
            return angles if line_of_sight(m, d, cam_pos, centre, slot.body, RAY_GROUPS) else None
        edge = 0.5 * self._vfov * (1.0 - 1e-6)
        for offset in TORSO_OFFSETS:  # from the centre outwards, up and down the torso
            point = centre + np.array([0.0, 0.0, offset * height_m])
            seen = camera_angles(point, cam_pos, cam_mat)
            if in_frustum(seen, self._hfov, self._vfov) and line_of_sight(m, d, cam_pos, point, slot.body, RAY_GROUPS):
                return seen[0], min(max(angles[1], -edge), edge)
        return None

    def _faces_camera(self, d: mujoco.MjData, mocap: int, face_point: np.ndarray, cam_pos: np.ndarray) -> bool:
        w, _, _, z = d.mocap_quat[mocap]
        yaw = 2.0 * math.atan2(z, w)
        to_camera = math.atan2(cam_pos[1] - face_point[1], cam_pos[0] - face_point[0])
        return abs(pepper.wrap_deg(math.degrees(to_camera - yaw))) <= self.config.face_max_turn_deg
