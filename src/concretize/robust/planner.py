"""The exact robust planner: the plan most likely to reach the goal over the worlds (docs/spec.md §5).

A plan's outcome in a world is decided by the world's state at its end, so the
robust plan is a path to the joint state (one state per world) that maximises the
mass of the worlds in a goal state, and among those the cheapest path. The search
is best-first branch and bound over joint states; every joint state generated is a
plan, and the best one so far is the incumbent. A node's optimistic value is

    U = mass of the worlds whose goal is still relaxed-reachable (h_max finite),
    f = g + max over those worlds of an admissible cost heuristic.

The heuristic is h_max when a node is generated; when it is popped, LM-cut for the
SHARPEN live worlds that h_max rates farthest (a max over any subset of the worlds
is still a lower bound), and the node is requeued if f rose.

U bounds the success probability of every extension: a world whose goal is not
reachable in the delete relaxation is a dead end (generous execution only ever
applies real transitions or nothing), and relaxed reachability can only shrink
along a path. f bounds the cost of every extension that reaches the goal in all of
those worlds, which is the only way to attain probability U (worlds have positive
probability; masses are exact fractions). Nodes are expanded in order of (U, f),
best first, and the search stops when the best open node cannot beat the
incumbent, so the incumbent is optimal. Successors are all of M~'s ground actions
that change at least one world (an action that changes none is a no-op under GE
in every world and never helps); under a budget the incumbent is returned with the
proven upper bound max(incumbent, best open U).
"""

from __future__ import annotations

import heapq
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

from concretize.errors import InputError
from concretize.outputs import OutputFile, PathLike, commit, prepare_file
from concretize.planning import heuristics
from concretize.planning.backends import Instance, Planner
from concretize.planning.outcome import UNLIMITED, Budget, Status, check_time_limit
from concretize.planning.search_problem import SearchProblem, path_to
from concretize.robust.bets import Bet
from concretize.robust.worlds import Estimate, WorldRun, WorldSet, simulate_all
from concretize.strips.model import Domain
from concretize.strips.plans import Plan, Step, format_step, plan_to_text

PROGRESS_EVERY = 64  # expansions between progress lines (the budget is read at every one)
DEAD = -1  # the state of a safe completion's world that skipped a step its twin applied, or applied one it skipped
SHARPEN = 16  # worlds per node that get the strong cost heuristic
PROGRESS_AFTER = 2.0  # seconds of search before the progress line starts


@dataclass
class SearchOutcome:
    """What the joint-state search proved: the best plan, its exact value and the bound."""

    actions: list[int]  # indices into the worlds' ground actions
    probability: Fraction
    cost: int
    upper_bound: Fraction
    complete: bool
    stop_reason: str | None
    expanded: int
    generated: int
    seconds: float
    interrupted: bool = False  # a signal (Ctrl-C, SIGTERM) stopped it


@dataclass(frozen=True)
class PlanValue:
    """A plan with its cost and its success probability over the worlds."""

    plan: Plan
    cost: int
    probability: float

    def to_json(self) -> dict:
        return {"plan": self.plan.lines(), "cost": self.cost, "probability": self.probability}


