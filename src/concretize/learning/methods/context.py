"""What every search method works on (`SearchContext`): the model test with its cache, the budgets, progress,
the stats, and the weights of the candidates a search returns."""

from __future__ import annotations

import resource
import time
from collections.abc import Callable

from concretize.learning.candidates import Candidate
from concretize.learning.methods import search_method
from concretize.learning.modelspace import CandidateModel, ModelKey, ModelSpace
from concretize.learning.modeltest import ModelTester, TraceOutcome
from concretize.learning.settings import LearnSettings
from concretize.learning.stats import LearnStats
from concretize.planning.backends import make_planner
from concretize.planning.outcome import Budget, BudgetStop, PlannerLimit
from concretize.strips.model import Atom, Domain
from concretize.traces.teacher import Trace


def peak_memory_mib() -> float:
    """Peak resident memory of this process in MiB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


Progress = Callable[[dict], None]


class SearchContext:
    """One search over the model space of M~: the model test, its cache and budgets, and what was searched."""

    def __init__(
        self,
        domain: Domain,
        traces: list[Trace],
        settings: LearnSettings,
        stats: LearnStats,
        progress: Progress | None = None,
        excuses: int | None = None,
        least: list[int] | None = None,
        cuts: dict[int, tuple[int, ...]] | None = None,
    ) -> None:
        self.settings = settings
        self.method = search_method(settings.method)
        self.stats = stats
        self.space = ModelSpace(domain, settings.max_arity, settings.negative_edits)
        self.planner = make_planner(settings.planner)
        self.start = time.perf_counter()
        self.deadline = None if settings.time_limit is None else self.start + settings.time_limit
        budget = Budget(self.deadline, settings.memory_limit)  # every planner call's (the builtin's by the check)
        with stats.timing("grounding"):
            self.tester = ModelTester(
                self.space,
                traces,
                settings.init_facts,
                self.planner,
                self.check_resources,
                budget,
                settings.slack,
                settings.unjustified,
                settings.drop_traces,
                excuses,
                least,
                cuts,
                bool(settings.as_reached),
                settings.slack_ratio,
                settings.reorder,
            )
        self.traces = traces
        self.progress = progress
        self.cache: dict[tuple[ModelKey, tuple[int, ...]], list[TraceOutcome]] = {}
        self.searched: set[ModelKey] = set()  # every model tested through `test`, for the cache
        self.generated: set[ModelKey] = set()
        self.enumerated = 0  # models judged without `test`, each once by construction (BF), not kept
        self.current_cost = 0
        self.queue_size = 0
        self.last_report = 0.0
        self.found: list[ModelKey] = []  # passing models of the current iteration, for partial results

    def model(self, key: ModelKey) -> CandidateModel:
        return CandidateModel(self.space, key)

    def check_time(self) -> None:
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise BudgetStop(f"time limit of {self.settings.time_limit:g} s reached")

    @property
    def models_searched(self) -> int:
        return len(self.searched) + self.enumerated

    def _check_memory(self) -> None:
        limit = self.settings.memory_limit
        if limit is not None and peak_memory_mib() > limit:
            raise BudgetStop(f"memory limit of {limit} MiB reached")

    def check_resources(self) -> None:
        """The time and memory budgets, checked during long searches (C3)."""
        self.check_time()
        self._check_memory()

    def check_budget(self) -> None:
        """The time, model and memory budgets."""
        self.check_time()
        if self.settings.max_models is not None and self.models_searched >= self.settings.max_models:
            raise BudgetStop(f"model budget of {self.settings.max_models} reached")
        self._check_memory()

    def report(self, extra: dict | None = None, force: bool = False) -> None:
        """Progress, at most every 0.25 s unless `force`."""
        if self.progress is None:
            return
        now = time.perf_counter()
        if not force and now - self.last_report < 0.25:
            return
        self.last_report = now
        info = {
            "models_searched": self.models_searched,
            "queue": self.queue_size,
            "cost": self.current_cost,
            "elapsed": now - self.start,
            "c3_calls": self.tester.c3_calls,
        }
        if extra:
            info.update(extra)
        self.progress(info)

    def test(self, key: ModelKey, order: tuple[int, ...]) -> list[TraceOutcome]:
        """The model test on the traces `order`, cached, within the budgets; the model counts as searched."""
        cached = self.cache.get((key, order))
        if cached is not None:
            return cached
        self.check_budget()
        outcomes = self._model_test(key, list(order))
        self.cache[(key, order)] = outcomes
        self.searched.add(key)
        return outcomes

    def test_once(self, key: ModelKey) -> list[TraceOutcome]:
        """The model test on every trace, neither cached nor counted (a method that judges each model once)."""
        return self._model_test(key, None)

    def _model_test(self, key: ModelKey, order: list[int] | None) -> list[TraceOutcome]:
        """The model test, timed; Fast Downward stopped by a budget stops the search."""
        with self.stats.timing("model_tests"):
            try:
                return self.tester.test(self.model(key), order)
            except PlannerLimit as exc:
                reason = exc.reason
                if reason.startswith("time limit") and self.settings.time_limit is not None:
                    reason = f"time limit of {self.settings.time_limit:g} s"  # the engine had what was left of it
                raise BudgetStop(f"{reason} reached in {exc.planner}") from None

    def passes(self, outcomes: list[TraceOutcome], order) -> bool:
        return self.tester.passes(outcomes, order)

    def run(self) -> list[ModelKey]:
        """The candidates' keys, by the settings' method.

        A budget stop or an interrupt ends the search with the passing models found at
        the current cost, and is recorded in the stats.
        """
        stats = self.stats
        try:
            return self.method.search(self)
        except BudgetStop as exc:
            stats.complete, stats.stop_reason = False, exc.reason
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM / SIGHUP on the command line (errors.Interrupted)
            stats.complete, stats.stop_reason, stats.interrupted = False, getattr(exc, "reason", "interrupted"), True
        finally:
            self.report(force=True)
        return list(self.found)

    def weigh(self, keys: list[ModelKey]) -> list[Candidate]:
        """Weights (docs/spec.md §3): per trace, the number of minimal passing completions; normalised."""
        tester = self.tester
        everything = tuple(range(len(self.traces)))
        raw = []
        for key in keys:
            model = self.model(key)
            edits = tester.patch_edits(model)
            init_facts: dict[str, list[tuple[Atom, ...]]] = {}
            excused: dict[str, list[tuple[int, ...]]] = {}
            reordered: dict[str, list[tuple[tuple[int, int], ...]]] = {}
            failed: list[str] = []
            reached: list[str] = []
            count = 0
            cached = self.cache.get((key, everything))
            for t in everything:
                if cached is not None and len(cached) == len(everything):
                    outcome = cached[t]
                else:  # an online method tested only some traces, `test_once` caches none: test the others now
                    outcome = tester.test_group(model, edits, t)
                ctx = tester.contexts[t]
                name = ctx.trace.name
                if outcome.passed:
                    init_facts[name] = [tuple(ctx.atoms_of(mu)) for mu in outcome.passing]
                    if any(outcome.excused):
                        excused[name] = [tuple(i + 1 for i in e) for e in outcome.excused]
                    if any(outcome.reached):
                        reached.append(name)
                    if any(outcome.reordered):
                        reordered[name] = [tuple((k + 1, j + 1) for k, j in r) for r in outcome.reordered]
                    count += len(set(outcome.passing))  # a completion counts once, whichever variants pass with it
                else:
                    failed.append(name)
            raw.append((model, count, init_facts, failed, excused, reached, reordered))
        total = sum(r[1] for r in raw)
        out = []
        for model, count, init_facts, failed, excused, reached, reordered in raw:
            weight = (count / total) if total else 1.0 / max(len(raw), 1)
            if self.method.online:
                out.append(Candidate.learned(model, weight, init_facts, failed, count))
            else:  # a failed trace is one --drop-traces set aside
                out.append(Candidate.learned(model, weight, init_facts, [], count, set_aside=failed, excused=excused,
                                             as_reached=reached, reordered=reordered))  # fmt: skip
        return out

    def finish(self) -> None:
        """Fill in the counts, the total time and the peak memory."""
        stats, tester = self.stats, self.tester
        stats.models_generated = len(self.generated) + self.enumerated
        stats.models_searched = self.models_searched
        stats.c3_calls = tester.c3_calls
        stats.c3_cache_hits = tester.c3_cache_hits
        stats.tests = tester.tests
        stats.c3 = tester.c3_stats
        stats.phases["c3_search"] = stats.c3.search_seconds
        stats.phases["c3_m_tilde"] = stats.c3.m_tilde_seconds
        stats.seconds = time.perf_counter() - self.start
        stats.peak_memory_mib = peak_memory_mib()
