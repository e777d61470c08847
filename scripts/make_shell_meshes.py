"""Generate Pepper's shell meshes and their mass properties with trimesh.

The base skirt with the legs, the torso and the head are bodies of revolution
on Pepper: each is lathed here from a (radius, height) profile sized to the
public dimensions in assets/pepper_mjcf/README.md (1.21 m tall, 0.48 m wide at
the base, the sonar window 0.23 m up on the skirt's front, the top camera just
outside the head's front). The meshes go to assets/pepper_mjcf/meshes/*.obj;
each shell's mass and inertia (solid at the model's 300 kg/m^3) are computed
by trimesh and written into the ``<inertial>`` line that follows the
``<!-- shell:NAME -->`` marker in pepper.xml, so the physics uses trimesh's
numbers. tests/test_mujoco.py checks that the two stay in step.

    .venv/bin/python scripts/make_shell_meshes.py
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import trimesh

FOLDER = Path(__file__).resolve().parents[1] / "assets" / "pepper_mjcf"
DENSITY_KG_M3 = 300.0
SECTIONS = 40

# (radius, height) in metres in the frame of the body that carries the shell, from the axis
# (radius 0) at the bottom round to the axis at the top
PROFILES = {
    "base": [  # base_footprint frame: the flared skirt narrowing into the leg, up to the hip
        (0.0, 0.0), (0.226, 0.0), (0.236, 0.015), (0.236, 0.08), (0.230, 0.17), (0.222, 0.23),
        (0.205, 0.30), (0.172, 0.38), (0.140, 0.46), (0.118, 0.54), (0.104, 0.60), (0.080, 0.645), (0.0, 0.65),
    ],
    "torso": [  # torso frame (axis 0.02 m behind the origin): waist, chest behind the tablet, shoulders, neck
        (0.0, -0.10), (0.085, -0.095), (0.110, -0.05), (0.120, 0.02), (0.122, 0.12), (0.120, 0.18),
        (0.106, 0.235), (0.072, 0.275), (0.036, 0.292), (0.0, 0.296),
    ],
    "head": [  # HeadPitchLink frame: chin, cheeks, the camera's front just inside 0.0868 m, crown
        (0.0, 0.035), (0.050, 0.040), (0.075, 0.060), (0.090, 0.100), (0.090, 0.130), (0.085, 0.160),
        (0.075, 0.190), (0.055, 0.215), (0.025, 0.228), (0.0, 0.230),
    ],
}
AXIS_OFFSET = {"base": (0.0, 0.0, 0.0), "torso": (-0.02, 0.0, 0.0), "head": (0.0, 0.0, 0.0)}


def shell(name: str) -> trimesh.Trimesh:
    """The lathed shell ``name`` in its body's frame."""
    mesh = trimesh.creation.revolve(np.array(PROFILES[name]), sections=SECTIONS)
    mesh.apply_translation(AXIS_OFFSET[name])
    assert mesh.is_watertight and mesh.is_volume, name
    return mesh


def inertial_xml(mesh: trimesh.Trimesh) -> str:
    """MJCF ``<inertial>`` of a solid shell: its centre of mass, mass and full inertia about the centre."""
    props = trimesh.Trimesh(mesh.vertices, mesh.faces)
    props.density = DENSITY_KG_M3
    i = props.moment_inertia
    pos = " ".join(f"{v:.6g}" for v in props.center_mass)
    full = " ".join(f"{v:.6g}" for v in (i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]))
    return f'<inertial pos="{pos}" mass="{props.mass:.6g}" fullinertia="{full}"/>'


def main() -> int:
    (FOLDER / "meshes").mkdir(exist_ok=True)
    xml_path = FOLDER / "pepper.xml"
    xml = xml_path.read_text()
    for name in PROFILES:
        mesh = shell(name)
        mesh.export(FOLDER / "meshes" / f"{name}_shell.obj", file_type="obj")
        line = inertial_xml(mesh)
        xml, count = re.subn(rf"(<!-- shell:{name} -->\s*)<inertial [^>]*/>", rf"\g<1>{line}", xml)
        if count != 1:
            print(f"pepper.xml needs one '<!-- shell:{name} -->' marker before an <inertial/>", file=sys.stderr)
            return 1
        print(f"{name}: {len(mesh.faces)} triangles, {line}")
    xml_path.write_text(xml)
    return 0


if __name__ == "__main__":
    sys.exit(main())