@dataclass
class RobustResult:
    """A robust plan, its success probability re-checked in every world, and how it was found."""

    plan: Plan
    cost: int
    probability: float  # over the worlds (the sample's weights when sampled)
    upper_bound: float  # no plan does better over the worlds (equals probability when complete)
    complete: bool
    stop_reason: str | None
    worlds: WorldSet
    runs: list[WorldRun]
    expanded: int = 0
    generated: int = 0
    seconds: float = 0.0
    estimate: Estimate | None = None  # sampled worlds: P(success) re-estimated on fresh draws
    default: PlanValue | None = field(default=None)  # the optimal plan in M~, for comparison
    interrupted: bool = False  # a signal (Ctrl-C, SIGTERM) stopped the search
    bets: list[Bet] = field(default_factory=list)  # what the plan relies on that no trace showed
    fallback: str | None = None  # a budget stopped the search before it beat this plan ("default", "candidates",
    # "paper")

    @property
    def partial(self) -> bool:
        return not self.complete

    @property
    def unit_cost(self) -> bool:
        task = self.worlds.task
        return not (task.domain.has_action_costs and task.problem.metric)

    def to_json(self) -> dict:
        """The report `concretize plan` writes: the plan, its value, the worlds and why some fail."""
        ws = self.worlds
        failing = []
        for i, (w, run) in enumerate(zip(ws.worlds, self.runs, strict=True), start=1):
            if not run.success:
                failing.append(
                    {
                        "world": i,
                        "model": ws.models[w.model].name,
                        "mu": [str(a) for a in ws.mu_atoms(w)],
                        "probability": float(w.probability),
                        "why": run.why(),
                        "goal_false": list(run.missing),
                        "skipped": [
                            {"step": k + 1, "action": format_step(self.plan.steps[k]), "unmet": list(unmet)}
                            for k, unmet in run.skipped
                        ],
                    }
                )
        return {
            "plan": self.plan.lines(),
            "cost": self.cost,
            "probability": self.probability,
            "upper_bound": self.upper_bound,
            "complete": self.complete,
            "stop_reason": self.stop_reason,
            "fallback": self.fallback,
            "estimate": self.estimate.to_json() if self.estimate else None,
            "default": self.default.to_json() if self.default else None,
            "bets": [b.to_json() for b in self.bets],
            "worlds": {
                "count": len(ws.worlds),
                "caution": float(ws.caution),
                "completions": ws.completions,
                "population": ws.population,
                "exact": ws.exact,
                "samples": ws.samples,
                "seed": ws.seed,
                "models": [
                    {
                        "file": m.name,
                        "weight": float(m.weight),
                        "safe": m.safe,
                        "worlds": sum(w.model == k for w in ws.worlds),
                    }
                    for k, m in enumerate(ws.models)
                ],
            },
            "failing_worlds": failing,
            "search": {"expanded": self.expanded, "generated": self.generated, "seconds": round(self.seconds, 4)},
        }

    def write(self, plan_path: PathLike | OutputFile, report_path: PathLike | OutputFile | None = None) -> Path:
        """Write the IPC plan and the JSON report (default: PLAN.json), each whole; returns the report's path."""
        plan_out = prepare_file(plan_path)
        report_out = prepare_file(report_path or report_file(plan_out.shown))
        plan_out.stage(plan_to_text(self.plan, self.cost, self.unit_cost))
        report_out.stage(json.dumps(self.to_json(), indent=2, allow_nan=False) + "\n")
        commit(plan_out, report_out)  # one unit: never a new plan beside an old report
        return Path(report_out.shown)


def report_file(plan_path: str | Path, report_path: str | Path | None = None) -> Path:
    """Where the JSON report of a plan goes: `report_path`, or PLAN.json beside the plan."""
    plan_path = Path(plan_path)
    return Path(report_path) if report_path else plan_path.with_name(plan_path.name + ".json")


def _better(p1: Fraction, c1: int | float, p2: Fraction, c2: int | float) -> bool:
    """Lexicographic order of outcomes: higher probability, then lower cost."""
    return p1 > p2 or (p1 == p2 and c1 < c2)


