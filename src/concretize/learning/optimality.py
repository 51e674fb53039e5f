"""The optimality test C3: does a candidate model have a plan cheaper than the trace?

A model M is M~ plus edits on new predicates, so every plan that is strictly
executable in M is one in M~ with the same M~ facts along the way, and under
generous execution a cheaper plan exists iff a strictly executable one does (drop
the skipped steps). A question (M, completion mu, bound B = the trace's cost) is
answered by the first of these that decides it, cheapest first (docs/search.md,
"The optimality test C3", proves each step):

1. `ProvenTasks`: M's ground task allows no more than one already proved to have no
   plan cheaper than B (more preconditions, fewer adds, more deletes on new atoms,
   a smaller completion): then M has none either. Not for tasks with a negative
   precondition on a new atom, where fewer new atoms can allow more.
2. `SplitBound`: a plan's cost splits into the actions M~ needs and those it never
   needs (not relevant to M~'s goal). The first part costs at least M~'s optimum, the
   second at least its optimum in a projection of M onto the new atoms and the facts
   only they make; when the two reach B, there is no cheaper plan.
3. The backend's bounded search: the builtin A* with M's own LM-cut (which stops at
   the initial state if LM-cut reaches B), or Fast Downward.

Only the search can find a cheaper plan; the first two steps only prove.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

from concretize.learning.stats import C3Stats
from concretize.planning.astar import CHECK_INTERVAL, astar, relevant_actions
from concretize.planning.heuristics import LMCut, projection_cost
from concretize.planning.search_problem import SearchProblem, bit_indices

T = TypeVar("T")

PATTERN_SIZE = 14  # facts of the projection in the split bound (at most 2**14 abstract states)



class Progress:
    """The budget check of C3's searches, which also knows the step under way.

    Calling it calls the learner's check (every CHECK_INTERVAL expansions of a builtin
    search) and counts the calls; `enter` names the step a call is in, so that a budget
    stop can be recorded with where it happened (`C3Stats.stopped_*`).
    """

    def __init__(self, check: Callable[[], None] | None) -> None:
        self.check = check
        self.calls = 0
        self.step = ""
        self.since = 0.0
        self.calls_at = 0
        self.counts = True  # whether the step's searches call this check (the builtin A*)

    def __call__(self) -> None:
        self.calls += 1
        if self.check is not None:
            self.check()

    def enter(self, step: str, counts: bool = True) -> None:
        self.step, self.since, self.calls_at, self.counts = step, time.perf_counter(), self.calls, counts

    def record(self, stats: C3Stats) -> None:
        """Where a C3 call stopped: the call's number, the step, its seconds and expansions."""
        stats.stopped_call = stats.proven_tasks + stats.split_bound + stats.searches + 1
        stats.stopped_in = self.step
        stats.stopped_seconds = time.perf_counter() - self.since
        stats.stopped_expanded = (self.calls - self.calls_at) * CHECK_INTERVAL if self.counts else None


Delta = dict[int, tuple[int, int, int]]  # action index -> (pre, add, effective delete), where it differs from M~


