"""One interface over the two optimal planners: the in-process A* and Fast Downward.

A planning question is an `Instance`: a lifted model and problem (what Fast
Downward reads, as PDDL) and the ground task with its search masks (what the
builtin planner reads). Every side may be given lazily, so the model search can
hand a patched ground task to the builtin planner without writing any PDDL, and
the same instance to Fast Downward without building the masks.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

from concretize.errors import InputError
from concretize.planning import PLANNERS
from concretize.planning.astar import astar
from concretize.planning.grounding import Task, ground
from concretize.planning.search_problem import SearchProblem
from concretize.strips.model import Domain, Problem
from concretize.strips.plans import Plan, Step


@dataclass(frozen=True)
class PlanResult:
    """A plan with its cost (in the instance's cost model)."""

    steps: tuple[Step, ...]
    cost: int

    @property
    def plan(self) -> Plan:
        return Plan(self.steps)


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

    def solve(self, instance: Instance, bound: int | None = None) -> PlanResult | None:
        """An optimal plan, or with `bound` some plan cheaper than it; None if there is none."""
        self.calls += 1
        h = self.heuristic if bound is None else self.bounded_heuristic
        result = astar(instance.search, bound=bound, heuristic=h)
        self.expanded += result.expanded
        if result.plan is None:
            return None
        acts = instance.task.actions
        steps = tuple((acts[i].operator, acts[i].args) for i in result.plan)
        return PlanResult(steps, result.cost or 0)


class FastDownwardPlanner:
    """Fast Downward A* + LM-cut, reading the instance as PDDL.

    `deadline` (a `time.perf_counter()` value) and `memory_limit_mib` bound every search
    it runs; a search stopped by either raises `fd.PlannerLimit`.
    """

    name = "fd"
    reads_ground_tasks = False  # it reads `instance.domain` and `instance.problem` as PDDL

    def __init__(self) -> None:
        from concretize.planning.fd import FastDownward

        self._fd = FastDownward()
        self.calls = 0
        self.expanded = 0
        self.deadline: float | None = None
        self.memory_limit_mib: int | None = None

    def solve(self, instance: Instance, bound: int | None = None) -> PlanResult | None:
        self.calls += 1
        time_limit = None if self.deadline is None else max(0.01, self.deadline - time.perf_counter())
        result = self._fd.solve(instance.domain, instance.problem, bound, time_limit, self.memory_limit_mib)
        self.expanded += result.expanded
        if result.steps is None:
            return None
        return PlanResult(result.steps, result.cost if result.cost is not None else len(result.steps))

    def close(self) -> None:
        self._fd.close()


Planner = BuiltinPlanner | FastDownwardPlanner


def make_planner(name: str) -> Planner:
    """The planner backend called `name` (`builtin` or `fd`)."""
    if name == "builtin":
        return BuiltinPlanner()
    if name == "fd":
        return FastDownwardPlanner()
    raise InputError(f"unknown planner '{name}' (choose one of: {', '.join(PLANNERS)})")


def optimal_plan(domain: Domain, problem: Problem, planner: Planner | None = None) -> PlanResult | None:
    """An optimal plan for `problem` in `domain`, or None if it is unsolvable."""
    return (planner or BuiltinPlanner()).solve(Instance(domain, problem))
