"""Which demonstration to ask for next: `concretize suggest` (beyond the paper).

A demonstration is the expensive input: someone must solve the problem by hand. This
module ranks candidate teaching problems (projected problems of M~) by how much a
demonstration on each is expected to shrink the candidate set.

For a problem P, every world of the candidate set (a candidate model with a start-state
completion mu, as the robust planner's `learned` worlds, worlds.py) is taken in turn as
the teacher, with the world's probability. The teacher shows an optimal plan of P in its
world; a candidate survives it if the model test of `learn` passes it (C1-C3, with the
completions |mu'| <= init_facts, learning/modeltest.py). The score of P is the expected
weight of the surviving candidates, in the current weights: the share of the belief that
a demonstration on P is expected to keep (lower is better; 1 is no progress).

Ties: a teacher world may have several optimal plans that keep different candidates
(where any washed cup will do, "wash c2, pour c1" refutes the model in which the washed
cup must be the one poured, "wash c1, pour c1" does not). Which one a person shows is
unknown, so the score assumes the worst: per teacher, the optimal plan that keeps the
most weight. `best` is the same with the most informative plan; the two differ only
where the value of P depends on the teacher's choice. The optimal plans considered end
when the goal is first reached and use only goal-relevant actions (with positive action
costs every optimal plan does). They are searched over joint states: the teacher's world
with every world of another candidate whose optimum is the same cost (only such a world
can pass a plan of that cost), so plans that leave every world in the same state are one
and orderings do not multiply. One plan per distinct outcome then goes through the model
test, which decides the survivors.

A teacher world in which P has no plan cannot demonstrate it and keeps every candidate.
A problem on which no teacher and no tie-break removes a candidate is useless.

The model test's optimality searches (C3) use the planner chosen (`learn`'s `--planner`),
within the ranking's time limit; its answers are exact, so the ranking does not depend on it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction

from concretize.learning.candidates import CandidateSet
from concretize.learning.modelspace import CandidateModel, ModelSpace, model_key
from concretize.learning.modeltest import ModelTester
from concretize.planning.astar import SearchProblem, astar, relevant_actions
from concretize.planning.backends import Planner, make_planner
from concretize.planning.heuristics import LMCut, hmax
from concretize.planning.outcome import Budget, BudgetStop, PlannerLimit
from concretize.robust.worlds import WorldSet, build_worlds
from concretize.strips.model import Problem
from concretize.strips.plans import Plan
from concretize.traces.teacher import Trace

DEFAULT_MAX_WORLDS = 512
DEFAULT_SAMPLES = 256
DEFAULT_TIE_NODES = 200_000  # joint states per teacher before its ties are left unresolved

Outcome = frozenset[int]  # indices of the surviving models (WorldSet.models)


@dataclass(frozen=True)
class Branch:
    """One outcome of a problem: the candidates left, and the teacher mass that leads to it."""

    survivors: tuple[str, ...]  # candidate files
    probability: Fraction


@dataclass(frozen=True)
class Teacher:
    """One teacher world on a problem: what its optimal plans leave, ties against and for us."""

    model: str  # candidate file
    mu: tuple[str, ...]  # its start-state completion
    probability: Fraction
    cost: int | None  # its optimal cost (None: it cannot solve the problem)
    worst: tuple[str, ...]  # the candidates left by its optimal plan that keeps the most weight
    best: tuple[str, ...]  # ... and by the one that keeps the least


@dataclass
class ProblemScore:
    """How much a demonstration on one problem is expected to shrink the candidate set."""

    name: str
    problem: Problem
    score: Fraction  # expected surviving weight, the teacher breaking ties against us
    best: Fraction  # the same, ties broken in our favour
    expected_survivors: Fraction  # expected number of candidates left (ties against us)
    worst_case: int  # most candidates any teacher world leaves (ties against us)
    candidates: int
    teacher_cost: Fraction | None  # expected cost of the demonstration (None: no world solves P)
    unsolvable: Fraction  # teacher mass in which P has no plan
    tie_sensitive: Fraction  # teacher mass whose optimal plans leave different candidates
    branches: list[Branch] = field(default_factory=list)  # worst-case outcomes, likeliest first
    teachers: list[Teacher] = field(default_factory=list)
    worlds: int = 0
    exact: bool = True  # False: worlds were sampled, or a teacher's ties were too many to search

    @property
    def verdict(self) -> str:
        """`splits`, `splits on ties` (only if the teacher shows the right optimal plan) or `useless`."""
        if self.best == 1:
            return "useless"
        return "splits" if self.score < 1 else "splits on ties"

    def why(self) -> str:
        """One line on what a demonstration on this problem does."""
        if self.verdict == "useless":
            if self.unsolvable == 1:
                return "useless: no candidate world can solve it"
            if self.candidates == 1:
                return "useless: a single candidate, nothing to tell apart"
            return "useless: every candidate behaves the same on it"
        if self.verdict == "splits on ties":
            return f"splits only if the teacher shows the right optimal plan (weight left {float(self.best):.2f})"
        return f"splits: expected {float(self.expected_survivors):.2f} of {self.candidates} candidates left"

    def to_json(self) -> dict:
        return {
            "problem": self.name,
            "score": float(self.score),
            "best": float(self.best),
            "expected_survivors": float(self.expected_survivors),
            "worst_case": self.worst_case,
            "candidates": self.candidates,
            "verdict": self.verdict,
            "why": self.why(),
            "teacher_cost": None if self.teacher_cost is None else float(self.teacher_cost),
            "unsolvable": float(self.unsolvable),
            "tie_sensitive": float(self.tie_sensitive),
            "outcomes": [{"survivors": list(b.survivors), "probability": float(b.probability)} for b in self.branches],
            "teachers": [
                {
                    "model": t.model,
                    "mu": list(t.mu),
                    "probability": float(t.probability),
                    "cost": t.cost,
                    "worst": list(t.worst),
                    "best": list(t.best),
                }
                for t in self.teachers
            ],
            "worlds": self.worlds,
            "exact": self.exact,
        }


@dataclass
class Suggestions:
    """Problems ranked by score (then expected survivors, best case, cheaper demonstration, input order)."""

    ranked: list[ProblemScore]
    candidates: list[str]
    seconds: float
    unscored: list[str] = field(default_factory=list)  # problems the budget left unscored, in the given order
    stop_reason: str | None = None  # the limit that left them ("time limit of 5 s")

    @property
    def complete(self) -> bool:
        return not self.unscored

    @property
    def top(self) -> ProblemScore | None:
        return self.ranked[0] if self.ranked else None

    def to_json(self, top: int | None = None) -> dict:
        shown = self.ranked if top is None else self.ranked[:top]
        return {
            "candidates": self.candidates,
            "problems": len(self.ranked),
            "useless": sum(1 for r in self.ranked if r.verdict == "useless"),
            "seconds": round(self.seconds, 3),
            "complete": self.complete,
            "unscored": self.unscored,
            "stop_reason": self.stop_reason,
            "ranking": [r.to_json() for r in shown],
        }


def suggest(
    cs: CandidateSet,
    problems: list[tuple[str, Problem]],
    *,
    max_worlds: int = DEFAULT_MAX_WORLDS,
    samples: int = DEFAULT_SAMPLES,
    seed: int = 0,
    tie_nodes: int = DEFAULT_TIE_NODES,
    time_limit: float | None = None,
    planner: str = "builtin",
    memory_limit: int | None = None,
) -> Suggestions:
    """Rank the projected `problems` (name, problem) by the expected weight a demonstration leaves.

    With `time_limit` (seconds) or `memory_limit` (MiB of peak memory), the problems not scored when
    it runs out are left out of the ranking and named in `unscored` (a partial ranking: `complete` is
    False, `stop_reason` says which limit). `planner` answers the model test's C3 searches, within the
    same budget.
    """
    start = time.perf_counter()
    budget = Budget.within(time_limit, memory_limit)
    stop: list[str] = []  # why the ranking stopped
    check = budget.check

    space = ModelSpace(cs.incomplete, cs.settings.max_arity, cs.settings.negative_edits)
    models = [
        c.model or CandidateModel(space, model_key(space, c.domain, [p.name for p in c.new_predicates]))
        for c in cs.candidates
    ]
    scores: list[ProblemScore] = []
    tester = _Tester(make_planner(planner), budget, check)
    try:
        for name, p in problems:
            check()
            scores.append(_score(cs, space, models, name, p, max_worlds, samples, seed, tie_nodes, tester))
    except BudgetStop as exc:
        stop.append(exc.reason)
    except PlannerLimit:  # an engine stopped at the budget: the time is up; any other stop is an error
        reason = budget.stop_reason()
        if reason is None:
            raise
        stop.append(reason)
    finally:
        tester.planner.close()
    unscored = [name for name, _ in problems[len(scores) :]]
    order = sorted(
        range(len(scores)),
        key=lambda i: (
            scores[i].score,
            scores[i].expected_survivors,
            scores[i].best,
            scores[i].teacher_cost if scores[i].teacher_cost is not None else float("inf"),
            i,
        ),
    )
    names = [c.file or f"candidate {i + 1}" for i, c in enumerate(cs.candidates) if c.weight > 0]
    reason = stop[0] if unscored and stop else None
    return Suggestions([scores[i] for i in order], names, time.perf_counter() - start, unscored, reason)


@dataclass(frozen=True)
class _Tester:
    """What the model test of the teachers' plans runs on: C3's planner, the ranking's budget and check."""

    planner: Planner
    budget: Budget
    check: Callable[[], None]


