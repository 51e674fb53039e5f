"""Progress display for long runs: one rewritten line on a terminal, plain lines otherwise.

`ProgressLine` shows the counters a search reports (`learn`, `run`); `Ticker` shows what a step
that reports nothing is doing (`solve`, `traces`, `suggest`) with the time it has taken, from a
thread of its own. Both write to stderr: in place on a terminal, else one line every few seconds.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from typing import TextIO

INTERVAL = 5.0  # seconds between lines when the stream is not a terminal
TTY_INTERVAL = 0.5  # seconds between rewrites on a terminal


class _Line:
    """One status line on a stream: rewritten in place on a terminal, appended elsewhere."""

    def __init__(self, stream: TextIO | None) -> None:
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.width = 0

    def show(self, line: str) -> None:
        if self.tty:
            pad = max(0, self.width - len(line))
            self.stream.write("\r" + line + " " * pad)
            self.width = len(line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def done(self) -> None:
        if self.tty and self.width:
            self.stream.write("\r" + " " * self.width + "\r")
            self.stream.flush()
            self.width = 0


class ProgressLine(_Line):
    """Shows a dict of counters; on a terminal in place, elsewhere every `interval` seconds.

    While the search reports nothing (a long C3 search), a thread shows the last counters again
    with the time since, so that a line still comes every `interval` seconds; `done` stops it."""

    def __init__(self, stream: TextIO | None = None, interval: float = INTERVAL) -> None:
        super().__init__(stream)
        self.interval = interval
        self.last = 0.0
        self._info: dict | None = None
        self._at = 0.0  # when the last counters came
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def __call__(self, info: dict) -> None:
        """Show the counters of `info`; its `note`, if any, as a line of its own that stays."""
        now = time.monotonic()
        with self._lock:
            if "note" in info:
                super().done()
                self.stream.write(info["note"] + "\n")
                self.stream.flush()
                return
            self._info, self._at = info, now
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="concretize-progress", daemon=True)
                self._thread.start()
            if not self.tty and now - self.last < self.interval:
                return
            self.last = now
            self.show(progress_text(info))

    def _run(self) -> None:
        wait = TTY_INTERVAL if self.tty else self.interval
        while not self._stop.wait(wait):
            with self._lock:
                now = time.monotonic()
                if self._info is None or now - self.last < self.interval:
                    continue
                self.last = now
                self.show(_later(self._info, now - self._at))

    def done(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        super().done()


def _later(info: dict, seconds: float) -> str:
    """The last progress line again, `seconds` after it came: the counters with the time advanced,
    a ready line with how long it has stood."""
    if "line" in info:
        return f"{info['line']}  (the same {seconds:.0f} s later)"
    return progress_text({**info, "elapsed": info.get("elapsed", 0.0) + seconds})


def progress_text(info: dict) -> str:
    """The progress line of a search: models searched (BF: and how many of them were tested), queue,
    cost, sigma, the OS trace, C3 searches, time; a search of another kind passes its own `line`."""
    if "line" in info:
        return info["line"]
    parts = [f"models {info.get('models_searched', 0):,}"]
    if "tested" in info:  # BF judges a level whole: most models by their ancestors' failures, some by a test
        parts[0] = f"models searched {info.get('models_searched', 0):,} (of them tested {info['tested']:,})"
    parts += [f"queue {info.get('queue', 0):,}", f"cost {info.get('cost', 0)}"]
    if "sigma" in info:
        parts.append(f"sigma {info['sigma']}")
    if "trace" in info:
        parts.append(f"trace {info['trace']}/{info.get('traces', '?')}")
    parts.append(f"C3 {info.get('c3_calls', 0):,}")
    parts.append(f"{info.get('elapsed', 0.0):.1f} s")
    return "  ".join(parts)


class Ticker(_Line):
    """While the `with` block runs: `status()` and the elapsed time, from a thread, once the block has
    run `interval` seconds and every `interval` seconds after (on a terminal every half second)."""

    def __init__(self, status: Callable[[], str], stream: TextIO | None = None, interval: float = INTERVAL) -> None:
        super().__init__(stream)
        self.status = status
        self.interval = TTY_INTERVAL if self.tty else interval
        self.start = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="concretize-ticker", daemon=True)

    def line(self) -> str:
        return f"{self.status()}  {time.monotonic() - self.start:.1f} s"

    def _run(self) -> None:
        while not self._stop.wait(self.interval):
            self.show(self.line())

    def __enter__(self) -> Ticker:
        self.start = time.monotonic()
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()
        self.done()