class _Joint:
    """The worlds as parallel arrays, with cached per-world heuristics and masses.

    Every joint state generated gets h_max (cheap: dead ends and a first cost
    bound); the stronger cost heuristic is computed lazily, when a node is popped.
    """

    def __init__(self, ws: WorldSet, heuristic: str) -> None:
        task = ws.task
        self.model_of = [w.model for w in ws.worlds]
        self.prob = [w.probability for w in ws.worlds]
        self.twins = [(i, w.twin) for i, w in enumerate(ws.worlds) if w.twin is not None]
        self.kept = [(i, ws.models[w.model]) for i, w in enumerate(ws.worlds) if ws.models[w.model].limits]
        acts = task.actions
        cost = [a.cost for a in acts]
        self.actions = [
            (acts[i].pre, cost[i], [(m.pre[i], m.pre_neg[i], m.add[i], m.delete[i]) for m in ws.models])
            for i in range(len(acts))
        ]
        problems = [
            SearchProblem(len(task.facts), task.init, task.goal, task.goal_neg, m.pre, m.pre_neg, m.add, m.delete, cost)
            for m in ws.models
        ]
        self.cheap = [heuristics.make("hmax", p) for p in problems]
        self.strong = None if heuristic == "hmax" else [heuristics.make(heuristic, p) for p in problems]
        self.goal, self.goal_neg = task.goal, task.goal_neg
        self._cheap: dict[tuple[int, int], int | None] = {}
        self._strong: dict[tuple[int, int], int | None] = {}
        self._mass: dict[int, Fraction] = {0: Fraction(0)}

    def mass(self, mask: int) -> Fraction:
        m = self._mass.get(mask)
        if m is None:
            m = sum((self.prob[i] for i in range(len(self.prob)) if mask >> i & 1), Fraction(0))
            self._mass[mask] = m
        return m

    def evaluate(self, joint: tuple[int, ...]) -> tuple[Fraction, Fraction, int]:
        """(mass in a goal state, mass still relaxed-reachable, max h_max over the latter)."""
        goal, goal_neg, cache, h = self.goal, self.goal_neg, self._cheap, self.cheap
        in_goal = alive = 0
        worst = 0
        for i, (s, m) in enumerate(zip(joint, self.model_of, strict=True)):
            if s == DEAD or not self.prob[i]:  # a completion's world that left its twin, or a mere twin
                continue
            if s & goal == goal and not s & goal_neg:
                in_goal |= 1 << i
                alive |= 1 << i
                continue
            key = (m, s)
            if key in cache:
                v = cache[key]
            else:
                v = cache[key] = h[m](s)
            if v is not None:
                alive |= 1 << i
                worst = max(worst, v)
        return self.mass(in_goal), self.mass(alive), worst

    def sharper(self, joint: tuple[int, ...]) -> int | None:
        """The strong heuristic's max over the SHARPEN live worlds with the largest h_max.

        A max over any subset of the worlds that must reach the goal is admissible;
        the worlds h_max rates farthest are the likeliest to raise it. None without a
        strong heuristic.
        """
        if self.strong is None:
            return None
        cheap, cache, h = self._cheap, self._strong, self.strong
        live = {
            (m, s)
            for i, (s, m) in enumerate(zip(joint, self.model_of, strict=True))
            if s != DEAD and self.prob[i] and cheap.get((m, s), 0) is not None
        }
        worst = 0
        for key in sorted(live, key=lambda k: -(cheap.get(k) or 0))[:SHARPEN]:
            if key in cache:
                v = cache[key]
            else:
                v = cache[key] = h[key[0]](key[1])
            if v is not None:
                worst = max(worst, v)
        return worst

    def successors(self, joint: tuple[int, ...]):
        """(action index, cost, joint state) for every action that changes some world."""
        union = 0
        for s in joint:
            if s != DEAD:
                union |= s
        model_of, twins = self.model_of, self.twins
        for idx, (base_pre, cost, masks) in enumerate(self.actions):
            if base_pre & union != base_pre:
                continue
            changed = False
            new = []
            for s, m in zip(joint, model_of, strict=True):
                pre, neg, add, dele = masks[m]
                if s != DEAD and s & pre == pre and not s & neg:
                    t = (s & ~dele) | add
                    changed |= t != s
                    new.append(t)
                else:
                    new.append(s)
            if changed:
                for i, t in twins:  # a completion's world that applies the action where its twin skips it, or back
                    if new[i] != DEAD and _applies(joint[i], masks[model_of[i]]) != _applies(
                        joint[t], masks[model_of[t]]
                    ):
                        new[i] = DEAD
                for i, m in self.kept:  # a new state that breaks an invariant no trace broke
                    if new[i] != DEAD and new[i] != joint[i] and m.breaks(new[i]):
                        new[i] = DEAD
                yield idx, cost, tuple(new)

    def start(self, ws: WorldSet) -> tuple[int, ...]:
        """The worlds' start states; a completion's world that starts against its invariants is dead."""
        return tuple(DEAD if ws.models[w.model].breaks(w.init) else w.init for w in ws.worlds)