def _score(
    cs: CandidateSet,
    space: ModelSpace,
    models: list[CandidateModel],
    name: str,
    problem: Problem,
    max_worlds: int,
    samples: int,
    seed: int,
    tie_nodes: int,
    tester: _Tester,
) -> ProblemScore:
    check = tester.check
    ws = build_worlds(cs, problem, "learned", max_worlds, samples, seed)
    sps = world_problems(ws)
    model_of = [w.model for w in ws.worlds]
    results = [astar(sp, check=check) for sp in sps]
    optimum = [r.cost if r.plan is not None else None for r in results]
    exact = ws.exact
    weight = [m.weight for m in ws.models]
    # Heuristic estimates depend on the model, not on its completion: shared by the teachers of a model.
    estimates = {m: _Estimates(sps[model_of.index(m)]) for m in set(model_of)}
    # Per solvable teacher world: the plans of its lightest and heaviest outcome.
    teacher_plans: list[list[tuple[int, ...]]] = []
    for t, r in enumerate(results):
        check()
        if r.plan is None or len(ws.models) == 1:  # no plan to show, or no other candidate to refute
            teacher_plans.append([])
            continue
        found = _TeacherPlans(t, sps, optimum, model_of, weight, tie_nodes, estimates[model_of[t]]).outcomes()
        if found is None:  # too many ties to search: the planner's plan stands for them all
            exact = False
            teacher_plans.append([tuple(r.plan)])
        else:
            teacher_plans.append(list(found.values()))
    survivors = _model_test(ws, space, models, problem, name, teacher_plans, cs.init_facts_bound, tester)
    everyone: Outcome = frozenset(range(len(ws.models)))

    def mass(o: Outcome) -> Fraction:
        return sum((weight[j] for j in o), Fraction(0))

    score = best = expected = unsolvable = ties = Fraction(0)
    cost = Fraction(0)
    worst_case = 0
    branches: dict[Outcome, Fraction] = {}
    names = [m.name for m in ws.models]
    teachers = []
    for w, plans, c in zip(ws.worlds, teacher_plans, optimum, strict=True):
        p = w.probability
        options = {survivors[pl] for pl in plans} or {everyone}
        if c is None:
            unsolvable += p
        else:
            cost += p * c
        if len(options) > 1:
            ties += p
        rank = sorted(options, key=lambda o: (mass(o), len(o), sorted(o)))
        worst, good = rank[-1], rank[0]
        score += p * mass(worst)
        best += p * mass(good)
        expected += p * len(worst)
        worst_case = max(worst_case, len(worst))
        branches[worst] = branches.get(worst, Fraction(0)) + p
        teachers.append(
            Teacher(
                names[w.model],
                tuple(str(a) for a in ws.mu_atoms(w)),
                p,
                c,
                tuple(names[j] for j in sorted(worst)),
                tuple(names[j] for j in sorted(good)),
            )
        )
    solvable = 1 - unsolvable
    return ProblemScore(
        name=name,
        problem=problem,
        score=score,
        best=best,
        expected_survivors=expected,
        worst_case=worst_case,
        candidates=len(ws.models),
        teacher_cost=cost / solvable if solvable else None,
        unsolvable=unsolvable,
        tie_sensitive=ties,
        branches=[
            Branch(tuple(names[j] for j in sorted(o)), p)
            for o, p in sorted(branches.items(), key=lambda kv: (-kv[1], sorted(kv[0])))
        ],
        teachers=teachers,
        worlds=len(ws.worlds),
        exact=exact,
    )


