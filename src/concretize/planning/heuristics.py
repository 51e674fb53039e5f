"""Admissible heuristics on bitset STRIPS tasks: blind, h_max, LM-cut, and projections.

Each heuristic is built once per search problem and called on states (ints); it
returns an int estimate or `None` for a state from which the goal is unreachable.
Negative preconditions and negative goals are ignored (a relaxation), so every
estimate is a lower bound on the true goal distance.

`LMCut` and the Dijkstra h_max accept an optional `cap`: once the estimate is
known to reach `cap` they may stop early and return any admissible value >= cap,
which is all a bounded search needs to prune a state.
"""

from __future__ import annotations

from collections.abc import Callable
from heapq import heapify, heappop, heappush

from concretize.planning.search_problem import SearchProblem, bit_indices

Heuristic = Callable[..., "int | None"]  # h(state) or h(state, cap)
INF = float("inf")



def blind(problem: SearchProblem) -> Heuristic:
    """0 on goal states, else the cheapest action cost (or 0)."""
    cheapest = min(problem.cost, default=0)
    goal, goal_neg = problem.goal, problem.goal_neg

    def h(state: int, cap: int | None = None) -> int:
        return 0 if (state & goal == goal and not state & goal_neg) else cheapest

    return h


def hmax(problem: SearchProblem) -> Heuristic:
    """h_max: the costliest goal atom in the delete relaxation (negations ignored)."""
    if all(c == 1 for c in problem.cost):
        return _hmax_unit(problem)
    return _HMaxDijkstra(problem)


def _relevant_facts(problem: SearchProblem) -> int:
    """Facts some precondition or the goal mentions: the only ones a relaxed exploration needs."""
    m = problem.goal
    for p in problem.pre:
        m |= p
    return m


def _hmax_unit(problem: SearchProblem) -> Heuristic:
    """Unit-cost h_max by a layered bitset fixpoint: the number of layers until the goal holds."""
    keep = _relevant_facts(problem)
    actions = [(pre, add & keep) for pre, add in zip(problem.pre, problem.add, strict=True) if add & keep]
    goal = problem.goal

    def h(state: int, cap: int | None = None) -> int | None:
        reached = state
        level = 0
        pending = actions
        while reached & goal != goal:
            if cap is not None and level >= cap:
                return level
            new = reached
            rest = []
            for item in pending:
                if item[0] & reached == item[0]:
                    new |= item[1]
                else:
                    rest.append(item)
            if new == reached:
                return None
            reached = new
            pending = rest
            level += 1
        return level

    return h


class _RelaxedGraph:
    """Fact/action incidence lists of the delete relaxation, for Dijkstra-style exploration.

    Fact ids are the task's bit positions; `true_fact` is the precondition of actions
    with an empty precondition and `goal_fact` is added by an artificial goal action.
    """

    def __init__(self, problem: SearchProblem) -> None:
        keep = _relevant_facts(problem)
        n = problem.n_facts
        for p in (keep, problem.init):
            n = max(n, p.bit_length())
        self.keep = keep
        self.true_fact = n
        self.goal_fact = n + 1
        self.n = n + 2
        true_pre = [self.true_fact]
        self.pre: list[list[int]] = []
        self.add: list[list[int]] = []
        self.cost: list[int] = []
        self.source: list[int] = []  # the problem's action index of each graph action (-1: the goal action)
        bits_of: dict[int, list[int]] = {}
        for index, (pre, add, cost) in enumerate(zip(problem.pre, problem.add, problem.cost, strict=True)):
            add &= keep
            if not add:
                continue
            self.source.append(index)
            pb = bits_of.get(pre)
            if pb is None:
                pb = bits_of[pre] = bit_indices(pre) or true_pre
            ab = bits_of.get(add)
            if ab is None:
                ab = bits_of[add] = bit_indices(add)
            self.pre.append(pb)
            self.add.append(ab)
            self.cost.append(cost)
        self.pre.append(bit_indices(problem.goal) or true_pre)
        self.add.append([self.goal_fact])
        self.cost.append(0)
        self.source.append(-1)
        self.n_pre = [len(p) for p in self.pre]
        self.pre_of: list[list[int]] = [[] for _ in range(self.n)]
        self.add_of: list[list[int]] = [[] for _ in range(self.n)]
        for a, (pres, adds) in enumerate(zip(self.pre, self.add, strict=True)):
            for f in pres:
                self.pre_of[f].append(a)
            for f in adds:
                self.add_of[f].append(a)

    def start(self, state: int) -> list[int]:
        """The facts of `state` the exploration needs, and the always-true fact."""
        facts = bit_indices(state & self.keep)
        facts.append(self.true_fact)
        return facts

    def explore(self, start: list[int], cost: list[int], limit: float = INF) -> tuple[list, list[int]] | None:
        """h_max of every fact and each action's supporter (its costliest precondition, or -1).

        None once the exploration shows that h_max of the goal is at least `limit`.
        """
        hv: list = [INF] * self.n
        supporter = [-1] * len(cost)
        unsat = self.n_pre[:]
        for f in start:
            hv[f] = 0
        heap = [(0, f) for f in start]
        pre_of, add, goal = self.pre_of, self.add, self.goal_fact
        while heap:
            c, f = heappop(heap)
            if c > hv[f]:
                continue
            if c >= limit:
                if hv[goal] >= limit:
                    return None
                limit = INF  # the goal was settled below the limit: explore everything
            for a in pre_of[f]:
                left = unsat[a] - 1
                unsat[a] = left
                if not left:
                    supporter[a] = f
                    ca = c + cost[a]
                    for q in add[a]:
                        if ca < hv[q]:
                            hv[q] = ca
                            heappush(heap, (ca, q))
        return hv, supporter