def _applies(s: int, mask: tuple[int, int, int, int]) -> bool:
    pre, neg, _, _ = mask
    return s != DEAD and s & pre == pre and not s & neg


class _BranchAndBound:
    """The open list of joint states ranked by (U, f), the cheapest path known to each, and the incumbent."""

    def __init__(self, joint: _Joint, start: tuple[int, ...]) -> None:
        self.joint = joint
        p0, u0, h0 = joint.evaluate(start)
        self.start_u = u0
        self.incumbent = (p0, 0, start)  # mass in goal states, cost, end state: one tuple, replaced at once
        self.best_g: dict[tuple[int, ...], int] = {start: 0}
        self.parent: dict[tuple[int, ...], tuple[tuple[int, ...], int]] = {}
        self.sharpened: set[tuple[int, ...]] = set()
        self.heap: list = []  # (-U, f, -g, tie-breaker, state)
        self.counter = 0
        self.expanded = self.generated = 0
        if _better(u0, h0, p0, 0):
            self.heap.append((-u0, h0, 0, self.counter, start))

    @property
    def best_p(self) -> Fraction:
        return self.incumbent[0]

    @property
    def best_c(self) -> int:
        return self.incumbent[1]

    @property
    def best_s(self) -> tuple[int, ...]:
        return self.incumbent[2]

    def pop(self) -> tuple[Fraction, int, int, tuple[int, ...]] | None:
        """The best open node (U, f, g, state), skipping entries a cheaper path made stale; None when none is left."""
        while self.heap:
            neg_u, f, neg_g, _, state = heapq.heappop(self.heap)
            if -neg_g == self.best_g[state]:
                return -neg_u, f, -neg_g, state
        return None

    def can_beat_incumbent(self, u: Fraction, f: int) -> bool:
        return _better(u, f, self.best_p, self.best_c)

    def sharpen(self, u: Fraction, f: int, g: int, state: tuple[int, ...]) -> bool:
        """Lazy evaluation: the strong cost bound on a node's first pop; True if it rose and the node was requeued."""
        if state in self.sharpened:
            return False
        self.sharpened.add(state)
        h = self.joint.sharper(state)
        if h is None or g + h <= f:
            return False
        self.counter += 1
        heapq.heappush(self.heap, (-u, g + h, -g, self.counter, state))
        return True

    def expand(self, state: tuple[int, ...], g: int) -> None:
        """Generate the successors: each is a plan (it may become the incumbent) and, if it can beat it, a node."""
        self.expanded += 1
        joint, best_g = self.joint, self.best_g
        for idx, cost, succ in joint.successors(state):
            ng = g + cost
            old = best_g.get(succ)
            if old is not None and old <= ng:
                continue
            best_g[succ] = ng
            self.parent[succ] = (state, idx)
            self.generated += 1
            p, u, h = joint.evaluate(succ)
            if _better(p, ng, self.best_p, self.best_c):
                self.incumbent = (p, ng, succ)
            if _better(u, ng + h, self.best_p, self.best_c):
                self.counter += 1
                heapq.heappush(self.heap, (-u, ng + h, -ng, self.counter, succ))