def world_problems(ws: WorldSet) -> list[SearchProblem]:
    """Each world as a search problem over M~'s ground actions."""
    task = ws.task
    cost = [a.cost for a in task.actions]
    n = len(task.facts)
    result = []
    for w in ws.worlds:
        m = ws.models[w.model]
        result.append(SearchProblem(n, w.init, task.goal, task.goal_neg, m.pre, m.pre_neg, m.add, m.delete, cost))
    return result


def _model_test(
    ws: WorldSet,
    space: ModelSpace,
    models: list[CandidateModel],
    problem: Problem,
    name: str,
    teacher_plans: list[list[tuple[int, ...]]],
    init_facts: int,
    run: _Tester,
) -> dict[tuple[int, ...], Outcome]:
    """The models (WorldSet indices) whose model test passes each distinct plan, as a trace of `problem`."""
    plans = list(dict.fromkeys(pl for plans in teacher_plans for pl in plans))
    if not plans:
        return {}
    acts = ws.task.actions
    traces = [
        Trace(
            f"{name}#{k + 1}",
            problem,
            Plan(tuple((acts[i].operator, acts[i].args) for i in pl)),
            ws.task,
            sum(acts[i].cost for i in pl),
        )
        for k, pl in enumerate(plans)
    ]
    tester = ModelTester(space, traces, init_facts, run.planner, run.check, run.budget)
    chosen = [models[m.index] for m in ws.models]
    edits = [tester.patch_edits(m) for m in chosen]
    result = {}
    for pl, ctx in zip(plans, tester.contexts, strict=True):
        kept = []
        for j, (m, e) in enumerate(zip(chosen, edits, strict=True)):
            run.check()
            if tester.test_trace(m, e, ctx).passed:
                kept.append(j)
        result[pl] = frozenset(kept)
    return result


