"""Model-space search for candidate models: brute force (BF), sample-based (SS), online (OS).

All three are uniform-cost searches over canonical models (cost = number of edits),
for sigma = 1, 2, ... new predicates up to `max_predicates`, each phase bounded by
`max_changes`. When the first passing model of cost c appears, every queued model of
cost c is tested and the passing ones are the candidates. BF expands a failing
model by every single edit; SS only by the repairs of its failure (successors.py);
OS runs SS one trace at a time, seeding each iteration with the previous candidates.
"""

from __future__ import annotations

import heapq
import resource
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from concretize.errors import InputError
from concretize.learning.modelspace import CandidateModel, ModelKey, ModelSpace
from concretize.learning.modeltest import ModelTester, TraceOutcome
from concretize.learning.successors import SuccessorGenerator
from concretize.planning.backends import make_planner
from concretize.strips.model import Atom, Domain
from concretize.traces.teacher import Trace

METHODS = ("bf", "ss", "os")


@dataclass(frozen=True)
class LearnSettings:
    """Search settings; the defaults are the paper's IPC setting (no unknown start facts)."""

    method: str = "ss"
    max_arity: int = 2
    max_predicates: int = 2
    max_changes: int = 6
    init_facts: int = 0
    time_limit: float | None = None
    max_models: int | None = None
    memory_limit: int | None = None  # MiB of peak resident memory
    planner: str = "builtin"
    recheck: bool = False

    def check(self) -> None:
        """Raise `InputError` on settings out of range."""
        if self.method not in METHODS:
            raise InputError(f"unknown method '{self.method}' (choose one of: {', '.join(METHODS)})")
        for name, value, low in (
            ("--max-arity", self.max_arity, 0),
            ("--max-predicates", self.max_predicates, 1),
            ("--max-changes", self.max_changes, 1),
            ("--init-facts", self.init_facts, 0),
        ):
            if value < low:
                raise InputError(f"{name} must be at least {low}, got {value}")
        if self.max_arity > 4:
            raise InputError(f"--max-arity must be at most 4, got {self.max_arity}")
        if self.time_limit is not None and self.time_limit <= 0:
            raise InputError(f"--time-limit must be positive, got {self.time_limit:g}")
        if self.max_models is not None and self.max_models < 1:
            raise InputError(f"--max-models must be at least 1, got {self.max_models}")
        if self.memory_limit is not None and self.memory_limit < 1:
            raise InputError(f"--memory-limit must be at least 1 MiB, got {self.memory_limit}")


@dataclass
class Candidate:
    """A candidate model with its weight and the completions under which it passes."""

    model: CandidateModel
    weight: float
    init_facts: dict[str, list[tuple[Atom, ...]]]  # trace name -> its minimal passing completions
    failed_traces: list[str] = field(default_factory=list)
    support: int = 0  # the (trace, mu) pairs it passes under: its weight before normalising

    @property
    def domain(self) -> Domain:
        return self.model.domain


@dataclass
class LearnResult:
    """The weighted candidate set and the search statistics."""

    incomplete: Domain
    candidates: list[Candidate]
    stats: dict
    settings: LearnSettings

    @property
    def complete(self) -> bool:
        return bool(self.stats.get("complete"))


def peak_memory_mib() -> float:
    """Peak resident memory of this process in MiB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


class BudgetExceeded(Exception):
    """A time or model budget stopped the search."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


Progress = Callable[[dict], None]


