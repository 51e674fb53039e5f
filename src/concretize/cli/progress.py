"""Progress display for long runs: one rewritten line on a terminal, plain lines otherwise."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressLine:
    """Shows a dict of counters; on a terminal in place, elsewhere every `interval` seconds."""

    def __init__(self, stream: TextIO | None = None, interval: float = 5.0) -> None:
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.interval = interval
        self.last = 0.0
        self.width = 0

    def __call__(self, info: dict) -> None:
        now = time.monotonic()
        if not self.tty and now - self.last < self.interval:
            return
        self.last = now
        parts = [
            f"models {info.get('models_searched', 0)}",
            f"queue {info.get('queue', 0)}",
            f"cost {info.get('cost', 0)}",
        ]
        if "tested" in info:  # BF counts a level when it is judged; meanwhile, the models it tested
            parts.append(f"tested {info['tested']}")
        if "sigma" in info:
            parts.append(f"sigma {info['sigma']}")
        if "trace" in info:
            parts.append(f"trace {info['trace']}/{info.get('traces', '?')}")
        parts.append(f"C3 {info.get('c3_calls', 0)}")
        parts.append(f"{info.get('elapsed', 0.0):.1f} s")
        line = "  ".join(parts)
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
