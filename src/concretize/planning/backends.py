"""One interface over the optimal planners: the in-process A*, Fast Downward, SymK and the portfolio.

A planning question is an `Instance`: a lifted model and problem (what the compiled
engines read, as PDDL) and the ground task with its search masks (what the builtin
planner reads). Every side may be given lazily, so the model search can hand a
patched ground task to the builtin planner without writing any PDDL, and the same
instance to an engine without building the masks.

Every planner has `solve(instance, bound=None, budget=UNLIMITED) -> Outcome`
(`Planner`): an optimal plan, or with `bound` an optimal one among those cheaper
than it; the outcome's status says whether it found one, proved there is none, or
stopped (planning/outcome.py). `make_planner` makes one by its name in the registry
(`PLANNERS`, planning/__init__.py). `auto` is the portfolio: the builtin A* for a small
number of expansions, then the compiled engine (`AUTO_ENGINE`) for what it left open.
The number is AUTO_WORK over the task's ground actions (an LM-cut evaluation costs about
30 µs per action in Python), at least AUTO_MIN_EXPANSIONS, and the builtin A* hands over
sooner once it has used AUTO_SECONDS of CPU: an expansion's cost grows with the successors
it evaluates as well, so the count alone gave Satellite 5's calls (497 actions, 33
expansions) 0.8-1 s each where Gripper's took 0.2 s (docs/benchmarks.md). AUTO_SECONDS is
more than the longest call the builtin A* answers in the scaling series' Gripper 1 (0.14 s,
where a hand-over costs 0.25-0.35 s) and less than a hand-over to the race costs elsewhere.
A caller that asks the same bounded question again and again (C3 on one trace, in model after
model) names it by a key: once a call of that key was handed over, the next ones get only
AUTO_MIN_EXPANSIONS and AUTO_AGAIN_SECONDS (enough for the calls answered at the root), until
one is answered in process; every AUTO_PROBE-th hand-over in a row the full share again, so a
question that became easy gets it back (Gripper 2-3, Satellite 5-6: every call of a trace
handed over, each after its full share; docs/benchmarks.md). The answers cannot change, only
who gives them.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Hashable
from functools import cached_property
from importlib import import_module
from typing import Protocol

from concretize.errors import InputError
from concretize.planning import PLANNERS
from concretize.planning.astar import SearchLimit, SearchResult, astar
from concretize.planning.grounding import Task, ground
from concretize.planning.outcome import UNLIMITED, Budget, Outcome, PlannerLimit, PlanResult, Status
from concretize.planning.search_problem import SearchProblem
from concretize.strips.model import Domain, Problem

__all__ = ["Budget", "Outcome", "PlanResult", "PlannerLimit", "Status"]

AUTO_WORK = 16_384  # expansions x ground actions the builtin A* may spend in `auto` before the engine takes over
AUTO_MIN_EXPANSIONS = 16
AUTO_SECONDS = 0.25  # CPU seconds the builtin A* may spend on one call in `auto` before the engine takes over
AUTO_AGAIN_SECONDS = 0.025  # ... on a call whose key's last call was handed over
AUTO_PROBE = 4  # every AUTO_PROBE-th hand-over of a key in a row, its next call gets the full share again
AUTO_ENGINE = "symk"  # the engine `auto` hands a call to (benchmarks/scaling.py, docs/benchmarks.md)
AUTO_RACE = True  # C3's hand-overs race SymK against Fast Downward's greedy search and A* (docs/benchmarks.md)


class Instance:
    """A planning question, built lazily from whichever side is at hand."""

    def __init__(
        self,
        domain: Domain | Callable[[], Domain],
        problem: Problem | Callable[[], Problem],
        task: Task | None = None,
        search: SearchProblem | Callable[[], SearchProblem] | None = None,
    ) -> None:
        self._domain = domain
        self._problem = problem
        self._task = task
        self._search = search

    @cached_property
    def domain(self) -> Domain:
        return self._domain() if callable(self._domain) else self._domain

    @cached_property
    def problem(self) -> Problem:
        return self._problem() if callable(self._problem) else self._problem

    @cached_property
    def task(self) -> Task:
        return self._task if self._task is not None else ground(self.domain, self.problem)

    @cached_property
    def search(self) -> SearchProblem:
        if self._search is None:
            return SearchProblem.from_task(self.task)
        return self._search() if callable(self._search) else self._search


class Planner(Protocol):
    """An optimal planner: `solve` answers with an `Outcome`, within the `Budget` it is given."""

    name: str
    calls: int
    expanded: int
    reads_ground_tasks: bool  # True: `solve` searches `instance.search` (C3 writes no PDDL for it)

    def solve(self, instance: Instance, bound: int | None = None, budget: Budget = UNLIMITED) -> Outcome: ...

    def close(self) -> None: ...


class _Stop(Exception):
    def __init__(self, status: Status, detail: str) -> None:
        super().__init__(detail)
        self.status, self.detail = status, detail


def budget_check(budget: Budget, then: Callable[[], None] | None = None) -> Callable[[], None] | None:
    """A search's check that stops it (`_Stop`) once `budget` is exceeded, after calling `then`."""
    if budget.deadline is None and budget.memory_mib is None:
        return then

    def check() -> None:
        if then is not None:
            then()
        over = budget.exceeded()
        if over is not None:
            raise _Stop(*over)

    return check


