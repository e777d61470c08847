"""Test-wide setup: offscreen rendering before anything imports mujoco; hypothesis keeps no example
database and its other files outside the checkout, so no test writes into the checkout while
another (tests/test_docs.py) checks it is untouched (the suite runs on every core)."""

import os
import tempfile

from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

os.environ.setdefault("MUJOCO_GL", "egl")
set_hypothesis_home_dir(tempfile.mkdtemp(prefix="hypothesis_"))
settings.register_profile("checkout-untouched", database=None)
settings.load_profile("checkout-untouched")
