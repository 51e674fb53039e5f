"""Termination signals behave like Ctrl-C: SIGTERM (timeout, schedulers, kill) and SIGHUP stop a run
as SIGINT does, so that the partial result is written, marked partial, and the exit code is 128 + the
signal's number (130, 143, 129)."""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager

from concretize.errors import Interrupted

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
_received: list[int] = []


def _interrupt(signum: int, frame) -> None:
    _received.append(signum)
    raise Interrupted(signum)


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """Within the block, SIGINT, SIGTERM and SIGHUP raise `Interrupted` (a KeyboardInterrupt); ignored ones stay so."""
    previous = {}
    _received.clear()
    try:
        for sig in SIGNALS:
            if signal.getsignal(sig) is not signal.SIG_IGN:  # e.g. SIGHUP under nohup
                previous[sig] = signal.signal(sig, _interrupt)
    except ValueError:  # not the main thread: signals stay as they are
        pass
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def interrupted_exit_code() -> int:
    """128 + the first signal received (SIGINT when none was: a KeyboardInterrupt raised otherwise)."""
    return 128 + (_received[0] if _received else signal.SIGINT)
