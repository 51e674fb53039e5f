"""The in-process optimal planner: A* on bitset states with an admissible heuristic.

It searches a `SearchProblem` (search_problem.py), the planner's view of a ground
task. Before searching, actions that are not relaxed-reachable from the initial state or not
relevant to the goal are dropped; neither can be part of an optimal plan.

`astar(problem, bound=B)` is the bounded mode used by the optimality test C3: it
returns some plan cheaper than B, or `None` once it has proved that none exists.
Without a bound it returns an optimal plan. Ties are broken deterministically.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from heapq import heappop, heappush

from concretize.planning import heuristics
from concretize.planning.search_problem import SearchProblem, path_to


@dataclass
class SearchResult:
    """A plan (action indices into the problem given to `astar`) or None, with statistics."""

    plan: list[int] | None
    cost: int | None
    expanded: int = 0
    generated: int = 0
    pruned_actions: int = 0
    initial_h: int | None = None  # the heuristic at the initial state (None: a dead end or past the bound)

    @property
    def solved(self) -> bool:
        return self.plan is not None


def relevant_actions(p: SearchProblem) -> list[int] | None:
    """Indices of actions both relaxed-reachable and goal-relevant; None if the goal is unreachable.

    An action is relevant if it adds a needed fact that its own precondition does not
    already require, or deletes a fact that must be false (a negative goal or a negative
    precondition of a relevant action). Dropping all other actions from a plan keeps it
    valid and no more costly, so no optimal plan is lost.
    """
    pre, add = p.pre, p.add
    reached = p.init
    pending = range(len(pre))
    reachable: list[int] = []
    grew = True
    while grew:
        grew = False
        rest = []
        for i in pending:
            if pre[i] & reached == pre[i]:
                reachable.append(i)
                if add[i] & ~reached:
                    reached |= add[i]
                    grew = True
            else:
                rest.append(i)
        pending = rest
    if p.goal & reached != p.goal:
        return None
    neg, delete = p.neg, p.delete
    need, need_false = p.goal, p.goal_neg
    relevant: list[int] = []
    grew = True
    while grew:
        grew = False
        rest = []
        for i in reachable:
            if add[i] & ~pre[i] & need or delete[i] & need_false:
                relevant.append(i)
                need |= pre[i]
                need_false |= neg[i]
                grew = True
            else:
                rest.append(i)
        reachable = rest
    relevant.sort()
    return relevant


CHECK_INTERVAL = 32  # expansions between two calls of a search's budget check (an LM-cut expansion can take 80 ms)
BOUNDED_WEIGHT = 3  # queue order g + 3h in bounded mode (chosen with benchmarks/planner.py)


class _Estimates:
    """Cached values of one heuristic: exact ones, and lower bounds cut short at a slack.

    For LM-cut, the landmarks of each state with an exact value are kept until the
    state is expanded: (their total cost, action -> cost of the landmarks containing it).
    """

    def __init__(self, h: heuristics.Heuristic) -> None:
        self.h = h
        self.exact: dict[int, int | None] = {}
        self.partial: dict[int, int] = {}
        self.landmarks: dict[int, tuple[int, dict[int, int]]] | None = {} if isinstance(h, heuristics.LMCut) else None

    def _evaluate(self, state: int, cap: int | None) -> int | None:
        if self.landmarks is None:
            return self.h(state, cap)
        v, total, charge = self.h.with_landmarks(state, cap)
        if v is not None and (cap is None or v < cap):
            self.landmarks[state] = (total, charge)
        return v

    def within(self, state: int, slack: int | None) -> int | None:
        """The estimate of `state` if it is below `slack` (None: no slack); None otherwise or at a dead end."""
        v = self.exact.get(state, -1)
        if v == -1:
            if slack is None:
                v = self.exact[state] = self._evaluate(state, None)
                return v
            low = self.partial.get(state)
            if low is not None and low >= slack:
                return None
            v = self._evaluate(state, slack)
            if v is not None and v >= slack:
                self.partial[state] = v
                return None
            self.exact[state] = v
            return v
        if v is None or (slack is not None and v >= slack):
            return None
        return v


def astar(
    problem: SearchProblem,
    bound: int | None = None,
    heuristic: str = "lmcut",
    max_expansions: int | None = None,
    check: Callable[[], None] | None = None,
    max_seconds: float | None = None,
) -> SearchResult:
    """A* search; with `bound`, any plan of cost < bound is returned, else None (proved).

    `heuristic` is `blind`, `hmax` or `lmcut`. In bounded mode a state is
    pruned when g + h >= bound, and the heuristic is told the slack `bound - g` so
    that it may stop as soon as it proves the state useless. LM-cut is evaluated
    lazily: a generated state is queued with its h_max or, if larger, what its parent's
    LM-cut implies (the parent's estimate minus the action cost, or the cost of the
    parent's landmarks that do not contain the action) and gets its LM-cut value when it is first dequeued,
    going back into the queue if that raised its f; so LM-cut runs only on states that
    reach the front of the queue. Every value is admissible, so plans stay optimal.

    Bounded mode only has to find some plan cheaper than the bound, so its queue is
    ordered by g + BOUNDED_WEIGHT * h, which dives towards a goal instead of first
    settling every f below the optimum; pruning still uses g + h, so the answer is
    exact. A state reached again more cheaply is re-expanded.

    `check` is called every CHECK_INTERVAL expansions and may raise to stop the
    search (the learner's time and memory budgets). Past `max_expansions` expansions, or
    `max_seconds` of this process's CPU time (read before each expansion), it raises
    `SearchLimit` (a portfolio's hand-over).
    """
    cpu_limit = None if max_seconds is None else time.process_time() + max_seconds
    n_actions = len(problem.pre)
    keep = relevant_actions(problem)
    if keep is None:
        return SearchResult(None, None)
    pruned = n_actions - len(keep)
    sp = problem.restricted(keep) if pruned else problem
    init = sp.init
    goal, goal_neg = sp.goal, sp.goal_neg
    if init & goal == goal and not init & goal_neg:
        return SearchResult([], 0, pruned_actions=pruned) if bound is None or bound > 0 else SearchResult(None, None)
    limit = bound
    strong = _Estimates(heuristics.make(heuristic, sp))
    if isinstance(strong.h, heuristics.LMCut):
        strong.h.check = check
    cheap = _Estimates(heuristics.hmax(sp)) if heuristic == "lmcut" else None
    h0 = strong.within(init, limit)
    if h0 is None:
        return SearchResult(None, None, pruned_actions=pruned)
    acts = list(zip(sp.pre, sp.neg, sp.add, sp.delete, sp.cost, range(len(sp.pre)), strict=True))
    best_g: dict[int, int] = {init: 0}
    parent: dict[int, tuple[int, int]] = {}
    counter = 0
    w = 1 if limit is None else BOUNDED_WEIGHT
    # (g + w * h, h, tie-breaker, state, whether h is the strong heuristic's value); ties go to the newest entry
    open_list: list[tuple[int, int, int, int, bool]] = [(w * h0, h0, 0, init, True)]
    expanded = generated = 0
    while open_list:
        key, hv, _, state, final = heappop(open_list)
        g = best_g[state]
        if key - w * hv != g:  # stale entry
            continue
        if state & goal == goal and not state & goal_neg:
            return _result(state, g, parent, keep, expanded, generated, pruned, h0)
        if not final:
            hs = strong.within(state, None if limit is None else limit - g)
            if hs is None:
                continue
            if hs > hv:
                counter -= 1
                heappush(open_list, (g + w * hs, hs, counter, state, True))
                continue
        expanded += 1
        if max_expansions is not None and expanded > max_expansions:
            raise SearchLimit(expanded)
        if cpu_limit is not None and time.process_time() > cpu_limit:
            raise SearchLimit(expanded)
        if check is not None and not expanded % CHECK_INTERVAL:
            check()
        landmarks = strong.landmarks.pop(state, None) if strong.landmarks is not None else None
        for pre, neg, add, dele, cost, idx in acts:
            if state & pre != pre or state & neg:
                continue
            succ = (state & ~dele) | add
            ng = g + cost
            old = best_g.get(succ)
            if old is not None and old <= ng:
                continue
            if limit is None:
                slack = None
            else:
                slack = limit - ng
                if slack <= 0:
                    continue
                if succ & goal == goal and not succ & goal_neg:
                    # Bounded mode: any plan cheaper than the bound answers the question.
                    best_g[succ] = ng
                    parent[succ] = (state, idx)
                    return _result(succ, ng, parent, keep, expanded, generated + 1, pruned, h0)
            if cheap is None or succ in strong.exact:
                sh = strong.within(succ, slack)
                done = True
            else:
                sh = cheap.within(succ, slack)
                done = False
                inherited = hv - cost
                if landmarks is not None:
                    # The state's landmarks without this action are landmarks of its successor.
                    inherited = max(inherited, landmarks[0] - landmarks[1].get(idx, 0))
                if sh is not None and inherited > sh:
                    sh = inherited
                    if slack is not None and sh >= slack:
                        continue
            if sh is None:
                continue
            best_g[succ] = ng
            parent[succ] = (state, idx)
            generated += 1
            counter -= 1
            heappush(open_list, (ng + w * sh, sh, counter, succ, done))
    return SearchResult(None, None, expanded, generated, pruned, h0)


class SearchLimit(Exception):
    """Raised when A* exceeds its expansion budget."""

    def __init__(self, expanded: int) -> None:
        super().__init__(f"search stopped after {expanded} expansions")
        self.expanded = expanded


def _result(state, g, parent, keep, expanded, generated, pruned, h0) -> SearchResult:
    plan = [keep[i] for i in path_to(state, parent)]
    return SearchResult(plan, g, expanded, generated, pruned, h0)