class ProvenTasks:
    """Ground tasks of one trace proved to have no plan cheaper than its cost.

    A task is stored as its initial state and the actions whose masks differ from
    M~'s (`base`), as (pre, add, effective delete). A task T' is covered by a stored
    T when T' starts in a subset of T's initial state and every action of T' has a
    superset of T's precondition, a subset of its adds and a superset of its
    effective deletes: then every plan of T' is one of T (docs/search.md). Each task is
    compared as it is and with its new atoms renamed in the order they first occur,
    so that models differing only in how they name the same atoms cover each other.
    """

    def __init__(self, base: SearchProblem) -> None:
        self.base = base
        self.tasks: list[tuple[int, Delta]] = []

    def delta(self, p: SearchProblem) -> Delta:
        """The actions of `p` whose masks differ from M~'s: (pre, add, effective delete)."""
        b = self.base
        out = {}
        for i, (pre, add, dele) in enumerate(zip(p.pre, p.add, p.delete, strict=True)):
            if pre != b.pre[i] or add != b.add[i] or dele != b.delete[i]:
                out[i] = (pre, add, dele & ~add)
        return out

    def renamed(self, init: int, delta: Delta) -> tuple[int, Delta]:
        """The task with its new atoms (bits from `base.n_facts` on) renumbered by first occurrence."""
        first = self.base.n_facts
        old = ~((1 << first) - 1)
        rank: dict[int, int] = {}

        def rename(mask: int) -> int:
            out = mask & ~old
            for f in bit_indices(mask & old):
                r = rank.setdefault(f, len(rank))
                out |= 1 << (first + r)
            return out

        init = rename(init)
        return init, {i: (rename(pre), rename(add), rename(dele)) for i, (pre, add, dele) in sorted(delta.items())}

    def covers(self, init: int, delta: Delta) -> bool:
        """Whether a stored task is at least as permissive as this one (itself, or both renamed)."""
        if self._covered(init, delta):
            return True
        return self._covered(*self.renamed(init, delta))

    def _covered(self, init: int, delta: Delta) -> bool:
        b = self.base
        for t_init, t_delta in self.tasks:
            if init & ~t_init:
                continue
            for i in delta.keys() | t_delta.keys():
                pre, add, dele = delta.get(i) or (b.pre[i], b.add[i], b.delete[i] & ~b.add[i])
                t_pre, t_add, t_dele = t_delta.get(i) or (b.pre[i], b.add[i], b.delete[i] & ~b.add[i])
                if pre & t_pre != t_pre or add & ~t_add or t_dele & ~dele:
                    break
            else:
                return True
        return False

    def add(self, init: int, delta: Delta) -> None:
        self.tasks.append((init, delta))
        self.tasks.append(self.renamed(init, delta))


class SplitBound:
    """The lower bound (M~'s optimum) + (cost of the actions M~ never needs) for one trace.

    Actions outside `relevant_actions` of M~ can be dropped from any plan of M~
    without breaking it; so in a plan of M the other actions form a plan of M~ and
    cost at least M~'s optimum o~, and the dropped ones cost at least their optimum
    in a projection of M (the other actions free). o~ is known as an interval,
    narrowed by bounded searches in M~ only as far as a question needs.
    """

    def __init__(
        self, base: SearchProblem, bound: int, stats: C3Stats, check: Callable[[], None] | None, known: int
    ) -> None:
        self.base = base
        self.bound = bound
        self.stats = stats
        self.check = check if isinstance(check, Progress) else Progress(check)
        needed = relevant_actions(base) or []
        needed_set = set(needed)
        self.unneeded_cost = [0 if i in needed_set else c for i, c in enumerate(base.cost)]
        self.active = any(self.unneeded_cost)
        self.m_tilde_low: int | None = None  # every plan of M~ costs at least this
        self.m_tilde_high = known  # some plan of M~ costs this (the trace is one)
        self.m_tilde_counts = True  # whether `m_tilde_search` calls `check` (the builtin A* does)

    def saw_plan(self, cost: int) -> None:
        """A plan of M~ (e.g. a cheaper plan of some model) costs `cost`."""
        self.m_tilde_high = min(self.m_tilde_high, cost)

    def proves(self, p: SearchProblem, new_facts: int) -> bool:
        """Whether every plan of `p` (a model's patched task) costs at least the bound."""
        if not self.active:
            return False
        keep = relevant_actions(p)
        if keep is None:
            return True  # the goal is unreachable in the model: no plan at all
        r = p.restricted(keep)
        costs = [self.unneeded_cost[i] for i in keep]
        if not any(costs):
            return False
        self.check.enter("the split bound's projection", counts=False)
        pattern = counting_pattern(r, new_facts, PATTERN_SIZE)
        extra = projection_cost(r, pattern, costs)
        if extra is None:
            return True
        if not extra or self.bound - extra > self.m_tilde_high:
            return False
        return self.m_tilde_at_least(self.bound - extra)

    def m_tilde_at_least(self, x: int) -> bool:
        """Whether every plan of M~ costs at least `x`, searching M~ only if the interval does not tell."""
        if self.m_tilde_low is None:
            self.check.enter("the split bound's LM-cut of M~", counts=False)
            keep = relevant_actions(self.base)
            r = self.base.restricted(keep or [])
            self.m_tilde_low = (LMCut(r)(r.init) or 0) if keep is not None else self.bound
        if x <= self.m_tilde_low:
            return True
        if x > self.m_tilde_high:
            return False
        self.check.enter(f"the split bound's M~ search for a plan cheaper than {x}", self.m_tilde_counts)
        start = time.perf_counter()
        cost, expanded = self.m_tilde_search(x)
        self.stats.m_tilde_searches += 1
        self.stats.m_tilde_expanded += expanded
        self.stats.m_tilde_seconds += time.perf_counter() - start
        if cost is None:
            self.m_tilde_low = x
            return True
        self.m_tilde_high = cost
        return False

    def m_tilde_search(self, x: int) -> tuple[int | None, int]:
        """The cost of some plan of M~ cheaper than `x` (None: there is none) and the states expanded.

        The builtin A*; the model tester puts Fast Downward here when it is C3's planner.
        """
        result = astar(self.base, bound=x, check=self.check)
        return result.cost, result.expanded


