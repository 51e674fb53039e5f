"""Where the benchmark's pairs run: the runner's own worker processes, or Ray tasks.

An executor runs a function call in a process of its own and hands back a
`concurrent.futures.Future` of its result; the runner alone writes the results file.
Each call gets a fresh process (a local worker is forked for it, a Ray worker runs one
task and exits), so the peak memory a pair's budget is measured by is that pair's own,
and no state is carried from one pair to the next.

- `LocalExecutor`: `workers` processes on this machine, killed with the runner (on
  Linux a worker asks the kernel for SIGKILL when its parent dies).
- `RayExecutor`: one Ray task per call (`pip install 'concretize[ray]'`), on the cluster
  at `address` or, with none, on a local Ray instance started for the run and shut down
  after it. A task the cluster loses (its worker or node died, Ray's memory monitor
  killed it) fails its future with the Ray error.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import socket
import threading
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Protocol

from concretize.errors import InputError
from concretize.evaluation import EXECUTORS

RAY_MISSING = "--executor ray needs Ray, which is not installed: pip install 'concretize[ray]'"
# A worker starts as a copy of the runner: no imports, no helper process (where there is fork).
_FORK = multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else None
LOCAL_OBJECT_STORE_MIB = 128  # a local instance's object store: the records are a few kilobytes each


class Executor(Protocol):
    """What the runner asks of an executor (used as a context manager around a run)."""

    def __enter__(self) -> Executor: ...
    def __exit__(self, kind, exc, tb) -> None: ...
    def describe(self) -> str: ...
    def slots(self) -> int: ...
    def submit(self, fn: Callable, *args) -> Future: ...
    def lost(self, exc: BaseException) -> str: ...


def _init_worker(runner: int) -> None:
    """Worker initializer: on Linux, ask to be killed when the runner dies (kill -9 included),
    and end quietly on SIGTERM or SIGHUP (the runner's cancel, or a signal to the whole process
    group), instead of raising the runner's `Interrupted` in the middle of the pool's code.

    A worker still starting when the runner died exits at once (the kernel's request
    covers only a parent that dies after it is made). Its pair needs no partial result:
    an unfinished pair runs again on resume.
    """
    for sig in (signal.SIGTERM, signal.SIGHUP):
        if signal.getsignal(sig) is not signal.SIG_IGN:
            signal.signal(sig, lambda signum, frame: os._exit(128 + signum))
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass  # elsewhere an orphaned worker finishes its pair and exits
    if os.getppid() != runner:
        os._exit(1)


def first_line(exc: BaseException, limit: int = 300) -> str:
    """`Type: message` on one line, cut to `limit` characters (Ray's errors span many lines)."""
    text = " ".join(str(exc).split("\n", 1)[0].split()) or "no message"
    return f"{type(exc).__name__}: {text}"[:limit]


class LocalExecutor:
    """Up to `workers` worker processes on this machine: each call forks one of its own.

    A call runs in a one-worker process pool made for it, so a worker that dies (killed,
    out of memory) fails its own call only.
    """

    def __init__(self, workers: int | None = None) -> None:
        self.workers = 1 if workers is None else workers
        if self.workers < 1:
            raise InputError(f"--workers must be at least 1, got {self.workers}")
        self._pools: dict[Future, ProcessPoolExecutor] = {}  # the calls running, each with its pool

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, kind, exc, tb) -> None:
        self.close(cancel=kind is not None)

    def describe(self) -> str:
        return f"{self.workers} local worker process(es)"

    def slots(self) -> int:
        """How many calls may run at once."""
        return self.workers

    def submit(self, fn: Callable, *args) -> Future:
        pool = ProcessPoolExecutor(1, mp_context=_FORK, initializer=_init_worker, initargs=(os.getpid(),))
        future = pool.submit(fn, *args)
        self._pools[future] = pool
        future.add_done_callback(self._retire)
        return future

    def _retire(self, future: Future) -> None:
        pool = self._pools.pop(future, None)
        if pool is not None:
            pool.shutdown(wait=False)

    def lost(self, exc: BaseException) -> str:
        """Why a call's future failed, for its error record."""
        if isinstance(exc, BrokenProcessPool):
            return "lost: its worker process died (killed, or out of memory)"
        return f"lost: {first_line(exc)}"

    def close(self, cancel: bool = False) -> None:
        """Wait for the workers; with `cancel`, end them at once (Ctrl-C, SIGTERM)."""
        pools = list(self._pools.values())
        self._pools.clear()
        for pool in pools:
            if cancel:
                for worker in list(getattr(pool, "_processes", {}).values()):
                    worker.terminate()  # a SIGTERM reaches the runner only; without this the pool would wait for it
            pool.shutdown(wait=not cancel, cancel_futures=cancel)