class _Search:
    def __init__(self, domain: Domain, traces: list[Trace], settings: LearnSettings, progress: Progress | None):
        self.settings = settings
        self.space = ModelSpace(domain, settings.max_arity)
        self.planner = make_planner(settings.planner)
        self.start = time.perf_counter()
        self.deadline = None if settings.time_limit is None else self.start + settings.time_limit
        self.tester = ModelTester(self.space, traces, settings.init_facts, self.planner, self._check_time)
        self.traces = traces
        self.grounding_seconds = time.perf_counter() - self.start
        self.progress = progress
        self.cache: dict[tuple[ModelKey, tuple[int, ...]], list[TraceOutcome]] = {}
        self.searched: set[ModelKey] = set()
        self.generated: set[ModelKey] = set()
        self.test_seconds = 0.0
        self.successor_seconds = 0.0
        self.current_cost = 0
        self.queue_size = 0
        self.last_report = 0.0
        self.found: list[ModelKey] = []  # passing models of the current iteration, for partial results

    def model(self, key: ModelKey) -> CandidateModel:
        return CandidateModel(self.space, key)

    def _check_time(self) -> None:
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise BudgetExceeded(f"time limit of {self.settings.time_limit:g} s reached")

    def _check_budget(self) -> None:
        self._check_time()
        if self.settings.max_models is not None and len(self.searched) >= self.settings.max_models:
            raise BudgetExceeded(f"model budget of {self.settings.max_models} reached")
        limit = self.settings.memory_limit
        if limit is not None and len(self.searched) % 256 == 0 and peak_memory_mib() > limit:
            raise BudgetExceeded(f"memory limit of {limit} MiB reached")

    def _report(self, extra: dict | None = None, force: bool = False) -> None:
        if self.progress is None:
            return
        now = time.perf_counter()
        if not force and now - self.last_report < 0.25:
            return
        self.last_report = now
        info = {
            "models_searched": len(self.searched),
            "queue": self.queue_size,
            "cost": self.current_cost,
            "elapsed": now - self.start,
            "c3_calls": self.tester.c3_calls,
        }
        if extra:
            info.update(extra)
        self.progress(info)

    def test(self, key: ModelKey, order: tuple[int, ...]) -> list[TraceOutcome]:
        cached = self.cache.get((key, order))
        if cached is not None:
            return cached
        self._check_budget()
        t = time.perf_counter()
        outcomes = self.tester.test(self.model(key), list(order))
        self.test_seconds += time.perf_counter() - t
        self.cache[(key, order)] = outcomes
        self.searched.add(key)
        return outcomes

    def ucs(self, seeds: list[ModelKey], order: tuple[int, ...], brute_force: bool, extra: dict) -> list[ModelKey]:
        """Uniform-cost search from `seeds`; the passing models of the first passing cost."""
        s = self.settings
        start_sigma = max([1, *(len(k) for k in seeds)])
        for sigma in range(start_sigma, s.max_predicates + 1):
            gen = SuccessorGenerator(self.space, s.max_arity, sigma, s.max_changes)
            queue: list[tuple[int, int, ModelKey]] = []
            seen: set[ModelKey] = set()
            counter = 0
            for k in seeds:
                if k not in seen:
                    seen.add(k)
                    heapq.heappush(queue, (self.model(k).cost, counter, k))
                    counter += 1
            self.generated.update(seen)
            self.found = []
            while queue:
                # One cost level at a time: every model of the level is tested before any is
                # expanded, so the level that holds the candidates is never expanded.
                cost = queue[0][0]
                level = []
                while queue and queue[0][0] == cost:
                    level.append(heapq.heappop(queue)[2])
                self.current_cost = cost
                failing = []
                for i, key in enumerate(level):
                    self.queue_size = len(queue) + len(level) - i - 1
                    self._report({**extra, "sigma": sigma})
                    outcomes = self.test(key, order)
                    if outcomes and len(outcomes) == len(order) and all(o.passed for o in outcomes):
                        self.found.append(key)
                    else:
                        failing.append((key, outcomes))
                if self.found:
                    return list(self.found)
                t = time.perf_counter()
                try:  # a budget stop inside the expansion still counts its time
                    for j, (key, outcomes) in enumerate(failing):
                        if j % 64 == 0:
                            self._check_budget()
                        if brute_force:
                            succ = gen.all_single_edits(key)
                        else:
                            failures = outcomes[-1].failures if outcomes else []
                            succ = gen.repairs(self.model(key), failures, self.tester)
                        for k in sorted(succ):
                            if k not in seen:
                                seen.add(k)
                                heapq.heappush(queue, (cost + 1, counter, k))
                                counter += 1
                        self.generated.update(succ)
                finally:
                    self.successor_seconds += time.perf_counter() - t
        return []


