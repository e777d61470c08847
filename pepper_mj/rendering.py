"""Offscreen rendering: a check that fails in one line, before any work, where it cannot work."""

from __future__ import annotations

import os
import warnings

PROBE_MODEL = "<mujoco><worldbody><geom size='0.1'/></worldbody></mujoco>"
HOW = ("set MUJOCO_GL=egl (Mesa's libEGL) or MUJOCO_GL=osmesa (libosmesa6); on Debian "
       "scripts/system-packages.sh installs both")


def check_mujoco(render: bool) -> None:
    """MuJoCo imports (``MUJOCO_GL`` is valid) and, if ``render``, draws an 8x8 frame offscreen; a
    ``ValueError`` naming the backend and the fix otherwise."""
    backend = os.environ.get("MUJOCO_GL", "")
    with warnings.catch_warnings():  # glfw warns on stderr as it fails; the error below says it once
        warnings.simplefilter("ignore")
        _probe(render, backend)


def _probe(render: bool, backend: str) -> None:
    try:
        import mujoco

        if render:
            model = mujoco.MjModel.from_xml_string(PROBE_MODEL)
            renderer = mujoco.Renderer(model, 8, 8)
            try:
                renderer.update_scene(mujoco.MjData(model))
                renderer.render()
            finally:
                renderer.close()
    except Exception as err:  # noqa: BLE001  (GL back-ends fail with many exception types)
        reason = " ".join(str(err).split()) or type(err).__name__
        raise ValueError(f"MuJoCo cannot render offscreen with MUJOCO_GL={backend!r} ({reason[:160]}); {HOW}") from None