def counting_pattern(p: SearchProblem, new_facts: int, limit: int) -> int:
    """The new atoms `p`'s actions mention, then the facts that only actions touching the pattern make.

    A fact joins when it has an achiever (an action adding it without requiring it)
    and every achiever requires or deletes a fact of the pattern; so the projection
    keeps the chain from the new atoms to the goal facts that depend on them (in
    Rovers: calibrated -> have_image -> communicated_image_data), in which a new atom
    deleted by each use must be made again for each use. At most `limit` facts, in
    the order they join.
    """
    used = 0
    for pre, add, dele, neg in zip(p.pre, p.add, p.delete, p.neg, strict=True):
        used |= (pre | add | dele | neg) & new_facts
    order = bit_indices(used)[:limit]
    pattern = sum(1 << f for f in order)
    achievers: dict[int, list[int]] = {}
    for i, (pre, add) in enumerate(zip(p.pre, p.add, strict=True)):
        for f in bit_indices(add & ~pre & ~new_facts):
            achievers.setdefault(f, []).append(i)
    touches = [pre | dele | neg for pre, dele, neg in zip(p.pre, p.delete, p.neg, strict=True)]
    while len(order) < limit:
        joined = [f for f, acts in sorted(achievers.items()) if all(touches[i] & pattern for i in acts)]
        joined = [f for f in joined if not pattern >> f & 1]
        if not joined:
            break
        for f in joined[: limit - len(order)]:
            order.append(f)
            pattern |= 1 << f
    return pattern


class OptimalityTest:
    """C3 for one trace: the proofs shared by every model tested on it."""

    def __init__(
        self,
        base: SearchProblem,
        bound: int,
        stats: C3Stats,
        check: Callable[[], None] | None = None,
        known: int | None = None,
    ):
        self.bound = bound
        self.stats = stats
        self.progress = Progress(check)  # the check to give C3's searches
        self.proven = ProvenTasks(base)
        # `known`: the cost of a plan of M~ (the trace's), when the bound is below it (a slack)
        self.split = SplitBound(base, bound, stats, self.progress, bound if known is None else known)

    def cheaper_plan(
        self, p: SearchProblem, new_facts: int, search: Callable[[SearchProblem], T | None], counts: bool = True
    ) -> T | None:
        """A plan of `p` cheaper than the bound, by `search`, or None once some step proves there is none.

        `search` should give its searches `progress` as their check (`counts`: it does, so
        a stop inside it knows the states expanded). A budget stop (any exception) inside
        the call is recorded in the stats (`C3Stats.stopped_*`) and raised again.
        """
        try:
            return self._cheaper_plan(p, new_facts, search, counts)
        except BaseException:
            self.progress.record(self.stats)
            raise

    def _cheaper_plan(self, p: SearchProblem, new_facts: int, search: Callable[[SearchProblem], T | None], counts):
        stats = self.stats
        self.progress.enter("the proven tasks", counts=False)
        # A negative precondition on a new atom breaks the subset argument of the proven tasks (a state
        # with fewer new atoms can apply more): such a task is neither covered nor stored.
        delta = self.proven.delta(p) if p.neg == self.proven.base.neg else None
        if delta is not None and self.proven.covers(p.init, delta):
            stats.proven_tasks += 1
            return None
        if self.split.proves(p, new_facts):
            stats.split_bound += 1
            if delta is not None:
                self.proven.add(p.init, delta)
            return None
        self.progress.enter(f"the search in the model for a plan cheaper than {self.bound}", counts)
        start = time.perf_counter()
        plan = search(p)
        seconds = time.perf_counter() - start
        stats.searches += 1
        stats.search_seconds += seconds
        stats.max_search_seconds = max(stats.max_search_seconds, seconds)
        if plan is not None:
            stats.refuted += 1
        elif delta is not None:
            self.proven.add(p.init, delta)
        return plan