def search(
    ws: WorldSet,
    time_limit: float | None = None,
    max_expansions: int | None = None,
    heuristic: str = "lmcut",
    progress: Callable[[dict], None] | None = None,
    memory_limit: int | None = None,
) -> SearchOutcome:
    """Best-first branch and bound over joint states (see the module docstring).

    `progress` is called with `{"line": ...}` (expansions, open nodes, the incumbent and the
    bound) at every budget check; `memory_limit` (MiB of peak resident memory) stops it as the time does.
    """
    t0 = time.perf_counter()
    budget = Budget.within(time_limit, memory_limit)
    joint = _Joint(ws, heuristic)
    bb = _BranchAndBound(joint, joint.start(ws))
    stop: str | None = None
    interrupted = False
    bound = bb.best_p
    # Nodes are popped in order of U, and U only falls along a path: no open node has a higher
    # U than the last one popped, whatever the state of the open list when a signal stops the search.
    top = bb.start_u
    try:
        while (node := bb.pop()) is not None:
            u, f, g, state = node
            top = u
            if not bb.can_beat_incumbent(u, f):
                break  # no open node can: the incumbent is optimal
            if bb.sharpen(u, f, g, state):
                continue
            if bb.expanded % PROGRESS_EVERY == 0 and progress is not None and time.perf_counter() - t0 > PROGRESS_AFTER:
                progress({"line": f"robust search: expanded {bb.expanded:,}  open {len(bb.heap):,}  "
                          f"best {float(bb.best_p):.4f} at cost {bb.best_c}  bound {float(u):.4f}  "
                          f"{time.perf_counter() - t0:.1f} s"})  # fmt: skip
            # At every expansion: one evaluates the successors in every world (tens of ms with many worlds).
            stop = budget.stop_reason()
            if stop is None and max_expansions is not None and bb.expanded >= max_expansions:
                stop = f"expansion limit of {max_expansions}"
            if stop:
                break
            bb.expand(state, g)
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM / SIGHUP on the command line: the incumbent, partial
        stop, interrupted = getattr(exc, "reason", "interrupted"), True
    bound = bb.best_p if stop is None else max(bb.best_p, top)
    plan = path_to(bb.best_s, bb.parent)
    # The path can be cheaper than recorded when an ancestor was reached more cheaply later.
    cost = sum(joint.actions[i][1] for i in plan)
    seconds = time.perf_counter() - t0
    return SearchOutcome(
        plan, bb.best_p, cost, bound, stop is None, stop, bb.expanded, bb.generated, seconds, interrupted
    )


def evaluate_steps(ws: WorldSet, steps: list[Step]) -> tuple[Fraction, list[WorldRun]]:
    """The probability over the worlds that `steps` reaches the goal, and the run in each world."""
    runs = simulate_all(ws, steps)
    return sum((w.probability for w, r in zip(ws.worlds, runs, strict=True) if r.success), Fraction(0)), runs


def plan_over_worlds(
    ws: WorldSet,
    time_limit: float | None = None,
    max_expansions: int | None = None,
    heuristic: str = "lmcut",
    progress: Callable[[dict], None] | None = None,
    memory_limit: int | None = None,
) -> RobustResult:
    """The robust plan over the worlds, re-checked in every world; raises if no world can be solved."""
    check_time_limit(time_limit)
    out = search(ws, time_limit, max_expansions, heuristic, progress, memory_limit)
    if out.complete and out.probability == 0:
        raise InputError(
            "the problem is unsolvable: no plan reaches the goal in any candidate world "
            f"({len(ws.worlds)} worlds, {ws.completions} start-state completions)"
        )
    acts = ws.actions
    steps = [(acts[i].operator, acts[i].args) for i in out.actions]
    probability, runs = evaluate_steps(ws, steps)
    if probability != out.probability:
        raise AssertionError(f"re-check failed: search {out.probability}, simulation {probability}")
    estimate = None
    if not ws.exact:
        estimate = ws.estimate(lambda m, mu: _succeeds(ws, m, mu, out.actions))
    return RobustResult(
        plan=Plan(tuple(steps)),
        cost=out.cost,
        probability=float(probability),
        upper_bound=float(out.upper_bound),
        complete=out.complete,
        stop_reason=out.stop_reason,
        worlds=ws,
        runs=runs,
        expanded=out.expanded,
        generated=out.generated,
        interrupted=out.interrupted,
        seconds=out.seconds,
        estimate=estimate,
    )