class BuiltinPlanner:
    """A* in this process, with (lazily evaluated) LM-cut by default for optimal and bounded calls.

    LM-cut is the bounded default by measurement (benchmarks/planner.py): it often
    proves "no cheaper plan" at the initial state, and while h_max is a little faster
    per call on the tiniest tasks (tenths of a millisecond), LM-cut is many times
    faster as soon as the search space grows (e.g. IPC tpp p05 at B = optimum).
    """

    name = "builtin"
    reads_ground_tasks = True  # it searches `instance.search`, never the PDDL sides

    def __init__(self, heuristic: str = "lmcut", bounded_heuristic: str = "lmcut") -> None:
        self.heuristic = heuristic
        self.bounded_heuristic = bounded_heuristic
        self.calls = 0
        self.expanded = 0

    def expansions_for(self, problem: SearchProblem, key: Hashable = None) -> int | None:
        """The expansions it may spend on `problem` before it hands the call over (None: no limit); `key` names
        the question for `handed` (None: none)."""
        return None

    def seconds_for(self, problem: SearchProblem, key: Hashable = None) -> float | None:
        """The CPU seconds it may spend on `problem` before it hands the call over (None: no limit)."""
        return None

    def handed(self, key: Hashable, over: bool) -> None:
        """That a call of question `key` was handed over (`over`) or answered in process."""

    def search(
        self,
        instance: Instance,
        bound: int | None,
        check: Callable[[], None] | None = None,
        max_expansions: int | None = None,
        max_seconds: float | None = None,
    ) -> SearchResult:
        """The A* search itself (raises `SearchLimit` past `max_expansions` or `max_seconds` of CPU, and whatever
        `check` raises)."""
        self.calls += 1
        h = self.heuristic if bound is None else self.bounded_heuristic
        try:
            result = astar(instance.search, bound, h, max_expansions, check, max_seconds)
        except SearchLimit as exc:
            self.expanded += exc.expanded
            raise
        self.expanded += result.expanded
        return result

    def solve(self, instance: Instance, bound: int | None = None, budget: Budget = UNLIMITED) -> Outcome:
        start = time.perf_counter()
        try:
            result = self.search(instance, bound, budget_check(budget))
        except _Stop as stop:
            return Outcome(stop.status, None, self.name, detail=stop.detail, seconds=time.perf_counter() - start)
        return self.outcome(instance, result, time.perf_counter() - start)

    def outcome(self, instance: Instance, result: SearchResult, seconds: float) -> Outcome:
        if result.plan is None:
            return Outcome(Status.NONE, None, self.name, result.expanded, seconds)
        acts = instance.task.actions
        steps = tuple((acts[i].operator, acts[i].args) for i in result.plan)
        return Outcome(Status.PLAN, PlanResult(steps, result.cost or 0), self.name, result.expanded, seconds)

    def close(self) -> None:
        pass


class EnginePlanner:
    """A compiled engine (Fast Downward or SymK, planning/fd.py) reading the instance as PDDL."""

    reads_ground_tasks = False  # it reads `instance.domain` and `instance.problem` as PDDL

    def __init__(self, engine) -> None:
        self._engine = engine
        self.name = engine.name
        self.title = engine.title
        self.calls = 0
        self.expanded = 0

    def solve(self, instance: Instance, bound: int | None = None, budget: Budget = UNLIMITED) -> Outcome:
        self.calls += 1
        result = self._engine.solve(instance.domain, instance.problem, bound, budget)
        self.expanded += result.expanded
        return Outcome(result.status, result.found, self.title, result.expanded, result.seconds, result.detail)

    def close(self) -> None:
        self._engine.close()


class FastDownwardPlanner(EnginePlanner):
    """Fast Downward's A* + LM-cut."""

    def __init__(self) -> None:
        from concretize.planning.fd import FastDownward

        super().__init__(FastDownward())


class SymkPlanner(EnginePlanner):
    """SymK's bidirectional symbolic uniform-cost search (`sym_bd`)."""

    def __init__(self) -> None:
        from concretize.planning.fd import SymK

        super().__init__(SymK())


class RacePlanner(EnginePlanner):
    """SymK, Fast Downward's greedy search and its bounded A* at once (planning/fd.py `Race`): for C3's bounded
    question only."""

    def __init__(self) -> None:
        from concretize.planning.fd import Race

        super().__init__(Race())

    @property
    def wins(self) -> Counter[str]:
        """The calls that each Fast Downward search answered before SymK, by its name (`greedy`, `astar`)."""
        return self._engine.wins


