"""The settings of a model-space search; the defaults are the paper's IPC setting."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from fractions import Fraction

from concretize.errors import SettingError
from concretize.learning import DEFAULTS
from concretize.learning.methods import METHODS, search_method, search_methods
from concretize.planning.outcome import check_time_limit

MAX_UNJUSTIFIED = 4  # excused steps per trace: the variants of a trace grow as its length to this power
REORDER_SPAN = 3  # --reorder exchanges two steps at most this far apart
MAX_REORDER = 3  # exchanges in all: a trace's reorderings grow as (REORDER_SPAN x its length) to this power
TRACE_RELAXATIONS = ("unjustified", "drop_traces", "cut_detours", "as_reached", "reorder")  # one at a time


@dataclass(frozen=True)
class LearnSettings:
    """What to search (method and bounds) and the budgets that may stop it."""

    method: str = DEFAULTS["method"]
    max_arity: int = DEFAULTS["max_arity"]
    max_predicates: int = DEFAULTS["max_predicates"]
    max_changes: int = DEFAULTS["max_changes"]
    init_facts: int = DEFAULTS["init_facts"]  # unknown start facts per trace, |mu| <= init_facts
    time_limit: float | None = None
    max_models: int | None = None
    memory_limit: int | None = None  # MiB of peak resident memory
    planner: str = "builtin"  # of the optimality test C3
    recheck: bool = False  # OS: test every trace seen so far
    pure_os: bool = False  # OS as in the paper: no restart from M~ when an iteration ends empty
    # Imperfect teachers (docs/search.md); 0 is the paper's exact test.
    slack: int = 0  # C2 and C3 accept a trace within `slack` of the model's optimum
    slack_ratio: float = 0.0  # ... or within this share of the trace's cost (the larger of the two)
    unjustified: int = 0  # up to this many steps per trace may be excused (removed before the test)
    drop_traces: int = 0  # up to this many traces may be set aside
    cut_detours: bool = False  # the detours noise.py names may be cut out of their traces, fewest steps first
    as_reached: int = 0  # up to this many traces may be judged as demonstrations of the M~ state they end in
    reorder: int = 0  # up to this many exchanges of two steps M~ cannot tell apart, over all traces
    # Negative preconditions on new predicates as edits, where M~ declares :negative-preconditions (docs/search.md):
    # off by default, the paper's three lists (the fourth multiplies the space: IPC child-snack's SS 2 s -> 120 s+).
    negative_edits: bool = False

    @property
    def relaxed(self) -> bool:
        """Whether the model test is relaxed for imperfect teachers."""
        relaxations = (self.slack, self.slack_ratio, self.unjustified, self.drop_traces, self.cut_detours)
        return any(relaxations) or bool(self.as_reached or self.reorder)

    def slack_for(self, cost: int) -> int:
        """The slack of a trace of `cost`: `slack`, or the whole part of `slack_ratio` times the cost if larger
        (the ratio read as the decimal it is written as: 0.29 of 100 is 29)."""
        return max(self.slack, math.floor(Fraction(str(self.slack_ratio)) * cost))

    def check(self) -> None:
        """Raise `SettingError` on settings out of range."""
        if self.method not in METHODS:
            raise SettingError("method", f"must be one of {', '.join(METHODS)}, got '{self.method}'")
        for name, low in (("max_arity", 0), ("max_predicates", 1), ("max_changes", 1), ("init_facts", 0)):
            value = getattr(self, name)
            if value < low:
                raise SettingError(name, f"must be at least {low}, got {value}")
        for name in ("slack", "unjustified", "drop_traces", "as_reached", "reorder"):
            value = getattr(self, name)
            if value < 0:
                raise SettingError(name, f"must be at least 0, got {value}")
        if not (math.isfinite(self.slack_ratio) and 0 <= self.slack_ratio <= 1):
            raise SettingError("slack_ratio", f"must be between 0 and 1, got {self.slack_ratio:g}")
        if self.unjustified > MAX_UNJUSTIFIED:
            raise SettingError("unjustified", f"must be at most {MAX_UNJUSTIFIED}, got {self.unjustified}")
        if self.reorder > MAX_REORDER:
            raise SettingError("reorder", f"must be at most {MAX_REORDER}, got {self.reorder}")
        method = search_method(self.method)
        for name in TRACE_RELAXATIONS:
            if getattr(self, name) and method.online:
                offline = " and ".join(m.name for m in search_methods() if not m.online)
                raise SettingError(name, f"works with {offline} ({method.display} tests one trace at a time)")
        chosen = [name for name in TRACE_RELAXATIONS if getattr(self, name)]
        if len(chosen) > 1:
            raise SettingError(chosen[0], f"and {chosen[1]} cannot be combined (one at a time)")
        if self.max_arity > 4:
            raise SettingError("max_arity", f"must be at most 4, got {self.max_arity}")
        check_time_limit(self.time_limit)
        if self.max_models is not None and self.max_models < 1:
            raise SettingError("max_models", f"must be at least 1, got {self.max_models}")
        if self.memory_limit is not None and self.memory_limit < 1:
            raise SettingError("memory_limit", f"must be at least 1 MiB, got {self.memory_limit}")

    def to_json(self) -> dict:
        """The settings as the manifest stores them (`slack_ratio`, `cut_detours`, `as_reached`, `reorder`,
        `negative_edits` only when set: the records of earlier versions, which lack them, keep their settings)."""
        out = asdict(self)
        for name in ("slack_ratio", "cut_detours", "as_reached", "reorder", "negative_edits"):
            if not out[name]:
                del out[name]
        return out

    @classmethod
    def from_json(cls, data: dict) -> LearnSettings:
        """Settings read from a manifest: unknown keys are ignored, missing ones take the defaults."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in names})