class _HMaxDijkstra:
    """h_max for arbitrary non-negative costs."""

    def __init__(self, problem: SearchProblem) -> None:
        self.graph = _RelaxedGraph(problem)

    def __call__(self, state: int, cap: int | None = None) -> int | None:
        g = self.graph
        start = g.start(state)
        hv: list = [INF] * g.n
        unsat = g.n_pre[:]
        for f in start:
            hv[f] = 0
        heap = [(0, f) for f in start]
        pre_of, add, cost, goal = g.pre_of, g.add, g.cost, g.goal_fact
        limit = INF if cap is None else cap
        while heap:
            c, f = heappop(heap)
            if c > hv[f]:
                continue
            if f == goal or c >= limit:
                return c
            for a in pre_of[f]:
                left = unsat[a] - 1
                unsat[a] = left
                if not left:
                    ca = c + cost[a]
                    for q in add[a]:
                        if ca < hv[q]:
                            hv[q] = ca
                            heappush(heap, (ca, q))
        return None


# Fact marks of one LM-cut round.
UNMARKED = 0
BEFORE_ZONE = 1  # reached from the state without entering the goal zone
GOAL_ZONE = 2  # reaches the goal through zero-cost supporter edges (the goal plateau)


CHECK_ROUNDS = 32


class LMCut:
    """The LM-cut heuristic (Helmert & Domshlak 2009) with incremental h_max updates.

    As in Fast Downward: a full h_max exploration, then rounds of: the goal zone
    (facts reaching the goal through zero-cost supporter edges), the cut (actions
    whose supporter is reachable from the state outside the zone and that add a zone
    fact), its minimum cost added to the estimate and subtracted from the cut, and an
    incremental h_max update. After each round, the estimate so far plus h_max under
    the remaining costs is admissible too (a cost partition), so the largest such sum
    is returned; with `cap`, the computation stops as soon as that sum reaches it.

    `with_landmarks` also returns the cuts' cost partition: their total and, per
    action, the cost of the cuts containing it. Each cut is a disjunctive action
    landmark of the state; one that does not contain action a is a landmark of the
    state after a too, so total - charge[a] is a lower bound there (docs/search.md).
    """

    def __init__(self, problem: SearchProblem) -> None:
        self.graph = _RelaxedGraph(problem)
        self.check: Callable[[], None] | None = None  # the search's budget check, called every CHECK_ROUNDS cuts

    def __call__(self, state: int, cap: int | None = None) -> int | None:
        return self._run(state, cap, None)[0]

    def with_landmarks(self, state: int, cap: int | None = None) -> tuple[int | None, int, dict[int, int]]:
        """(estimate, total cost of the cuts found, problem action -> cost of the cuts containing it)."""
        charge: dict[int, int] = {}
        value, total = self._run(state, cap, charge)
        return value, total, charge

    def _run(self, state: int, cap: int | None, charge: dict[int, int] | None) -> tuple[int | None, int]:
        """(estimate, total cost of the cuts); each cut's cost is added to `charge` of its actions."""
        g = self.graph
        start = g.start(state)
        cost = g.cost[:]  # the round's remaining action costs
        explored = g.explore(start, cost, INF if cap is None else cap)
        if explored is None:
            return cap, 0
        hmax, supporter = explored
        goal_hmax = hmax[g.goal_fact]
        if goal_hmax == INF:
            return None, 0
        best = goal_hmax
        supporter_hmax = [hmax[s] if s >= 0 else INF for s in supporter]
        supported: list[list[int]] = [[] for _ in range(g.n)]  # fact -> the actions it supports
        for a, s in enumerate(supporter):
            if s >= 0:
                supported[s].append(a)
        h = 0
        rounds = 0
        while goal_hmax:
            rounds += 1
            if self.check is not None and not rounds % CHECK_ROUNDS:
                self.check()  # one evaluation of a long chain is thousands of cuts
            marks = self._goal_zone(supporter, cost)
            cut = self._cut(start, supported, marks)
            m = min([cost[a] for a in cut])
            h += m
            if charge is not None and m:
                for a in cut:
                    i = g.source[a]
                    charge[i] = charge.get(i, 0) + m
            self._lower_costs(cut, m, cost, hmax, supporter, supporter_hmax, supported)
            goal_hmax = hmax[g.goal_fact]
            if h + goal_hmax > best:
                best = h + goal_hmax
                if cap is not None and best >= cap:
                    break
        return int(best), h

    def _goal_zone(self, supporter: list[int], cost: list[int]) -> list[int]:
        """Marks with GOAL_ZONE the goal and every fact that supports a zone fact's adder at zero cost."""
        g = self.graph
        marks = [UNMARKED] * g.n
        marks[g.goal_fact] = GOAL_ZONE
        stack = [g.goal_fact]
        add_of = g.add_of
        while stack:
            f = stack.pop()
            for a in add_of[f]:
                if not cost[a]:
                    s = supporter[a]
                    if s >= 0 and marks[s] != GOAL_ZONE:
                        marks[s] = GOAL_ZONE
                        stack.append(s)
        return marks

    def _cut(self, start: list[int], supported: list[list[int]], marks: list[int]) -> list[int]:
        """The actions, reached from the state outside the zone through supporters, that add a zone fact."""
        add = self.graph.add
        for f in start:
            marks[f] = BEFORE_ZONE
        stack = start[:]
        cut = []
        while stack:
            f = stack.pop()
            for a in supported[f]:
                effects = add[a]
                for q in effects:
                    if marks[q] == GOAL_ZONE:
                        cut.append(a)
                        break
                else:
                    for q in effects:
                        if not marks[q]:
                            marks[q] = BEFORE_ZONE
                            stack.append(q)
        return cut

    def _lower_costs(
        self,
        cut: list[int],
        m: int,
        cost: list[int],
        hmax: list,
        supporter: list[int],
        supporter_hmax: list,
        supported: list[list[int]],
    ) -> None:
        """Subtract `m` from the cut's costs and update h_max (and the supporters) incrementally."""
        pre, add = self.graph.pre, self.graph.add
        heap = []
        for a in cut:
            cost_a = cost[a] - m
            cost[a] = cost_a
            reached = cost_a + supporter_hmax[a]
            for q in add[a]:
                if reached < hmax[q]:
                    hmax[q] = reached
                    heap.append((reached, q))
        # Only costs of cut actions went down: only what they add, and what that supports, can get cheaper.
        heapify(heap)
        while heap:
            c, f = heappop(heap)
            if c > hmax[f]:
                continue
            for a in supported[f][:]:
                if supporter_hmax[a] <= c:
                    continue
                s, sc = f, c  # the new supporter: the costliest precondition (ties to the larger fact id)
                for p in pre[a]:
                    hp = hmax[p]
                    if hp > sc or (hp == sc and p > s):
                        s, sc = p, hp
                if s != f:
                    supported[f].remove(a)
                    supported[s].append(a)
                supporter[a] = s
                old = supporter_hmax[a]
                supporter_hmax[a] = sc
                if sc != old:
                    reached = sc + cost[a]
                    for q in add[a]:
                        if reached < hmax[q]:
                            hmax[q] = reached
                            heappush(heap, (reached, q))


