"""The standard streams, made safe once for the whole command: closed, full or unable to encode a character.

- A closed standard stream (`2>&-`) is opened on /dev/null, so that no file the command
  opens takes its number (and receives what is meant for the stream).
- Standard error carries progress, warnings and errors: a write that fails (`2>/dev/full`)
  is dropped; the run goes on.
- Standard output carries results: a write that fails (`>/dev/full`) is dropped too, so that
  the run finishes and writes its files; the command then ends with an error naming the
  stream (exit 2). A closed pipe (`| head`) ends it quietly, as before.
- A character the stream's encoding lacks (`PYTHONIOENCODING=ascii`, a path with `é`) is
  written as a backslash escape.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
from collections.abc import Iterator
from typing import TextIO


class _Guarded:
    """A text stream whose failed writes are remembered, not raised."""

    def __init__(self, inner: TextIO, name: str, fd: int) -> None:
        self.inner = inner
        self.name = name
        self.fd = fd
        self.error: OSError | None = None

    def write(self, text: str) -> int:
        if self.error is None:
            try:
                try:
                    self.inner.write(text)
                except UnicodeEncodeError:
                    encoding = getattr(self.inner, "encoding", None) or "ascii"
                    self.inner.write(text.encode(encoding, "backslashreplace").decode(encoding))
            except OSError as exc:
                self._broken(exc)
                if isinstance(exc, BrokenPipeError) and self.fd == 1:
                    raise  # `| head`: the reader wants no more, the command stops (quietly)
        return len(text)

    def flush(self) -> None:
        if self.error is None:
            try:
                self.inner.flush()
            except OSError as exc:
                self._broken(exc)
                if isinstance(exc, BrokenPipeError) and self.fd == 1:
                    raise

    def _broken(self, exc: OSError) -> None:
        """Keep the error; point the descriptor at /dev/null so that Python's own flush at exit succeeds."""
        self.error = exc
        with contextlib.suppress(OSError, ValueError, AttributeError):
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, self.inner.fileno())
            os.close(null)
        with contextlib.suppress(OSError, ValueError):
            self.inner.flush()  # the buffered rest goes to /dev/null now

    def isatty(self) -> bool:
        try:
            return self.inner.isatty()
        except (OSError, ValueError):
            return False

    def __getattr__(self, name: str):
        return getattr(self.inner, name)


def _reopen_closed() -> None:
    """Open /dev/null on each closed standard descriptor (the lowest free number: the closed one)."""
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            with contextlib.suppress(OSError):
                os.open(os.devnull, os.O_RDWR)


@contextlib.contextmanager
def guarded() -> Iterator[tuple[_Guarded, _Guarded]]:
    """Within the block, sys.stdout and sys.stderr are guarded; restored (and flushed) at its end."""
    _reopen_closed()
    saved = sys.stdout, sys.stderr
    out = _Guarded(sys.stdout or io.StringIO(), "standard output", 1)  # None: closed when Python started
    err = _Guarded(sys.stderr or io.StringIO(), "standard error", 2)
    sys.stdout, sys.stderr = out, err
    try:
        yield out, err
    finally:
        with contextlib.suppress(BrokenPipeError):
            out.flush()
        err.flush()
        sys.stdout, sys.stderr = saved


def stdout_failure(out: _Guarded) -> str | None:
    """Why results could not be written to standard output (a full device), None when they were."""
    with contextlib.suppress(BrokenPipeError):
        out.flush()
    if out.error is None or isinstance(out.error, BrokenPipeError):
        return None
    return f"cannot write to standard output: {out.error.strerror or out.error}; the results printed there are lost"
