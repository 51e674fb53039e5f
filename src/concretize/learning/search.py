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

from concretize.errors import InputError
from concretize.learning.candidates import Candidate
from concretize.learning.modelspace import CandidateModel, ModelKey, ModelSpace
from concretize.learning.modeltest import ModelTester, TraceOutcome
from concretize.learning.settings import LearnSettings
from concretize.learning.stats import Iteration, LearnStats
from concretize.learning.successors import SuccessorGenerator
from concretize.planning.backends import FastDownwardPlanner, make_planner
from concretize.planning.fd import PlannerLimit
from concretize.strips.model import Atom, Domain
from concretize.traces.teacher import Trace


def peak_memory_mib() -> float:
    """Peak resident memory of this process in MiB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


class BudgetExceeded(Exception):
    """A time or model budget stopped the search."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


Progress = Callable[[dict], None]


class ModelSearch:
    """The uniform-cost searches over the model space of M~, with their test cache and budgets."""

    def __init__(
        self,
        domain: Domain,
        traces: list[Trace],
        settings: LearnSettings,
        stats: LearnStats,
        progress: Progress | None = None,
    ) -> None:
        self.settings = settings
        self.stats = stats
        self.space = ModelSpace(domain, settings.max_arity)
        self.planner = make_planner(settings.planner)
        self.start = time.perf_counter()
        self.deadline = None if settings.time_limit is None else self.start + settings.time_limit
        if isinstance(self.planner, FastDownwardPlanner):
            self.planner.deadline, self.planner.memory_limit_mib = self.deadline, settings.memory_limit
        with stats.timing("grounding"):
            self.tester = ModelTester(self.space, traces, settings.init_facts, self.planner, self._check_resources)
        self.traces = traces
        self.progress = progress
        self.cache: dict[tuple[ModelKey, tuple[int, ...]], list[TraceOutcome]] = {}
        self.searched: set[ModelKey] = set()
        self.generated: set[ModelKey] = set()
        self.current_cost = 0
        self.queue_size = 0
        self.last_report = 0.0
        self.found: list[ModelKey] = []  # passing models of the current iteration, for partial results

    def model(self, key: ModelKey) -> CandidateModel:
        return CandidateModel(self.space, key)

    def _check_time(self) -> None:
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise BudgetExceeded(f"time limit of {self.settings.time_limit:g} s reached")

    def _check_memory(self) -> None:
        limit = self.settings.memory_limit
        if limit is not None and peak_memory_mib() > limit:
            raise BudgetExceeded(f"memory limit of {limit} MiB reached")

    def _check_resources(self) -> None:
        """The time and memory budgets, checked during long searches (C3)."""
        self._check_time()
        self._check_memory()

    def _check_budget(self) -> None:
        self._check_time()
        if self.settings.max_models is not None and len(self.searched) >= self.settings.max_models:
            raise BudgetExceeded(f"model budget of {self.settings.max_models} reached")
        if len(self.searched) % 256 == 0:
            self._check_memory()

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
        with self.stats.timing("model_tests"):
            try:
                outcomes = self.tester.test(self.model(key), list(order))
            except PlannerLimit as exc:
                raise BudgetExceeded(f"{exc.reason} reached in Fast Downward") from None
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
                with self.stats.timing("successors"):  # a budget stop inside still counts its time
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
        return []

    def run(self) -> list[ModelKey]:
        """The candidates' keys: BF or SS over every trace, or OS one trace at a time.

        A budget stop or an interrupt ends the search with the passing models found at
        the current cost, and is recorded in the stats.
        """
        stats = self.stats
        try:
            return self._online() if self.settings.method == "os" else self._offline()
        except BudgetExceeded as exc:
            stats.complete, stats.stop_reason = False, exc.reason
        except KeyboardInterrupt:
            stats.complete, stats.stop_reason, stats.interrupted = False, "interrupted", True
        finally:
            self._report(force=True)
        return list(self.found)

    def _offline(self) -> list[ModelKey]:
        """BF or SS: one uniform-cost search from M~ on every trace."""
        return self.ucs([()], tuple(range(len(self.traces))), self.settings.method == "bf", {})

    def _online(self) -> list[ModelKey]:
        """OS: SS on trace k (with --recheck: then traces 1..k-1), seeded with iteration k-1's candidates."""
        n = len(self.traces)
        keys: list[ModelKey] = [()]
        for k in range(n):
            order = (k, *range(k)) if self.settings.recheck else (k,)
            before = len(self.searched)
            keys = self.ucs(keys, order, False, {"trace": k + 1, "traces": n})
            self.stats.iterations.append(Iteration(self.traces[k].name, len(keys), len(self.searched) - before))
            if not keys:
                break
        return keys

    def weigh(self, keys: list[ModelKey]) -> list[Candidate]:
        """Weights (SPEC 3): per trace, the number of minimal passing completions; normalised."""
        tester = self.tester
        everything = tuple(range(len(tester.contexts)))
        raw = []
        for key in keys:
            model = self.model(key)
            edits = tester.patch_edits(model)
            init_facts: dict[str, list[tuple[Atom, ...]]] = {}
            failed: list[str] = []
            count = 0
            cached = self.cache.get((key, everything))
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
            Candidate.learned(model, (count / total) if total else 1.0 / max(len(raw), 1), init_facts, failed, count)
            for model, count, init_facts, failed in raw
        ]

    def finish(self) -> None:
        """Fill in the counts, the total time and the peak memory."""
        stats, tester = self.stats, self.tester
        stats.models_generated = len(self.generated)
        stats.models_searched = len(self.searched)
        stats.c3_calls = tester.c3_calls
        stats.c3_cache_hits = tester.c3_cache_hits
        stats.tests = tester.tests
        stats.c3 = tester.c3_stats
        stats.phases["c3_search"] = stats.c3.search_seconds
        stats.phases["c3_m_tilde"] = stats.c3.m_tilde_seconds
        stats.seconds = time.perf_counter() - self.start
        stats.peak_memory_mib = peak_memory_mib()


def search_models(
    domain: Domain, traces: list[Trace], settings: LearnSettings, progress: Progress | None = None
) -> tuple[list[Candidate], LearnStats]:
    """The weighted candidates of `domain` (M~) that explain `traces` (C1, C2, C3 on every trace), and the stats."""
    settings.check()
    if not traces:
        raise InputError("learning needs at least one trace")
    stats = LearnStats(method=settings.method, planner=settings.planner, traces=len(traces))
    search = ModelSearch(domain, traces, settings, stats, progress)
    keys = search.run()
    with stats.timing("weights"):
        candidates = search.weigh(keys)
    search.finish()
    if settings.method == "os":
        stats.fail_earlier_trace = sum(1 for c in candidates if c.failed_traces)
    return candidates, stats
