"""Where independent pieces of work run: in this process, on a local process pool, or on Ray.

Sweeps (one training run per task) and sharded evaluations (one block of
episodes per task) hand their tasks to an engine and collect the results as
they finish; results carry their own keys, so nothing depends on the order
in which they come back.

* ``serial``: one after the other, here.
* ``local`` (the default for sweeps): a process pool on this machine, one
  process per worker, each with one torch/BLAS thread.
* ``ray``: Ray tasks of one CPU each, on a local Ray instance started here
  (``--workers`` CPUs) or on the cluster at ``--address``. A task whose worker
  dies is retried (``max_retries``); tasks are written so that a retry
  resumes instead of redoing or duplicating work. Workers import
  ``pepper_mj`` from their own Python environment, so every node needs the
  same install (docs/cluster.md).
"""

from __future__ import annotations

import ctypes
import os
import signal
import socket
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from multiprocessing import get_context
from typing import Any
from urllib.parse import urlsplit

from pepper_mj.threads import single_thread

ENGINES = ("serial", "local", "ray")
ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
RAY_RETRIES = 3
CLUSTER_INSTALL = "pip install -c constraints.txt 'pepper_mj[cluster]'"


RAY_WAIT_S = 0.5
"""How long the driver waits on Ray at a time before it looks at its signals again."""
STOPPING = (signal.SIGTERM, signal.SIGHUP)
"""The signals that end a command while an engine works (Ctrl-C is Python's KeyboardInterrupt)."""
PR_SET_PDEATHSIG = 1


