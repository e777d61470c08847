"""``pepper-mj`` and ``python -m pepper_mj``: the command's entry.

The signals that end a run are held from here, before the program loads
(:mod:`pepper_mj.interrupts`), so one that comes while it loads is not lost:
``robot run`` still gives the robot back and writes its summary.
"""

import sys

from pepper_mj import interrupts


def main() -> int:
    held = interrupts.hold()
    from pepper_mj.cli import main as command  # the program loads while the signals are held

    return command(held=held)


if __name__ == "__main__":
    sys.exit(main())
