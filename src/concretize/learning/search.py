"""Model-space search for candidate models: brute force (BF, paper III.E), sample-based (SS, III.F),
online (OS, III.G).

All three search canonical models by cost (number of edits), for sigma = 1, 2, ...
new predicates up to `max_predicates`, each phase bounded by `max_changes`. When the
first passing model of cost c appears, every model of cost c (BF) or every queued one
(SS, OS) is judged and the passing ones are the candidates. BF judges every canonical
model, testing those its walk (enumeration.py) cannot refute by their ancestors'
failures and counting the rest (counting.py); SS is a uniform-cost search that expands a failing
model only by the repairs of a failure (repairs.py); OS runs SS one trace at a time,
seeding each iteration with the previous candidates, and when they cannot be extended
to explain the new trace within the bounds it restarts that iteration from M~ with
every trace so far (our extension; `pure_os` is the paper's OS, which ends empty there).
"""

from __future__ import annotations

import resource
import time
from collections.abc import Callable
from dataclasses import replace

from concretize.errors import InputError
from concretize.learning.candidates import Candidate
from concretize.learning.counting import level_sizes
from concretize.learning.enumeration import ModelEnumerator, parent
from concretize.learning.modelspace import CandidateModel, ModelKey, ModelSpace
from concretize.learning.modeltest import ModelTester, TraceOutcome
from concretize.learning.repairs import RepairGenerator, disjoint_count
from concretize.learning.settings import LearnSettings
from concretize.learning.stats import Iteration, LearnStats
from concretize.planning.backends import make_planner
from concretize.planning.outcome import Budget, PlannerLimit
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
        excuses: int | None = None,
        least: list[int] | None = None,
        cuts: dict[int, tuple[int, ...]] | None = None,
    ) -> None:
        self.settings = settings
        self.stats = stats
        self.space = ModelSpace(domain, settings.max_arity)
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
                self._check_resources,
                budget,
                settings.slack,
                settings.unjustified,
                settings.drop_traces,
                excuses,
                least,
                cuts,
                bool(settings.as_reached),
                settings.slack_ratio,
            )
        self.traces = traces
        self.progress = progress
        self.cache: dict[tuple[ModelKey, tuple[int, ...]], list[TraceOutcome]] = {}
        self.searched: set[ModelKey] = set()  # SS and OS: every model tested, for the cache
        self.generated: set[ModelKey] = set()
        self.enumerated = 0  # BF: models judged, each once by construction (enumeration.py), not kept
        self.current_cost = 0
        self.queue_size = 0
        self.last_report = 0.0
        self.found: list[ModelKey] = []  # passing models of the current iteration, for partial results

    def model(self, key: ModelKey) -> CandidateModel:
        return CandidateModel(self.space, key)

    def _check_time(self) -> None:
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise BudgetExceeded(f"time limit of {self.settings.time_limit:g} s reached")

    @property
    def models_searched(self) -> int:
        return len(self.searched) + self.enumerated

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
        if self.settings.max_models is not None and self.models_searched >= self.settings.max_models:
            raise self._model_budget()
        self._check_memory()

    def _model_budget(self) -> BudgetExceeded:
        return BudgetExceeded(f"model budget of {self.settings.max_models} reached")

    def _report(self, extra: dict | None = None, force: bool = False) -> None:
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
        cached = self.cache.get((key, order))
        if cached is not None:
            return cached
        self._check_budget()
        outcomes = self._model_test(key, list(order))
        self.cache[(key, order)] = outcomes
        self.searched.add(key)
        return outcomes

    def brute_force(self) -> list[ModelKey]:
        """BF: every canonical model by cost, each judged once; the passing ones of the first cost
        that has any.

        A level of cost c is judged by a walk down the tree of `enumeration.py` to depth c,
        testing the models on the way for their failures. Every model containing a failing
        model Q passes only if the edits it adds to Q repair each trace Q fails, and those
        lie on known (operator, list) pairs (docs/search.md, "Brute force by refutation"):
        a subtree whose every model misses some of them within the edits left is refuted
        whole, without being walked, and at depth c only the children of Q that repair every
        trace it fails (`RepairGenerator.final_repairs`) go through the model test. The
        level's size is counted (`counting.py`), not listed, and nothing grows with it: the
        walk holds its path.
        """
        s = self.settings
        self.found = []
        self.enumerated += 1
        root = self._test_once(())
        if self._passes(root, self.traces):
            return [()]
        enum = ModelEnumerator(self.space, s.max_arity, s.max_predicates)
        # No model has more edits than its predicates can hold: levels past that are empty (not counted, not walked).
        top = min(s.max_changes, s.max_predicates * sum(len(u) for u in enum.universe))
        every = level_sizes(enum, top, self._check_resources)  # the counts depend on sigma only through n
        self.stats.model_space = sum(sum(counts) for counts in every)
        for sigma in range(1, s.max_predicates + 1):
            self._check_resources()
            enum = ModelEnumerator(self.space, s.max_arity, sigma)
            gen = RepairGenerator(self.space, s.max_arity, sigma, s.max_changes)
            sizes = every[: sigma + 1]
            for cost in range(1, top + 1):
                self.current_cost = cost
                # an earlier phase judged every model with fewer predicates
                size = sum(sizes[n][cost] for n in range(sigma + 1)) if sigma == 1 else sizes[sigma][cost]
                if s.max_models is not None and self.models_searched + size > s.max_models:
                    raise BudgetExceeded(
                        f"model budget of {s.max_models} reached: BF judges whole cost levels, "
                        f"and the next one has {size} models"
                    )
                self._judge(enum, gen, (), root, (), cost, sigma)
                self.enumerated += size
                if self.found:
                    return list(self.found)
        return []

    def _judge(
        self,
        enum: ModelEnumerator,
        gen: RepairGenerator,
        key: ModelKey,
        outcomes: list[TraceOutcome],
        open_: tuple[int, ...],
        left: int,
        sigma: int,
    ) -> None:
        """Judge the descendants of the failing model `key` with `left` edits more and, in phase
        `sigma` > 1, exactly `sigma` predicates; the passing ones go to `self.found`.

        `open_`: the repairs the ancestors still need, each a mask of (operator, list) pairs
        one of the edits added from here on must lie on.
        """
        self._check_budget()
        self._report({"sigma": sigma, "tested": self.tester.tests})
        model = self.model(key)
        with self.stats.timing("successors"):
            needs = (*open_, *(gen.repair_lists(model, o, self.tester) for o in outcomes))
            if not _hittable(needs, left):
                return
            exact = None if sigma == 1 else sigma
            if left == 1:
                final = gen.final_repairs(model, outcomes, self.tester)
                live = {c for c in final if parent(c) == key and (exact is None or len(c) == exact)}
                if not live:
                    return
                chosen = [c for c, pair in enum.extensions(key, exact) if c in live and _hits_all(needs, pair)]
        if left == 1:
            for child in chosen:
                self._check_time()
                if self._passes(self._test_once(child), self.traces):
                    self.found.append(child)
            return
        for child, pair in enum.extensions(key):
            if len(child) + left - 1 < sigma:
                continue  # each edit adds at most one predicate
            rest = tuple(n for n in needs if not n & pair)
            if not _hittable(rest, left - 1):
                continue
            self._judge(enum, gen, child, self._test_once(child), rest, left - 1, sigma)

    def _test_once(self, key: ModelKey) -> list[TraceOutcome]:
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
                raise BudgetExceeded(f"{reason} reached in {exc.planner}") from None

    def _passes(self, outcomes: list[TraceOutcome], order) -> bool:
        return self.tester.passes(outcomes, order)

    def ucs(self, seeds: list[ModelKey], order: tuple[int, ...], extra: dict) -> list[ModelKey]:
        """SS: uniform-cost search from `seeds` by repairs; the passing models of the first passing cost.

        One cost level at a time, and within a level first the models that can pass (a
        successor that repairs every trace its parent fails, `RepairGenerator.expand`):
        the others cannot, so they are tested only if no model of the level passes, for the
        failures that expand them (docs/search.md, "Which failure SS repairs").
        """
        s = self.settings
        start_sigma = max([1, *(len(k) for k in seeds)])
        for sigma in range(start_sigma, s.max_predicates + 1):
            gen = RepairGenerator(self.space, s.max_arity, sigma, s.max_changes)
            levels: dict[int, dict[ModelKey, bool]] = {}  # cost -> model -> whether it can pass
            for k in seeds:
                _add(levels, k, self.model(k).cost, True)
            self.generated.update(seeds)
            self.found = []
            while levels:
                cost = min(levels)
                level = levels.pop(cost)
                self.current_cost = cost
                hopeful = [k for k, h in level.items() if h]
                failing = []
                for i, key in enumerate([*hopeful, *(k for k, h in level.items() if not h)]):
                    if i == len(hopeful) and (self.found or cost == s.max_changes):
                        break  # the rest cannot pass and will not be expanded
                    self.queue_size = sum(map(len, levels.values())) + len(level) - i - 1
                    self._report({**extra, "sigma": sigma})
                    outcomes = self.test(key, order)
                    if self._passes(outcomes, order):
                        self.found.append(key)
                    else:
                        failing.append((key, outcomes))
                if self.found:
                    return list(self.found)
                with self.stats.timing("successors"):  # a budget stop inside still counts its time
                    for j, (key, outcomes) in enumerate(failing):
                        if j % 64 == 0:
                            self._check_budget()
                        can_pass, others = gen.expand(self.model(key), outcomes, self.tester)
                        for k in sorted(can_pass):
                            _add(levels, k, cost + 1, True)
                        for k in sorted(others):
                            _add(levels, k, cost + 1, False)
                        self.generated.update(can_pass, others)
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
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM / SIGHUP on the command line (errors.Interrupted)
            stats.complete, stats.stop_reason, stats.interrupted = False, getattr(exc, "reason", "interrupted"), True
        finally:
            self._report(force=True)
        return list(self.found)

    def _offline(self) -> list[ModelKey]:
        """BF, or SS: one uniform-cost search from M~ on every trace."""
        if self.settings.method == "bf":
            return self.brute_force()
        return self.ucs([()], tuple(range(len(self.traces))), {})

    def _online(self) -> list[ModelKey]:
        """OS: SS on trace k (with --recheck: then traces 1..k-1), seeded with iteration k-1's candidates;
        on a dead end (no candidate within the bounds) SS from M~ on traces 1..k, unless `pure_os`."""
        n = len(self.traces)
        keys: list[ModelKey] = [()]
        for k in range(n):
            order = (k, *range(k)) if self.settings.recheck else (k,)
            before = self.models_searched
            extra = {"trace": k + 1, "traces": n}
            seeds, keys = keys, self.ucs(keys, order, extra)
            restarted = not keys and not self.settings.pure_os and seeds != [()]
            if restarted:  # docs/search.md, "Online search that does not end empty"
                keys = self.ucs([()], (k, *range(k)), {**extra, "restart": True})
            self.stats.iterations.append(
                Iteration(self.traces[k].name, len(keys), self.models_searched - before, restarted)
            )
            if not keys:
                break
        return keys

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
            failed: list[str] = []
            reached: list[str] = []
            count = 0
            cached = self.cache.get((key, everything))
            for t in everything:
                if cached is not None and len(cached) == len(everything):
                    outcome = cached[t]
                else:  # OS tested only some traces (BF keeps no cache): test the others now
                    outcome = tester.test_group(model, edits, t)
                ctx = tester.contexts[t]
                name = ctx.trace.name
                if outcome.passed:
                    init_facts[name] = [tuple(ctx.atoms_of(mu)) for mu in outcome.passing]
                    if any(outcome.excused):
                        excused[name] = [tuple(i + 1 for i in e) for e in outcome.excused]
                    if any(outcome.reached):
                        reached.append(name)
                    count += len(set(outcome.passing))  # a completion counts once, whichever variants pass with it
                else:
                    failed.append(name)
            raw.append((model, count, init_facts, failed, excused, reached))
        total = sum(r[1] for r in raw)
        out = []
        for model, count, init_facts, failed, excused, reached in raw:
            weight = (count / total) if total else 1.0 / max(len(raw), 1)
            if self.settings.method == "os":
                out.append(Candidate.learned(model, weight, init_facts, failed, count))
            else:  # a failed trace is one --drop-traces set aside
                out.append(Candidate.learned(model, weight, init_facts, [], count, set_aside=failed, excused=excused,
                                             as_reached=reached))  # fmt: skip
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


