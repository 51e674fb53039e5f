"""The in-process optimal planner: A* on bitset states with an admissible heuristic.

`SearchProblem` is the planner's view of a ground task: parallel lists of masks
and costs, cheap to copy and patch (model-space edits add bits to them). Before
searching, actions that are not relaxed-reachable from the initial state or not
relevant to the goal are dropped; neither can be part of an optimal plan.

`astar(problem, bound=B)` is the bounded mode used by the optimality test C3: it
returns some plan cheaper than B, or `None` once it has proved that none exists.
Without a bound it returns an optimal plan. Ties are broken deterministically.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from heapq import heappop, heappush

from concretize import heuristics
from concretize.grounding import Task


@dataclass
class SearchProblem:
    """Masks and costs of a ground task, one entry per action."""

    n_facts: int
    init: int
    goal: int
    goal_neg: int
    pre: list[int]
    neg: list[int]
    add: list[int]
    delete: list[int]
    cost: list[int]

    @classmethod
    def from_task(cls, task: Task) -> SearchProblem:
        acts = task.actions
        return cls(
            n_facts=len(task.facts),
            init=task.init,
            goal=task.goal,
            goal_neg=task.goal_neg,
            pre=[a.pre for a in acts],
            neg=[a.pre_neg for a in acts],
            add=[a.add for a in acts],
            delete=[a.delete for a in acts],
            cost=[a.cost for a in acts],
        )

    def restricted(self, keep: list[int]) -> SearchProblem:
        return SearchProblem(
            self.n_facts,
            self.init,
            self.goal,
            self.goal_neg,
            [self.pre[i] for i in keep],
            [self.neg[i] for i in keep],
            [self.add[i] for i in keep],
            [self.delete[i] for i in keep],
            [self.cost[i] for i in keep],
        )


@dataclass
class SearchResult:
    """A plan (action indices into the problem given to `astar`) or None, with statistics."""

    plan: list[int] | None
    cost: int | None
    expanded: int = 0
    generated: int = 0
    pruned_actions: int = 0
    stats: dict[str, int] = field(default_factory=dict)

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


def astar(
    problem: SearchProblem,
    bound: int | None = None,
    heuristic: str = "lmcut",
    max_expansions: int | None = None,
) -> SearchResult:
    """A* search; with `bound`, any plan of cost < bound is returned, else None (proved).

    In bounded mode a state is pruned when g + h >= bound, and the heuristic is told
    the slack `bound - g` so that it may stop as soon as it proves the state useless.
    Such a cut-short estimate is kept apart and recomputed if the state is reached
    again more cheaply.
    """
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
    h = heuristics.make(heuristic, sp)
    limit = bound
    h0 = h(init) if limit is None else h(init, limit)
    if h0 is None or (limit is not None and h0 >= limit):
        return SearchResult(None, None, pruned_actions=pruned)
    acts = list(zip(sp.pre, sp.neg, sp.add, sp.delete, sp.cost, range(len(sp.pre)), strict=True))
    best_g: dict[int, int] = {init: 0}
    parent: dict[int, tuple[int, int]] = {}
    exact: dict[int, int | None] = {init: h0}  # heuristic values
    partial: dict[int, int] = {}  # lower bounds that reached the slack they were computed for
    counter = 0
    open_list: list[tuple[int, int, int, int]] = [(h0, h0, 0, init)]
    expanded = generated = 0
    while open_list:
        f, hv, _, state = heappop(open_list)
        g = best_g[state]
        if f - hv != g:  # stale entry
            continue
        if state & goal == goal and not state & goal_neg:
            return _result(state, g, parent, keep, expanded, generated, pruned)
        expanded += 1
        if max_expansions is not None and expanded > max_expansions:
            raise SearchLimit(expanded)
        for pre, neg, add, dele, cost, idx in acts:
            if state & pre != pre or state & neg:
                continue
            succ = (state & ~dele) | add
            ng = g + cost
            old = best_g.get(succ)
            if old is not None and old <= ng:
                continue
            if limit is None:
                sh = exact.get(succ, -1)
                if sh == -1:
                    sh = exact[succ] = h(succ)
                if sh is None:
                    continue
            else:
                slack = limit - ng
                if slack <= 0:
                    continue
                if succ & goal == goal and not succ & goal_neg:
                    # Bounded mode: any plan cheaper than the bound answers the question.
                    best_g[succ] = ng
                    parent[succ] = (state, idx)
                    return _result(succ, ng, parent, keep, expanded, generated + 1, pruned)
                sh = exact.get(succ, -1)
                if sh == -1:
                    low = partial.get(succ)
                    if low is not None and low >= slack:
                        continue
                    sh = h(succ, slack)
                    if sh is not None and sh >= slack:
                        partial[succ] = sh
                        continue
                    exact[succ] = sh
                if sh is None or sh >= slack:
                    continue
            best_g[succ] = ng
            parent[succ] = (state, idx)
            generated += 1
            counter += 1
            heappush(open_list, (ng + sh, sh, counter, succ))
    return SearchResult(None, None, expanded, generated, pruned)


class SearchLimit(Exception):
    """Raised when A* exceeds its expansion budget."""

    def __init__(self, expanded: int) -> None:
        super().__init__(f"search stopped after {expanded} expansions")
        self.expanded = expanded


def _result(state, g, parent, keep, expanded, generated, n_actions) -> SearchResult:
    plan = []
    while state in parent:
        prev, idx = parent[state]
        plan.append(keep[idx])
        state = prev
    plan.reverse()
    return SearchResult(plan, g, expanded, generated, n_actions - len(keep))
