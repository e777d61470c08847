"""Test-wide setup: offscreen rendering before anything imports mujoco; hypothesis keeps no example
database, so no test writes into the checkout while another (tests/test_docs.py) checks it is
untouched (the suite runs on every core)."""

import os

from hypothesis import settings

os.environ.setdefault("MUJOCO_GL", "egl")
settings.register_profile("checkout-untouched", database=None)
settings.load_profile("checkout-untouched")
