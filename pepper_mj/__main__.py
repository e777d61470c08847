"""``python -m pepper_mj`` is the ``pepper-mj`` command."""

import sys

from pepper_mj.cli import main

sys.exit(main())