def fall_back(result: RobustResult, other: PlanValue | None, name: str) -> bool:
    """When a budget stopped the search before it beat `other` (a plan valued over the same worlds), take
    `other` as the result, re-checked in every world, and record `name` as the fallback; True if it did.
    So a stopped search never writes a plan worse than the default plan (or the paper's robust plan)."""
    if result.complete or other is None:
        return False
    if not _better(Fraction(other.probability), other.cost, Fraction(result.probability), result.cost):
        return False
    probability, runs = evaluate_steps(result.worlds, list(other.plan.steps))
    result.plan, result.cost, result.probability, result.runs = other.plan, other.cost, float(probability), runs
    result.fallback = name
    return True


def valued(ws: WorldSet, plan: Plan, cost: int) -> PlanValue:
    """A plan with its success probability over the worlds `ws`."""
    probability, _ = evaluate_steps(ws, list(plan.steps))
    return PlanValue(plan, cost, float(probability))


def default_plan(ws: WorldSet, planner: Planner, budget: Budget = UNLIMITED) -> PlanValue | None:
    """The optimal plan in M~ (docs/spec.md §5's baseline) with its success probability over the worlds;
    None when there is none, or when `budget` stopped its search."""
    task = ws.task
    outcome = planner.solve(Instance(task.domain, task.problem, task=task), budget=budget)
    if outcome.status in (Status.TIME, Status.MEMORY):
        return None
    found = outcome.answer()
    if found is None:
        return None
    probability, _ = evaluate_steps(ws, list(found.steps))
    return PlanValue(found.plan, found.cost, float(probability))


def best_candidate_plan(
    ws: WorldSet, domains: list[Domain], planner: Planner, deadline: float | None, memory_limit: int | None = None
) -> PlanValue | None:
    """The best over the worlds (most likely, then cheapest) of the optimal plans in `domains` (the candidates,
    most likely first, and their safe completions) on the worlds' problem, while `deadline` allows (the first
    plan at least half a second); None when none was found. A stopped robust search on many worlds may not
    have reached a goal in any world yet where one candidate's own plan already does in most."""
    best = None
    for k, domain in enumerate(domains):
        left = None if deadline is None else deadline - time.perf_counter()
        if left is not None:
            if left <= 0 and k:
                break
            left = max(left, 0.5 if not k else 0.01)
        outcome = planner.solve(Instance(domain, ws.task.problem), budget=Budget.within(left, memory_limit))
        found = outcome.answer() if outcome.status not in (Status.TIME, Status.MEMORY) else None
        if found is None:
            continue
        value = valued(ws, found.plan, found.cost)
        if best is None or _better(Fraction(value.probability), value.cost, Fraction(best.probability), best.cost):
            best = value
    return best


def _succeeds(ws: WorldSet, model: int, mu: int, actions: list[int]) -> bool:
    """Whether the plan reaches the goal in the world (model, mu); a completion's world as its twin skips
    and within its invariants."""
    final, skipped = _run(ws, model, ws.task.init | mu, actions)
    twin = ws.models[model].twin
    return (
        final != DEAD
        and ws.task.is_goal(final)
        and (twin is None or skipped == _run(ws, twin, ws.task.init | mu, actions)[1])
    )


def _run(ws: WorldSet, model: int, init: int, actions: list[int]) -> tuple[int, list[int]]:
    """The final state (DEAD if an invariant broke) and the skipped steps."""
    m = ws.models[model]
    s, skipped = init, []
    if m.breaks(s):
        return DEAD, skipped
    for k, i in enumerate(actions):
        pre, neg = m.pre[i], m.pre_neg[i]
        if s & pre == pre and not s & neg:
            s = (s & ~m.delete[i]) | m.add[i]
            if m.breaks(s):
                return DEAD, skipped
        else:
            skipped.append(k)
    return s, skipped