class Ended(Exception):
    """SIGTERM or SIGHUP reached the driver while an engine worked: the work stops, its workers with it."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"ended by {signal.Signals(signum).name}")
        self.signum = signum


def _one_thread_call(fn: Callable[[Any], Any], item: Any) -> Any:
    """Run ``fn(item)`` with one compute thread (the worker side of every engine)."""
    single_thread()
    return fn(item)


def _worker_started() -> None:
    """A local worker ends with its driver: the ending signals act as they would on any process (a worker
    spawned by ``pepper-mj`` held them, as the command does), Ctrl-C is the driver's to handle, and on
    Linux the kernel ends the worker if the driver dies first, however it dies."""
    for sig in STOPPING:
        signal.signal(sig, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
        if os.getppid() == 1:  # the driver was gone before the signal was asked for
            os._exit(1)


class Engine:
    """Runs ``fn`` over items; ``map_unordered`` yields ``fn(item)`` as each one finishes. Used as a context,
    it turns SIGTERM and SIGHUP into :class:`Ended` in the driver and stops its workers on any error."""

    name = "serial"

    def __init__(self, workers: int = 1) -> None:
        if workers < 1:
            raise ValueError(f"--workers must be at least 1, got {workers}")
        self.workers = workers
        self._previous: dict[int, Any] = {}

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[Any]:
        for item in items:
            yield fn(item)

    def close(self, now: bool = False) -> None:
        """Release the workers; ``now``: without waiting for the work they are doing."""

    def __enter__(self) -> Engine:
        if threading.current_thread() is threading.main_thread():
            for sig in STOPPING:
                if signal.getsignal(sig) is not signal.SIG_IGN:  # nohup's ignored SIGHUP stays ignored
                    self._previous[sig] = signal.signal(sig, _raise_ended)
        return self

    def __exit__(self, kind: type[BaseException] | None, *exc: object) -> None:
        try:
            self.close(now=kind is not None)
        finally:
            for sig, handler in self._previous.items():
                signal.signal(sig, handler)
            self._previous.clear()


def _raise_ended(signum: int, _frame: Any) -> None:
    raise Ended(signum)


class LocalEngine(Engine):
    """A process pool (spawned processes: no state inherited from the driver)."""

    name = "local"

    def __init__(self, workers: int) -> None:
        super().__init__(workers)
        self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"),
                                         initializer=_worker_started)

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[Any]:
        futures = [self._pool.submit(_one_thread_call, fn, item) for item in items]
        for future in as_completed(futures):
            yield future.result()

    def close(self, now: bool = False) -> None:
        if now:  # the pool would wait for the work in hand (an hour of a hall): its processes end now
            for process in list(getattr(self._pool, "_processes", {}).values()):
                process.terminate()
        self._pool.shutdown(wait=not now, cancel_futures=True)


class RayEngine(Engine):
    """Ray tasks of one CPU each; a local instance of ``workers`` CPUs, or the cluster at ``address``."""

    name = "ray"

    def __init__(self, workers: int, address: str | None = None, retries: int = RAY_RETRIES) -> None:
        super().__init__(workers)
        try:
            import ray
        except ImportError:
            raise ValueError(f"--engine ray needs Ray: {CLUSTER_INSTALL}") from None
        if address is not None:
            check_reachable(address)
        self._ray = ray
        self._started = not ray.is_initialized()
        if self._started:
            options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                       "configure_logging": False,
                                       "runtime_env": {"env_vars": dict(ONE_THREAD)}}
            if address is None:
                ray.init(num_cpus=workers, **options)
            else:
                ray.init(address=address, **options)
        self.retries = retries

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[Any]:
        ray = self._ray
        task = ray.remote(num_cpus=1, max_retries=self.retries)(_one_thread_call)
        pending = [task.remote(fn, item) for item in items]
        ended = False
        try:
            while pending:
                with _ended_through_ray():  # a short wait: a signal is heard between waits, not after a shard
                    done, pending = ray.wait(pending, num_returns=1, timeout=RAY_WAIT_S)
                    if not done:
                        continue
                    result = ray.get(done[0])
                yield result
        except Ended:
            ended = True  # the instance goes down with the driver (close): cancelling under it crashes Ray's core
            raise
        finally:
            for ref in pending if not ended else ():  # the driver stopped listening (an error, Ctrl-C): stop the rest
                ray.cancel(ref, force=True)

    def close(self, now: bool = False) -> None:
        if self._started and self._ray.is_initialized():
            self._ray.shutdown()


@contextmanager
def _ended_through_ray() -> Iterator[None]:
    """:class:`Ended` raised by the signal handler inside Ray's compiled wait comes out as a SystemError
    caused by it: let it out as itself."""
    try:
        yield
    except SystemError as err:
        if isinstance(err.__cause__, Ended):
            raise err.__cause__ from None
        raise


def check_reachable(address: str, timeout_s: float = 3.0, handshake_s: float = 5.0) -> None:
    """A one-line error, before Ray tries (and retries) for minutes, when nothing answers at ``address``
    (``HOST:PORT`` of the head's GCS, ``ray://HOST:PORT`` of a Ray client server, or ``auto``), or when
    what answers is not Ray: both speak gRPC, so the port must complete an HTTP/2 handshake (a
    silent listener or a web server on the port does not)."""
    if address == "auto":
        return
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        port = parts.port
    except ValueError:
        port = None
    if not parts.hostname or port is None:
        raise ValueError(f"--address must be HOST:PORT (the head's GCS, 6379) or ray://HOST:PORT, got {address!r}")
    try:
        with socket.create_connection((parts.hostname, port), timeout=timeout_s):
            pass
    except OSError as err:
        raise ValueError(f"cannot reach the Ray cluster at {address}: {err.strerror or err}") from None
    import grpc  # Ray's own dependency

    channel = grpc.insecure_channel(f"{parts.hostname}:{port}")
    try:
        grpc.channel_ready_future(channel).result(timeout=handshake_s)
    except grpc.FutureTimeoutError:
        raise ValueError(f"{address} answers, but not as Ray does (no gRPC handshake within {handshake_s:g} s): "
                         "is it the head's GCS port (6379) or a Ray client server (ray://HOST:10001)?") from None
    finally:
        channel.close()


def _on_this_machine(workers: int) -> int:
    """``workers`` if this machine has as many cores: each worker is a process of one compute thread, and
    more of them than cores only share the cores and multiply the memory."""
    cores = os.cpu_count() or 1
    if workers > cores:
        raise ValueError(f"--workers {workers}: this machine has {cores} cores, and a worker runs on one; "
                         f"give at most --workers {cores} (or --engine ray --address HOST:PORT for a cluster)")
    return workers


def make_engine(name: str, workers: int | None = None, address: str | None = None) -> Engine:
    """The engine called ``name`` with ``workers`` (default: this machine's cores)."""
    workers = workers if workers is not None else (os.cpu_count() or 1)
    if name == "serial":
        if address is not None:
            raise ValueError("--address is for --engine ray")
        Engine(workers)  # the same check of --workers as the others
        return Engine(1)
    if name == "local":
        if address is not None:
            raise ValueError("--address is for --engine ray")
        return LocalEngine(_on_this_machine(workers))
    if name == "ray":
        return RayEngine(workers if address is not None else _on_this_machine(workers), address)
    raise ValueError(f"unknown engine {name!r}: use one of {', '.join(ENGINES)}")