def projection_cost(problem: SearchProblem, pattern: int, cost: list[int], max_states: int = 50_000) -> int | None:
    """The cheapest `cost` of a plan of the projection of `problem` onto the facts in `pattern`.

    The projection keeps each action's preconditions (positive and negative) and
    effects on `pattern` and its cost under `cost`; every plan of `problem` maps to a
    plan of the projection with the same cost, so the result is a lower bound on the
    `cost` of every plan (a pattern database value at the initial state). It is found
    by Dijkstra over the abstract states; after `max_states` of them it returns the
    cost reached so far, still a lower bound. None: the projection has no plan.
    """
    actions = {}
    for pre, neg, add, dele, c in zip(problem.pre, problem.neg, problem.add, problem.delete, cost, strict=True):
        add &= pattern
        dele &= pattern & ~add
        if not (add | dele):
            continue  # no effect on the pattern: a self-loop of the projection
        key = (pre & pattern, neg & pattern, add, dele)
        if actions.get(key, c + 1) > c:
            actions[key] = c
    moves = [(*k, c) for k, c in actions.items()]
    goal, goal_neg = problem.goal & pattern, problem.goal_neg & pattern
    start = problem.init & pattern
    dist = {start: 0}
    heap = [(0, start)]
    while heap:
        d, s = heappop(heap)
        if d > dist[s]:
            continue
        if s & goal == goal and not s & goal_neg:
            return d
        if len(dist) > max_states:
            return d
        for pre, neg, add, dele, c in moves:
            if s & pre == pre and not s & neg:
                t = (s & ~dele) | add
                nd = d + c
                if nd < dist.get(t, nd + 1):
                    dist[t] = nd
                    heappush(heap, (nd, t))
    return None


def make(name: str, problem: SearchProblem) -> Heuristic:
    """The heuristic called `name` (`blind`, `hmax` or `lmcut`) for `problem`."""
    if name == "blind":
        return blind(problem)
    if name == "hmax":
        return hmax(problem)
    if name == "lmcut":
        return LMCut(problem)
    raise ValueError(f"unknown heuristic '{name}' (choose blind, hmax or lmcut)")
