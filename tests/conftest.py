"""Test-wide setup: offscreen rendering before anything imports mujoco; hypothesis keeps no example
database and its other files outside the checkout, so no test writes into the checkout while
another (tests/test_docs.py) checks it is untouched (the suite runs on every core). The commands the
signal tests start get a terminal's signal dispositions, however the suite itself was started."""

import os
import signal
import tempfile

from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

os.environ.setdefault("MUJOCO_GL", "egl")
set_hypothesis_home_dir(tempfile.mkdtemp(prefix="hypothesis_"))
settings.register_profile("checkout-untouched", database=None)
settings.load_profile("checkout-untouched")

# A suite started in the background of a script ignores SIGINT, one under nohup SIGHUP, and every
# command it starts inherits that and rightly keeps ignoring them (pepper_mj.interrupts): the signal
# tests are of a run started in a terminal, so the suite starts its commands with a terminal's defaults.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
if signal.getsignal(signal.SIGHUP) is signal.SIG_IGN:
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