def _hits_all(needs: tuple[int, ...], pair: int) -> bool:
    return all(n & pair for n in needs)


def _hittable(needs: tuple[int, ...], edits: int) -> bool:
    """Whether `edits` edits can lie on a pair of every mask in `needs`: exactly up to two edits,
    by the pairwise disjoint masks (each needs an edit of its own) beyond."""
    if not needs:
        return True
    if edits == 0 or 0 in needs:
        return False
    if edits <= 2:
        smallest = min(needs, key=int.bit_count)
        rest = smallest
        while rest:
            bit = rest & -rest
            rest ^= bit
            if _hittable(tuple(n for n in needs if not n & bit), edits - 1):
                return True
        return False
    return disjoint_count(needs) <= edits


def _add(levels: dict[int, dict[ModelKey, bool]], key: ModelKey, cost: int, hopeful: bool) -> None:
    """Queue `key` at `cost`; a model queued as one that can pass stays one."""
    level = levels.setdefault(cost, {})
    if not level.get(key, False):
        level[key] = hopeful


def search_models(
    domain: Domain,
    traces: list[Trace],
    settings: LearnSettings,
    progress: Progress | None = None,
    must_excuse: frozenset[str] = frozenset(),
    detours: dict[str, tuple[int, ...]] | None = None,
) -> tuple[list[Candidate], LearnStats]:
    """The weighted candidates of `domain` (M~) that explain `traces` (C1, C2, C3 on every trace), and the stats.

    With `settings.unjustified`, the fewest excused steps over all traces first: one search per
    total, from one per trace of `must_excuse` (traces no model within the bounds explains whole,
    noise.py) up, until one has candidates; with `settings.as_reached`, the same over the traces judged by the
    state they reached, from one. With `settings.cut_detours`, the same over the cuts of
    `detours` (trace -> the steps of its detour finding), from the smallest total that cuts one.
    """
    settings.check()
    if not traces:
        raise InputError("learning needs at least one trace")
    stats = LearnStats(method=settings.method, planner=settings.planner, traces=len(traces))
    start = time.perf_counter()
    least = [int(t.name in must_excuse) for t in traces]
    totals: list[int | None] | range = [None]
    cuts = None
    if settings.unjustified:
        totals = range(sum(least), settings.unjustified * len(traces) + 1)
    elif settings.as_reached:  # judged by the end is weaker than whole: total 0's models pass at 1 too
        totals = range(max(sum(least), 1), min(settings.as_reached, len(traces)) + 1)
    elif settings.cut_detours and detours:
        cuts = {i: detours[t.name] for i, t in enumerate(traces) if t.name in detours}
        least = [len(cuts[i]) if least[i] and i in cuts else least[i] for i in range(len(traces))]
        totals = _cut_totals(cuts, least)
    searched = generated = 0
    for excuses in totals:
        tier = settings
        if settings.time_limit is not None:
            left = settings.time_limit - (time.perf_counter() - start)
            tier = replace(settings, time_limit=max(left, 1e-3))
        search = ModelSearch(domain, traces, tier, stats, progress, excuses, least, cuts)
        keys = search.run()
        if excuses is not None:
            stats.excused_tiers.append({"excused": excuses, "models_searched": search.models_searched})
        if keys or not stats.complete or excuses == totals[-1]:
            break
        searched += search.models_searched
        generated += len(search.generated) + search.enumerated
    with stats.timing("weights"):
        candidates = search.weigh(keys)
    search.finish()
    stats.models_searched += searched
    stats.models_generated += generated
    stats.seconds = time.perf_counter() - start
    if settings.method == "os":
        stats.fail_earlier_trace = sum(1 for c in candidates if c.failed_traces)
    return candidates, stats


def _cut_totals(cuts: dict[int, tuple[int, ...]], least: list[int]) -> list[int]:
    """The totals of cut steps to search, smallest first: every sum of some traces' cuts (those `least` needs
    always among them) that cuts at least one step."""
    sums = {sum(least)}
    for i, cut in cuts.items():
        if not least[i]:
            sums |= {x + len(cut) for x in sums}
    return sorted(x for x in sums if x > 0)
