"""Termination signals behave like Ctrl-C: SIGTERM (timeout, schedulers, kill) and SIGHUP stop a run
as SIGINT does, so that the partial result is written, marked partial, and the exit code is 128 + the
signal's number (130, 143, 129).

The first signal stops the work; a second one (Ctrl-C twice) is noted and let pass, so that
the partial result is still written whole; a third stops at once (the outputs keep their
old content: a write is never half done)."""

from __future__ import annotations

import contextlib
import os
import signal
from collections.abc import Iterator
from contextlib import contextmanager

from concretize.errors import Interrupted

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
_received: list[int] = []
_held: list[bool] = []  # inside `held` blocks
_deferred: list[int] = []  # signals that came inside one and stop the run when it ends


STOP_AT = 3  # the signal that stops even the writing of the partial result


def _interrupt(signum: int, frame) -> None:
    _received.append(signum)
    if len(_received) == STOP_AT - 1:
        with contextlib.suppress(OSError):  # os.write: no buffered stream is re-entered from a handler
            os.write(2, b"concretize: writing the partial result; a third signal stops at once\n")
        return
    if _held:
        _deferred.append(signum)
        return
    raise Interrupted(signum)


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """Within the block, SIGINT, SIGTERM and SIGHUP raise `Interrupted` (a KeyboardInterrupt); ignored ones stay so."""
    previous = {}
    _received.clear()
    _deferred.clear()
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


@contextmanager
def held() -> Iterator[None]:
    """Within the block a signal that would stop the run waits: it stops it when the block ends."""
    _held.append(True)
    try:
        yield
    finally:
        _held.pop()
        if _deferred and not _held:
            signum = _deferred[0]
            _deferred.clear()
            raise Interrupted(signum)


def interrupted_exit_code() -> int:
    """128 + the first signal received (SIGINT when none was: a KeyboardInterrupt raised otherwise)."""
    return 128 + (_received[0] if _received else signal.SIGINT)
