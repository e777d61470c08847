"""One compute thread per process: on two cores, more threads make small-matrix work slower."""

from __future__ import annotations

_done = False


def single_thread() -> None:
    """Limit torch and numpy's BLAS to one thread each (run seeds in parallel instead)."""
    global _done
    if _done:
        return
    import torch
    from threadpoolctl import threadpool_limits

    torch.set_num_threads(1)
    threadpool_limits(limits=1)
    _done = True
