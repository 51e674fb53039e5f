"""What a model-space search did: counts, time per phase, budgets, why it stopped.

Phases are timed as in Fast Downward's translator, each stage inside
`stats.timing(phase)`; a phase timed several times (every model test, every
expansion) accumulates. `to_json` is the manifest's `stats` object.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, fields

from concretize.learning.methods import METHODS, search_method
from concretize.learning.settings import LearnSettings

# In the order the manifest lists them; they overlap: model_tests includes the c3_ phases.
PHASES = ("grounding", "model_tests", "c3_search", "c3_m_tilde", "successors", "weights", "completions")


@dataclass
class C3Stats:
    """How the optimality questions (C3 calls) were answered, and what the searches cost.

    Every C3 call is answered by exactly one of: a proven task that covers it, the split
    bound, or a search (which may stop at the initial state, `root_pruned`, or find a
    cheaper plan, `refuted`). The M~ searches narrow M~'s optimum for the split bound.
    A budget stop inside a C3 call records where it stopped: the call (numbered from 1),
    the step under way, how long that step had run and, for a builtin search, the
    states it had expanded (counted in steps of the budget check's interval). With the
    portfolio (`auto`), `handed_over` counts the searches (in models and in M~) the builtin
    A* left to the compiled engine after its expansions; `engine_seconds` is the time of
    every search a compiled engine ran.
    """

    proven_tasks: int = 0
    split_bound: int = 0
    searches: int = 0
    refuted: int = 0
    root_pruned: int = 0
    expanded: int = 0
    max_expanded: int = 0
    search_seconds: float = 0.0
    max_search_seconds: float = 0.0
    m_tilde_searches: int = 0
    m_tilde_expanded: int = 0
    m_tilde_seconds: float = 0.0
    handed_over: int = 0
    engine_seconds: float = 0.0
    stopped_call: int | None = None
    stopped_in: str | None = None
    stopped_seconds: float = 0.0
    stopped_expanded: int | None = None

    def to_json(self) -> dict:
        return {k: round(v, 4) if isinstance(v, float) else v for k, v in asdict(self).items()}


@dataclass
class Iteration:
    """One iteration of online search: its trace, the candidates after it, the models it searched,
    whether it restarted from M~ on a dead end."""

    trace: str
    candidates: int
    models_searched: int
    restarted: bool = False


@dataclass
class LearnStats:
    """The statistics of one search."""

    method: str = "ss"
    planner: str = "builtin"
    traces: int = 0
    models_generated: int = 0
    models_searched: int = 0
    c3_calls: int = 0
    c3_cache_hits: int = 0
    tests: int = 0
    seconds: float = 0.0
    phases: dict[str, float] = field(default_factory=dict)
    complete: bool = True
    stop_reason: str | None = None
    interrupted: bool = False
    peak_memory_mib: float = 0.0
    c3: C3Stats = field(default_factory=C3Stats)
    iterations: list[Iteration] = field(default_factory=list)  # OS only
    fail_earlier_trace: int | None = None  # OS only: candidates that fail an earlier trace
    model_space: int | None = None  # BF only: the canonical models within the bounds, M~ included
    unexplained: list[str] = field(default_factory=list)  # traces no model explains (noise.py): not searched
    excused_tiers: list[dict] = field(default_factory=list)  # --unjustified: each total of excused steps searched
    without_completion: int = 0  # candidates the time limit left without a safe completion

    @property
    def os_restarts(self) -> int:
        """OS: the iterations that restarted from M~ on a dead end."""
        return sum(1 for it in self.iterations if it.restarted)

    @contextmanager
    def timing(self, phase: str) -> Iterator[None]:
        """Add the time spent in the `with` block to `phase`."""
        start = time.perf_counter()
        try:
            yield
        finally:
            self.phases[phase] = self.phases.get(phase, 0.0) + time.perf_counter() - start

    def phase_seconds(self) -> dict[str, float]:
        """Seconds per phase, every phase listed, rounded as the manifest writes them."""
        return {p: round(self.phases.get(p, 0.0), 4) for p in PHASES}

    def to_json(self, settings: LearnSettings) -> dict:
        """The manifest's `stats`: these figures, the phases in seconds, and the budgets of `settings`."""
        out = {
            "method": self.method,
            "models_generated": self.models_generated,
            "models_searched": self.models_searched,
            "c3_calls": self.c3_calls,
            "c3_cache_hits": self.c3_cache_hits,
            "c3": self.c3.to_json(),
            "tests": self.tests,
            "seconds": round(self.seconds, 4),
            "phases": self.phase_seconds(),
            "budgets": {
                "time_limit": settings.time_limit,
                "max_models": settings.max_models,
                "memory_limit_mib": settings.memory_limit,
                "max_changes": settings.max_changes,
                "max_predicates": settings.max_predicates,
                "max_arity": settings.max_arity,
                "init_facts": settings.init_facts,
            },
            "complete": self.complete,
            "stop_reason": self.stop_reason,
            "interrupted": self.interrupted,
            "peak_memory_mib": round(self.peak_memory_mib, 1),
            "planner": self.planner,
            "traces": self.traces,
        }
        if self.method in METHODS:  # the method's own fields (a manifest of an unknown method has none)
            out.update(search_method(self.method).stats(self, settings))
        if self.unexplained:
            out["unexplained"] = self.unexplained
        if self.excused_tiers:
            out["excused_tiers"] = self.excused_tiers
        if self.without_completion:
            out["without_completion"] = self.without_completion
        return out

    @classmethod
    def from_json(cls, data: dict) -> LearnStats:
        """Statistics read from a manifest: unknown keys are ignored, missing ones take the defaults."""
        names = {f.name for f in fields(cls)} - {"iterations", "c3"}
        stats = cls(**{k: v for k, v in data.items() if k in names})
        stats.iterations = [Iteration(**it) for it in data.get("iterations", [])]
        known = {f.name for f in fields(C3Stats)}
        stats.c3 = C3Stats(**{k: v for k, v in data.get("c3", {}).items() if k in known})
        return stats