def learn(
    domain: Domain,
    traces: list[Trace],
    settings: LearnSettings | None = None,
    progress: Progress | None = None,
) -> LearnResult:
    """Search candidate models of `domain` (M~) that explain `traces` (C1, C2, C3 on every trace)."""
    settings = settings or LearnSettings()
    settings.check()
    if not traces:
        raise InputError("learning needs at least one trace")
    search = _Search(domain, traces, settings, progress)
    n = len(traces)
    complete = True
    stop_reason = None
    interrupted = False
    iterations: list[dict] = []
    keys: list[ModelKey] = []
    try:
        if settings.method in ("bf", "ss"):
            keys = search.ucs([()], tuple(range(n)), settings.method == "bf", {})
        else:
            keys = [()]
            for k in range(n):
                order = (k, *range(k)) if settings.recheck else (k,)
                before = len(search.searched)
                keys = search.ucs(keys, order, False, {"trace": k + 1, "traces": n})
                iterations.append(
                    {"trace": traces[k].name, "candidates": len(keys), "models_searched": len(search.searched) - before}
                )
                if not keys:
                    break
    except BudgetExceeded as exc:
        complete, stop_reason, keys = False, exc.reason, list(search.found)
    except KeyboardInterrupt:
        complete, stop_reason, interrupted, keys = False, "interrupted", True, list(search.found)
    search._report(force=True)
    t = time.perf_counter()
    candidates = _weigh(search, keys)
    weigh_seconds = time.perf_counter() - t
    stats = {
        "method": settings.method,
        "models_generated": len(search.generated),
        "models_searched": len(search.searched),
        "c3_calls": search.tester.c3_calls,
        "c3_cache_hits": search.tester.c3_cache_hits,
        "tests": search.tester.tests,
        "seconds": round(time.perf_counter() - search.start, 4),
        "phases": {
            "grounding": round(search.grounding_seconds, 4),
            "model_tests": round(search.test_seconds, 4),
            "c3_oracle": round(sum(c.oracle_seconds for c in search.tester.contexts), 4),
            "successors": round(search.successor_seconds, 4),
            "weights": round(weigh_seconds, 4),
        },
        "budgets": {
            "time_limit": settings.time_limit,
            "max_models": settings.max_models,
            "memory_limit_mib": settings.memory_limit,
            "max_changes": settings.max_changes,
            "max_predicates": settings.max_predicates,
            "max_arity": settings.max_arity,
            "init_facts": settings.init_facts,
        },
        "complete": complete,
        "stop_reason": stop_reason,
        "interrupted": interrupted,
        "peak_memory_mib": round(peak_memory_mib(), 1),
        "planner": settings.planner,
        "traces": len(traces),
    }
    if settings.method == "os":
        stats["iterations"] = iterations
        stats["recheck"] = settings.recheck
        stats["fail_earlier_trace"] = sum(1 for c in candidates if c.failed_traces)
    return LearnResult(domain, candidates, stats, settings)


def _weigh(search: _Search, keys: list[ModelKey]) -> list[Candidate]:
    """Weights (SPEC 3): per trace, the number of minimal passing completions; normalised."""
    tester = search.tester
    everything = tuple(range(len(tester.contexts)))
    raw = []
    for key in keys:
        model = search.model(key)
        edits = tester.patch_edits(model)
        init_facts: dict[str, list[tuple[Atom, ...]]] = {}
        failed: list[str] = []
        count = 0
        cached = search.cache.get((key, everything))
        for ctx in tester.contexts:
            if cached is not None and len(cached) == len(everything):
                outcome = cached[ctx.index]
            else:  # OS tested only some traces: test the others now
                outcome = tester.test_trace(model, edits, ctx)
            name = ctx.trace.name
            if outcome.passed:
                init_facts[name] = [tuple(ctx.task.atoms_of(mu)) for mu in outcome.passing]
                count += len(outcome.passing)
            else:
                failed.append(name)
        raw.append((model, count, init_facts, failed))
    total = sum(c for _, c, _, _ in raw)
    return [
        Candidate(model, (count / total) if total else 1.0 / max(len(raw), 1), init_facts, failed, count)
        for model, count, init_facts, failed in raw
    ]