class _Estimates:
    """h_max, then LM-cut where h_max does not prune, of one model's states (any completion), cached."""

    def __init__(self, sp: SearchProblem) -> None:
        self.cheap = hmax(sp)
        self.lmcut = LMCut(sp)
        self.cache: dict[int, int | None] = {}

    def __call__(self, state: int, slack: int) -> int | None:
        h = self.cache.get(state, -1)
        if h == -1:
            h = self.cheap(state, slack)
            if h is not None and h < slack:
                h = self.lmcut(state, slack)
            self.cache[state] = h  # a value cut short at the slack is still a lower bound
        return h


class _TieBudget(Exception):
    """A teacher's optimal plans have more joint states than the search may visit."""


class _TeacherPlans:
    """The lightest and the heaviest outcome of one teacher world's optimal plans, with a plan each.

    An outcome is the set of models with a world in which the plan reaches the goal,
    every step applicable: only worlds whose optimum equals the teacher's can pass it,
    and the teacher's own model always does. The search runs depth first over joint
    states (the teacher's state, then the state of every such world still executing
    the plan strictly), pruned by the teacher's h_max and LM-cut at its optimal cost.
    Each joint state is expanded once (an outcome reachable from it was recorded when
    it was first reached), and a state whose outcomes can be neither lighter nor
    heavier than those found is not expanded at all.
    """

    def __init__(
        self,
        teacher: int,
        sps: list[SearchProblem],
        optimum: list[int | None],
        model_of: list[int],
        weight: list[Fraction],
        limit: int,
        estimates: _Estimates,
    ) -> None:
        sp = sps[teacher]
        self.cost = optimum[teacher]
        self.goal, self.goal_neg = sp.goal, sp.goal_neg
        self.actions = [
            (i, sp.pre[i], sp.neg[i], sp.add[i], sp.delete[i], sp.cost[i]) for i in relevant_actions(sp) or []
        ]
        me = model_of[teacher]
        others = [v for v in range(len(sps)) if model_of[v] != me and optimum[v] == self.cost]
        self.masks = {v: (sps[v].pre, sps[v].neg, sps[v].add, sps[v].delete) for v in others}
        self.model_of = model_of
        self.weight = weight
        self.me = me
        self.estimates = estimates
        self.seen: set[tuple] = set()
        self.limit = limit
        self.found: dict[Outcome, tuple[int, ...]] = {}
        self.ranks: dict[Outcome, tuple] = {}
        self.lightest: Outcome | None = None
        self.heaviest: Outcome | None = None
        self.path: list[int] = []
        self.start = ((teacher, sp.init), *((v, sps[v].init) for v in others))

    def outcomes(self) -> dict[Outcome, tuple[int, ...]] | None:
        """The lightest and heaviest outcome -> an optimal plan (action indices); None if the budget ran out."""
        try:
            self._visit(0, self.start)
        except _TieBudget:
            return None
        assert self.lightest is not None and self.heaviest is not None  # the teacher's optimum is reachable
        return {o: self.found[o] for o in (self.lightest, self.heaviest)}

    def _is_goal(self, state: int) -> bool:
        return state & self.goal == self.goal and not state & self.goal_neg

    def _rank(self, o: Outcome) -> tuple:
        r = self.ranks.get(o)
        if r is None:
            r = self.ranks[o] = (sum((self.weight[j] for j in o), Fraction(0)), len(o), sorted(o))
        return r

    def _record(self, o: Outcome) -> None:
        self.found.setdefault(o, tuple(self.path))
        if self.lightest is None or self._rank(o) < self._rank(self.lightest):
            self.lightest = o
        if self.heaviest is None or self._rank(o) > self._rank(self.heaviest):
            self.heaviest = o

    def _visit(self, g: int, joint: tuple) -> None:
        key = (g, joint)
        if key in self.seen:
            return
        if len(self.seen) >= self.limit:
            raise _TieBudget
        self.seen.add(key)
        state = joint[0][1]
        if self._is_goal(state):
            self._record(frozenset({self.me} | {self.model_of[v] for v, s in joint[1:] if self._is_goal(s)}))
            return
        if self.lightest is not None:
            # Every outcome from here lies between {me} and {me} plus the models still executing.
            top = frozenset({self.me} | {self.model_of[v] for v, _ in joint[1:]})
            if self._rank(top) <= self._rank(self.heaviest) and self.lightest == frozenset({self.me}):
                return
        for i, pre, neg, add, dele, cost in self.actions:
            if state & pre != pre or state & neg:
                continue
            g2 = g + cost
            if g2 > self.cost:
                continue
            succ = (state & ~dele) | add
            h = self.estimates(succ, self.cost - g2 + 1)
            if h is None or g2 + h > self.cost:
                continue
            nxt = [(joint[0][0], succ)]
            for v, s in joint[1:]:
                p, n, a, d = self.masks[v]
                if s & p[i] == p[i] and not s & n[i]:
                    nxt.append((v, (s & ~d[i]) | a[i]))
            self.path.append(i)
            self._visit(g2, tuple(nxt))
            self.path.pop()
