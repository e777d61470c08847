"""One compute thread per process: on two cores, more threads make small-matrix work slower."""

from __future__ import annotations

import numpy as np
from threadpoolctl import threadpool_limits

_done = False


def single_thread() -> None:
    """Limit torch and numpy's BLAS to one thread each (run seeds in parallel instead)."""
    global _done
    if _done:
        return
    import torch

    torch.set_num_threads(1)
    threadpool_limits(limits=1)
    _warm_up_openblas()
    _done = True


def _warm_up_openblas() -> None:
    """One 300 x 300 float32 product (about 1 ms), which makes the small ones after it twice as fast.

    Measured on the project's machine (numpy's OpenBLAS 0.3.31, Haswell kernels,
    one thread): a process's 256 x 200 x 100 products, the learner's largest,
    take 450 us until it has run one product with an inner or output size of
    about 300 or more, and 240 us from then on; the same kernel runs in both
    cases (perf), so it is where OpenBLAS's packing buffers land, not the
    arithmetic. ``benchmarks/train_speed.py`` measures both in fresh processes.
    """

    a = np.ones((300, 300), dtype=np.float32)
    a @ a