class RayExecutor:
    """One Ray task per call, each in a worker process of its own (`max_calls=1`).

    `address` is a running cluster's (`auto`, `HOST:PORT`, `ray://HOST:PORT`); without one,
    `$RAY_ADDRESS` when set (as `ray job submit` sets it), else a local instance with
    `workers` CPUs (default: this machine's) is started and shut down by `close`. Each
    task asks for one CPU and, given `memory_mib`, that much memory, so that Ray places
    no more pairs on a node than fit. `workers` also bounds the tasks in flight
    (default: the cluster's CPUs, read anew as it grows or shrinks).
    """

    def __init__(self, address: str | None = None, workers: int | None = None, memory_mib: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise InputError(RAY_MISSING) from None
        if workers is not None and workers < 1:
            raise InputError(f"--workers must be at least 1, got {workers}")
        self.ray = ray
        self.workers = workers
        self.address = address or os.environ.get("RAY_ADDRESS") or None
        self.started = False  # whether this executor connected (and so disconnects)
        self.local = False  # whether it started the instance it runs on
        self._options: dict = {"num_cpus": 1, "max_calls": 1, "max_retries": 0}
        if memory_mib is not None:
            self._options["memory"] = memory_mib * 2**20
        self._remote: dict[Callable, object] = {}
        self._running: dict[Future, object] = {}  # the object refs of the tasks not finished yet

    def __enter__(self) -> RayExecutor:
        self.start()
        return self

    def __exit__(self, kind, exc, tb) -> None:
        self.close(cancel=kind is not None)

    def start(self) -> None:
        """Connect to the cluster, or start the local instance (unless the process is already connected)."""
        ray = self.ray
        if ray.is_initialized():
            return
        # The pairs print nothing, and what Ray's workers print on the way out is not the user's business: a
        # task that fails or is lost is reported by its error record (Ray 2.61's workers, made to exit after
        # their one task, now and then abort on the way out, after their result is delivered).
        options: dict = {"logging_level": "warning", "include_dashboard": False, "log_to_driver": False}
        if self.address is None:
            self.local = True
            options.update(
                address="local",
                num_cpus=self.workers or os.cpu_count() or 1,
                object_store_memory=LOCAL_OBJECT_STORE_MIB * 2**20,
            )
        else:
            _check_reachable(self.address)
            options["address"] = self.address
        previous = signal.getsignal(signal.SIGTERM)
        try:
            ray.init(**options)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            where = f"the Ray cluster at {self.address}" if self.address else "a local Ray instance"
            raise InputError(f"cannot start or reach {where}: {first_line(exc)}") from None
        finally:
            if previous is not None and threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGTERM, previous)  # ray.init replaced our handler with sys.exit
        self.started = True

    def describe(self) -> str:
        resources = self.ray.cluster_resources()
        nodes = sum(1 for n in self.ray.nodes() if n.get("Alive"))
        if self.local:
            where = "a local Ray instance"
        else:
            where = f"the Ray cluster at {self.address}" if self.address else "the Ray instance of this process"
        return f"{where}: {int(resources.get('CPU', 0))} CPU(s) on {nodes} node(s)"

    def slots(self) -> int:
        """How many tasks may be in flight: `workers`, or the cluster's CPUs now."""
        if self.workers is not None:
            return self.workers
        return max(1, int(self.ray.cluster_resources().get("CPU", 1)))

    def submit(self, fn: Callable, *args) -> Future:
        if fn not in self._remote:
            self._remote[fn] = self.ray.remote(**self._options)(fn)
        ref = self._remote[fn].remote(*args)
        future = ref.future()
        self._running[future] = ref
        future.add_done_callback(lambda done: self._running.pop(done, None))  # its result is not kept twice
        return future

    def lost(self, exc: BaseException) -> str:
        """Why a task's future failed (its worker or node died, it was killed for memory), for its error record."""
        return f"lost by Ray: {first_line(exc)}"

    def close(self, cancel: bool = False) -> None:
        """With `cancel`, cancel the tasks still running; disconnect, and shut down a local instance we started."""
        if cancel:
            for ref in list(self._running.values()):
                with contextlib.suppress(Exception):  # finished meanwhile, or the cluster is gone
                    self.ray.cancel(ref, force=True)
        self._running.clear()
        if self.started:
            self.ray.shutdown()
            self.started = False


def _check_reachable(address: str, timeout: float = 5.0) -> None:
    """A HOST:PORT (or ray://HOST:PORT) address must accept a connection within `timeout` seconds: Ray itself
    keeps trying for minutes, printing warnings, before it gives up."""
    host, colon, port = address.removeprefix("ray://").rpartition(":")
    if not colon or not port.isdigit():
        return  # `auto`, or a form Ray parses itself
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise InputError(f"cannot reach the Ray cluster at {address}: {why} (is Ray running there?)") from None


def make_executor(
    kind: str = "local", workers: int | None = None, address: str | None = None, memory_mib: int | None = None
) -> LocalExecutor | RayExecutor:
    """The executor called `kind` (`local` or `ray`)."""
    if kind == "local":
        if address is not None:
            raise InputError("--address names a Ray cluster: it needs --executor ray")
        return LocalExecutor(workers)
    if kind == "ray":
        return RayExecutor(address, workers, memory_mib)
    raise InputError(f"unknown executor '{kind}' (choose one of: {', '.join(EXECUTORS)})")
