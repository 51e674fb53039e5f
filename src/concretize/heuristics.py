"""Admissible heuristics on bitset STRIPS tasks: blind, h_max and LM-cut.

Each heuristic is built once per search problem and called on states (ints); it
returns an int estimate or `None` for a state from which the goal is unreachable.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from concretize.planner import SearchProblem

Heuristic = Callable[[int], "int | None"]


def _bits(mask: int) -> list[int]:
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return out


def blind(problem: SearchProblem) -> Heuristic:
    """0 on non-goal states' estimate floor: the cheapest action cost (or 0)."""
    cheapest = min(problem.cost, default=0)
    goal, goal_neg = problem.goal, problem.goal_neg

    def h(state: int) -> int:
        return 0 if (state & goal == goal and not state & goal_neg) else cheapest

    return h


def hmax(problem: SearchProblem) -> Heuristic:
    """h_max: the costliest goal atom in the delete relaxation (negations ignored)."""
    if all(c == 1 for c in problem.cost):
        return _hmax_unit(problem)
    return _HMaxDijkstra(problem).value


def _hmax_unit(problem: SearchProblem) -> Heuristic:
    actions = list(zip(problem.pre, problem.add, strict=True))
    goal = problem.goal

    def h(state: int) -> int | None:
        reached = state
        level = 0
        pending = actions
        while reached & goal != goal:
            new = reached
            rest = []
            for pre, add in pending:
                if pre & reached == pre:
                    new |= add
                else:
                    rest.append((pre, add))
            if new == reached:
                return None
            reached = new
            pending = rest
            level += 1
        return level

    return h


class _RelaxedGraph:
    """Fact/action incidence lists for Dijkstra-style relaxed exploration."""

    def __init__(self, problem: SearchProblem) -> None:
        n = problem.n_facts
        self.true_fact = n  # precondition of actions with an empty precondition
        self.goal_fact = n + 1
        self.n = n + 2
        self.pre: list[list[int]] = [(_bits(p) or [self.true_fact]) for p in problem.pre]
        self.add: list[list[int]] = [_bits(a) for a in problem.add]
        self.cost: list[int] = list(problem.cost)
        goal_pre = _bits(problem.goal) or [self.true_fact]
        self.pre.append(goal_pre)
        self.add.append([self.goal_fact])
        self.cost.append(0)
        self.goal_action = len(self.cost) - 1
        self.pre_of: list[list[int]] = [[] for _ in range(self.n)]
        for a, pres in enumerate(self.pre):
            for f in pres:
                self.pre_of[f].append(a)

    def explore(self, state: int, cost: list[int]) -> tuple[list[float], list[int]]:
        """h_max of every fact and the precondition choice (max-cost precondition) of every action."""
        inf = float("inf")
        hv: list[float] = [inf] * self.n
        pcf = [-1] * len(cost)
        unsat = [len(p) for p in self.pre]
        heap: list[tuple[float, int]] = []
        for f in _bits(state):
            if f < self.true_fact:
                hv[f] = 0
                heap.append((0, f))
        hv[self.true_fact] = 0
        heap.append((0, self.true_fact))
        heapq.heapify(heap)
        pre_of, add = self.pre_of, self.add
        while heap:
            c, f = heapq.heappop(heap)
            if c > hv[f]:
                continue
            if f == self.goal_fact:
                break
            for a in pre_of[f]:
                unsat[a] -= 1
                if unsat[a] == 0:
                    pcf[a] = f
                    ca = c + cost[a]
                    for g in add[a]:
                        if ca < hv[g]:
                            hv[g] = ca
                            heapq.heappush(heap, (ca, g))
        return hv, pcf


class _HMaxDijkstra:
    def __init__(self, problem: SearchProblem) -> None:
        self.graph = _RelaxedGraph(problem)

    def value(self, state: int) -> int | None:
        hv, _ = self.graph.explore(state, self.graph.cost)
        g = hv[self.graph.goal_fact]
        return None if g == float("inf") else int(g)


class LMCut:
    """The LM-cut heuristic (Helmert & Domshlak 2009) with full h_max recomputation."""

    def __init__(self, problem: SearchProblem) -> None:
        self.graph = _RelaxedGraph(problem)

    def __call__(self, state: int) -> int | None:
        g = self.graph
        cost = list(g.cost)
        h = 0
        inf = float("inf")
        while True:
            hv, pcf = g.explore(state, cost)
            if hv[g.goal_fact] == inf:
                return None
            if hv[g.goal_fact] == 0:
                return h
            # Goal zone: facts from which the goal is reached by zero-cost actions.
            zone = {g.goal_fact}
            stack = [g.goal_fact]
            adders: dict[int, list[int]] = {}
            for a, p in enumerate(pcf):
                if p >= 0:
                    for f in g.add[a]:
                        adders.setdefault(f, []).append(a)
            while stack:
                f = stack.pop()
                for a in adders.get(f, ()):
                    if cost[a] == 0:
                        p = pcf[a]
                        if p not in zone:
                            zone.add(p)
                            stack.append(p)
            # Facts reached from the state without entering the goal zone; the cut
            # is every action leaving that region into the zone.
            before = {f for f in _bits(state) if f < g.true_fact}
            before.add(g.true_fact)
            stack = list(before)
            cut: set[int] = set()
            while stack:
                f = stack.pop()
                for a in g.pre_of[f]:
                    if pcf[a] != f:
                        continue
                    for q in g.add[a]:
                        if q in zone:
                            cut.add(a)
                        elif q not in before:
                            before.add(q)
                            stack.append(q)
            m = min(cost[a] for a in cut)
            if m == 0:  # only zero-cost actions left in the cut: no further progress
                return h
            h += m
            for a in cut:
                cost[a] -= m


def make(name: str, problem: SearchProblem) -> Heuristic:
    """The heuristic called `name` (`blind`, `hmax` or `lmcut`) for `problem`."""
    if name == "blind":
        return blind(problem)
    if name == "hmax":
        return hmax(problem)
    if name == "lmcut":
        return LMCut(problem)
    raise ValueError(f"unknown heuristic '{name}' (choose blind, hmax or lmcut)")
