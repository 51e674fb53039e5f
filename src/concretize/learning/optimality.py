"""The optimality test C3 for the builtin planner, with M~'s exact distances as heuristic.

Every plan that is strictly executable in a model M (M~ plus edits) is one in M~
too, with the same M~ facts along the way, since edits only add new-predicate
atoms. So the exact goal distance in M~ of a state's M~ part, h~*, is an
admissible and consistent heuristic for every model of the search. It is computed
once per trace by a forward exploration of the M~ states s with g(s) + LM-cut(s)
below the trace's cost (every state on a cheaper plan of any model projects into
that region) and a backward Dijkstra from its goal states; the exploration uses
all of M~'s actions, since a model may need actions M~ finds useless. A bounded
A* with h~* walks straight to a cheaper plan where the model still allows one,
and prunes at once where the model blocks M~'s shortcuts.

When M~'s region is larger than `max_states`, the oracle gives up and the
generic planner is used instead.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable

from concretize.planning.heuristics import LMCut, hmax
from concretize.planning.search_problem import SearchProblem, path_to


class DistanceOracle:
    """Exact goal distances in M~ for the states cheaper than a bound."""

    def __init__(
        self, base: SearchProblem, bound: int, max_states: int = 100_000, check: Callable[[], None] | None = None
    ) -> None:
        self.bound = bound
        self.distance: dict[int, int] | None = self._explore(base, bound, max_states, check)

    @property
    def usable(self) -> bool:
        return self.distance is not None

    @staticmethod
    def _explore(
        p: SearchProblem, bound: int, max_states: int, check: Callable[[], None] | None
    ) -> dict[int, int] | None:
        """Distances of the region; `check` is called now and then and may raise to stop (a budget)."""
        lmcut = LMCut(p)
        cheap = hmax(p)  # h_max <= LM-cut: a cheap first filter
        estimate: dict[int, int | None] = {}
        acts = [
            (pre, neg, add, dele, cost)
            for pre, neg, add, dele, cost in zip(p.pre, p.neg, p.add, p.delete, p.cost, strict=True)
        ]
        g: dict[int, int] = {p.init: 0}
        preds: dict[int, list[tuple[int, int]]] = {p.init: []}
        heap = [(0, p.init)]
        goals = []
        popped = 0
        while heap:
            gs, s = heapq.heappop(heap)
            if gs > g[s]:
                continue
            popped += 1
            if check is not None and popped % 256 == 0:
                check()
            if s & p.goal == p.goal and not s & p.goal_neg:
                goals.append(s)
            for pre, neg, add, dele, cost in acts:
                if s & pre != pre or s & neg:
                    continue
                t = (s & ~dele) | add
                gt = gs + cost
                if gt >= bound:
                    continue
                h = estimate.get(t, -1)
                if h == -1:
                    # Capped: once an estimate reaches bound - g the state is pruned; a capped
                    # value is still a lower bound, so the cache stays admissible.
                    h = cheap(t, bound - gt)
                    if h is not None and gt + h < bound:
                        h = lmcut(t, bound - gt)
                    estimate[t] = h
                if h is None or gt + h >= bound:
                    continue
                preds.setdefault(t, []).append((s, cost))
                old = g.get(t)
                if old is None or gt < old:
                    if old is None and len(g) >= max_states:
                        return None
                    g[t] = gt
                    heapq.heappush(heap, (gt, t))
        dist: dict[int, int] = {s: 0 for s in goals}
        heap = [(0, s) for s in goals]
        heapq.heapify(heap)
        while heap:
            d, s = heapq.heappop(heap)
            if d > dist[s]:
                continue
            for q, cost in preds.get(s, ()):
                nd = d + cost
                if nd < dist.get(q, bound):
                    dist[q] = nd
                    heapq.heappush(heap, (nd, q))
        return dist

    def cheaper_plan(self, p: SearchProblem, new_facts: int) -> list[int] | None:
        """Some plan of `p` (a model's patched task) cheaper than the bound, or None.

        `new_facts` masks the model's new-predicate atoms: the rest of a state is its M~ part.
        """
        assert self.distance is not None
        dist, bound = self.distance, self.bound
        mask = ~new_facts
        init = p.init
        h0 = dist.get(init & mask)
        if h0 is None or h0 >= bound:
            return None
        acts = list(zip(p.pre, p.neg, p.add, p.delete, p.cost, range(len(p.pre)), strict=True))
        goal, goal_neg = p.goal, p.goal_neg
        best = {init: 0}
        parent: dict[int, tuple[int, int]] = {}
        counter = 0
        heap = [(h0, 0, counter, init)]
        while heap:
            _, gs, _, s = heapq.heappop(heap)
            if gs > best[s]:
                continue
            if s & goal == goal and not s & goal_neg:
                return path_to(s, parent)
            for pre, neg, add, dele, cost, i in acts:
                if s & pre != pre or s & neg:
                    continue
                t = (s & ~dele) | add
                gt = gs + cost
                h = dist.get(t & mask)
                if h is None or gt + h >= bound:
                    continue
                old = best.get(t)
                if old is not None and old <= gt:
                    continue
                best[t] = gt
                parent[t] = (s, i)
                counter += 1
                heapq.heappush(heap, (gt + h, gt, counter, t))
        return None