class AutoPlanner(BuiltinPlanner):
    """The portfolio: the builtin A* for a few expansions (`expansions`, else by the task's size, and at
    most AUTO_SECONDS of CPU; less for a question whose last call it handed over, module docstring),
    then the engine for the rest of the call.

    The engine is started only when a call first needs it. `refuter` is what C3 hands its
    bounded question to instead (learning/modeltest.py): any plan cheaper than the bound
    refutes, so SymK races Fast Downward's greedy search and bounded A* there.
    """

    name = "auto"

    def __init__(self, engine: str | None = None, expansions: int | None = None) -> None:
        super().__init__()
        self.engine_name = AUTO_ENGINE if engine is None else engine
        self.expansions = expansions
        self.handed_over = 0  # calls the engine answered
        self._streaks: dict[Hashable, int] = {}  # per question key: its calls handed over in a row
        self._engine: EnginePlanner | None = None
        self._refuter: RacePlanner | None = None
        self._proved: set[Hashable] = set()  # the question keys whose last hand-over was answered by a proof

    def expansions_for(self, problem: SearchProblem, key: Hashable = None) -> int:
        if self.expansions is not None:
            return self.expansions
        if self._again(key):
            return AUTO_MIN_EXPANSIONS
        return max(AUTO_MIN_EXPANSIONS, AUTO_WORK // max(1, len(problem.pre)))

    def seconds_for(self, problem: SearchProblem, key: Hashable = None) -> float | None:
        """AUTO_SECONDS (AUTO_AGAIN_SECONDS when `key`'s last call was handed over), unless `expansions` was
        given (then the count alone decides: tests)."""
        if self.expansions is not None:
            return None
        return AUTO_AGAIN_SECONDS if self._again(key) else AUTO_SECONDS

    def handed(self, key: Hashable, over: bool) -> None:
        if key is not None:
            self._streaks[key] = self._streaks.get(key, 0) + 1 if over else 0

    def _again(self, key: Hashable) -> bool:
        """Whether a call of `key` gets the short share: its last was handed over, not the AUTO_PROBE-th in a row."""
        streak = self._streaks.get(key, 0) if key is not None else 0
        return streak % AUTO_PROBE != 0

    @property
    def engine(self) -> EnginePlanner:
        if self._engine is None:
            self._engine = make_planner(self.engine_name)
        return self._engine

    @property
    def refuter(self) -> EnginePlanner:
        """The engine of C3's hand-overs: the race when `auto` hands over to SymK (AUTO_RACE), else the engine."""
        if not AUTO_RACE or self.engine_name != "symk":
            return self.engine
        if self._refuter is None:
            self._refuter = RacePlanner()
        return self._refuter

    def hand_over(self, instance: Instance, bound: int, budget: Budget = UNLIMITED, key: Hashable = None) -> Outcome:
        """C3's bounded question to the `refuter`; for a question (`key`) whose last hand-over was a proof, the
        race runs SymK alone for its first PROOF_RUNNERS_AFTER of CPU (planning/fd.py). The answer is the same."""
        refuter = self.refuter
        race = getattr(refuter, "_engine", None)
        expect = key is not None and key in self._proved and hasattr(race, "expect_proof")
        if expect:
            race.expect_proof = True
        try:
            outcome = refuter.solve(instance, bound, budget)
        finally:
            if expect:
                race.expect_proof = False
        if key is not None:
            if outcome.status is Status.NONE:
                self._proved.add(key)
            else:
                self._proved.discard(key)
        return outcome

    def solve(self, instance: Instance, bound: int | None = None, budget: Budget = UNLIMITED) -> Outcome:
        start = time.perf_counter()
        # a bounded question on a given problem, asked again in another model (the completion's C3): by name
        key = None if bound is None or callable(instance._problem) else (instance.problem.name, bound)
        try:
            search = instance.search
            result = self.search(instance, bound, budget_check(budget), self.expansions_for(search, key),
                                 self.seconds_for(search, key))  # fmt: skip
        except _Stop as stop:
            return Outcome(stop.status, None, self.name, detail=stop.detail, seconds=time.perf_counter() - start)
        except SearchLimit:
            self.handed_over += 1
            self.handed(key, True)
            return self.engine.solve(instance, bound, budget)
        self.handed(key, False)
        return self.outcome(instance, result, time.perf_counter() - start)

    def close(self) -> None:
        for engine in (self._engine, self._refuter):
            if engine is not None:
                engine.close()


def make_planner(name: str) -> Planner:
    """A new planner of the registry's class called `name` (planning/__init__.py `PLANNERS`)."""
    if name not in PLANNERS:
        raise InputError(f"unknown planner '{name}' (choose one of: {', '.join(PLANNERS)})")
    module, _, cls = PLANNERS[name][0].partition(":")
    return getattr(import_module(module), cls)()


def optimal_plan(
    domain: Domain, problem: Problem, planner: Planner | None = None, budget: Budget = UNLIMITED
) -> PlanResult | None:
    """An optimal plan for `problem` in `domain`, or None if it is unsolvable (raises if the planner stopped)."""
    return (planner or BuiltinPlanner()).solve(Instance(domain, problem), budget=budget).answer()
