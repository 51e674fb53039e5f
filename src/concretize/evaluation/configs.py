"""Benchmark configurations like the paper's Table 1: what is removed, which problems, which settings.

A configuration names a benchmark domain (`generators.BENCHMARKS`), the removed
predicates, a seed, how many teacher traces and held-out test problems it has, and
the learning settings. Its problems come from the domain's generator: the traces from
one stream seeded with the seed whose kinds cycle through `trace_kinds`, trace k being
the next problem of the stream that passes trace k's filter; the tests likewise from a
second stream (`test_kinds`). The filters:

* trace k must show the removed predicate `removed[k % len(removed)]` at work: a step
  of the teacher's plan requires it, and without it the optimal cost is at least
  `trace_gaps[k]` lower than in M* (a gap of 0 admits any problem, e.g. one where a tool
  is not used, which rules out models that require it), so every removed predicate
  fails M~ in some trace (a gap of 2 for holds-bomb, say, makes the teacher fetch a
  second bomb, which shows that detonating deletes it);
* a test problem must make the removed set matter: the optimal cost in M~ is below the
  one in M*, so every default plan (optimal in M~) fails in M* (a plan that reaches the
  goal under GE costs at least the optimum of M*);
* plans are short (`MAX_COST`), problems are pairwise distinct, tests are not traces.

Removed predicates are the paper's kind (`paper_removable`): added by one action,
required by another, absent from the initial states (and never in a goal). In packing
those are box_open, holding and on_top; the paper's own motivating predicate
not_fragile is static and true in initial states, so its configuration waives the
property (`waiver`) and lets learning add one start fact per trace (`init_facts=1`),
with traces whose teacher stacks on a single sturdy item.

`CONFIGS` are the paper's rows (the suite `paper`); `FOREIGN` are the rows of the foreign
suite, on the public domains of `foreign` (issue 21), written the same way.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

from concretize.evaluation import foreign
from concretize.evaluation.generators import complete_domain, problem_stream
from concretize.learning.modelspace import ModelKey, ModelSpace, model_key
from concretize.learning.settings import LearnSettings
from concretize.planning.backends import BuiltinPlanner, Instance, Planner
from concretize.strips.model import Domain, Problem
from concretize.traces.projection import project_domain, project_problem

MAX_COST = {"rovers": 12, "gold-miner": 18, "packing": 14, **dict.fromkeys(foreign.BENCHMARKS, 14)}
MAX_DRAWS = 400


@dataclass(frozen=True)
class Configuration:
    """One row of the benchmark: a domain with some predicates removed, its problems and settings."""

    name: str
    benchmark: str
    removed: tuple[str, ...]
    seed: int
    traces: int
    tests: int
    max_arity: int = 2
    max_changes: int = 4
    init_facts: int = 0
    trace_kinds: tuple[str, ...] = ()  # kinds of the trace problems, cycled; () = every kind
    test_kinds: tuple[str, ...] = ()
    trace_gaps: tuple[int, ...] = (1,)  # per trace, cycled: how much cheaper it must be without its predicate
    waiver: str = ""  # why the configuration departs from the paper's removal property

    @property
    def max_predicates(self) -> int:
        return len(self.removed)

    @property
    def complete(self) -> Domain:
        return complete_domain(self.benchmark)

    @property
    def incomplete(self) -> Domain:
        return project_domain(self.complete, frozenset(self.removed))

    def settings(self, method: str = "ss", **overrides) -> LearnSettings:
        """The configuration's learning settings for `method`; `overrides` set budgets, planner, ..."""
        values = {
            "method": method,
            "max_arity": self.max_arity,
            "max_predicates": self.max_predicates,
            "max_changes": self.max_changes,
            "init_facts": self.init_facts,
        }
        return LearnSettings(**{**values, **overrides})


def paper_removable(domain: Domain, problems: Iterable[Problem]) -> tuple[str, ...]:
    """Predicates added by one operator and required by another, in no initial state and no goal."""
    problems = list(problems)
    in_problems = {a.predicate for p in problems for a in (*p.init, *p.goal, *p.goal_neg)}
    result = []
    for pred in domain.predicates:
        adders = {op.name for op in domain.operators if any(a.predicate == pred.name for a in op.add)}
        users = {op.name for op in domain.operators if any(a.predicate == pred.name for a in op.pre)}
        if any(a != u for a in adders for u in users) and pred.name not in in_problems:
            result.append(pred.name)
    return tuple(result)


def true_model_key(complete: Domain, removed: Iterable[str], space: ModelSpace) -> ModelKey:
    """The canonical key of M* itself in the model space of M~: each removed predicate's edits."""
    return model_key(space, complete, removed)


@dataclass(frozen=True)
class Instances:
    """A configuration's problems: the teacher's (traces) and the held-out test problems."""

    traces: list[tuple[str, Problem]]
    tests: list[tuple[str, Problem]]


class _Selector:
    """Draws the problems that pass a configuration's filters."""

    def __init__(self, config: Configuration, planner: Planner) -> None:
        self.config = config
        self.planner = planner
        self.complete = config.complete

    def matters(self, problem: Problem, removed: frozenset[str], gap: int, used: bool) -> bool:
        """Whether M* solves `problem` within MAX_COST, if `used` by a plan with a step that
        requires a predicate of `removed`, and the optimum without them is `gap` cheaper."""
        teacher = self.planner.solve(Instance(self.complete, problem)).answer()
        if teacher is None or teacher.cost > MAX_COST[self.config.benchmark]:
            return False
        required = {a.predicate for op, _ in teacher.steps for a in self.complete.operator(op).pre}
        if used and not required & removed:
            return False
        if gap == 0:
            return True
        projected = self.planner.solve(
            Instance(project_domain(self.complete, removed), project_problem(problem, removed))
        ).answer()
        return projected is not None and projected.cost <= teacher.cost - gap

    def pick(self, stream: Iterator[tuple[str, Problem]], removed: frozenset[str], taken: set, **filters) -> Problem:
        for _ in range(MAX_DRAWS):
            _, problem = next(stream)
            key = (problem.objects, problem.init, problem.goal)
            if key not in taken and self.matters(problem, removed, **filters):
                taken.add(key)
                return problem
        raise RuntimeError(f"configuration {self.config.name}: no problem in {MAX_DRAWS} draws passes {filters}")


def instances(config: Configuration, planner: Planner | None = None) -> Instances:
    """The configuration's trace and test problems: deterministic in its seed (and in the
    planner's choice among optimal plans, which the `used` filter looks at)."""
    sel = _Selector(config, planner or BuiltinPlanner())
    taken: set = set()
    stream = problem_stream(config.benchmark, config.seed, config.trace_kinds or None, prefix="t")
    traces = []
    for k in range(config.traces):
        target = frozenset({config.removed[k % len(config.removed)]})
        gap = config.trace_gaps[k % len(config.trace_gaps)]
        traces.append(sel.pick(stream, target, taken, gap=gap, used=gap > 0))
    stream = problem_stream(config.benchmark, f"{config.seed}/tests", config.test_kinds or None, prefix="test")
    tests = [sel.pick(stream, frozenset(config.removed), taken, gap=1, used=False) for _ in range(config.tests)]
    return Instances([(p.name, p) for p in traces], [(p.name, p) for p in tests])


def check_configuration(config: Configuration, problems: Iterable[Problem]) -> None:
    """Raise ValueError unless the removed predicates have the paper's property in `problems`
    (or the configuration says why not) and the settings can express the true model."""
    complete = config.complete
    removable = paper_removable(complete, problems)
    off = [p for p in config.removed if p not in removable]
    if off and not config.waiver:
        raise ValueError(f"{config.name}: {', '.join(off)} not added by one action, required by another, never initial")
    if off and config.init_facts < 1:
        raise ValueError(f"{config.name}: predicates in initial states need init_facts >= 1")
    space = ModelSpace(config.incomplete, config.max_arity)
    key = true_model_key(complete, config.removed, space)
    if max(arity for arity, _ in key) > config.max_arity:
        raise ValueError(f"{config.name}: max_arity {config.max_arity} is below the removed predicates' arity")
    if sum(len(edits) for _, edits in key) > config.max_changes:
        raise ValueError(f"{config.name}: max_changes {config.max_changes} is below the true model's edits")


FOREIGN_NAMES = {**{b: b for b in foreign.BENCHMARKS}, "blocks": "blocksworld", "rescue": "searchandrescue"}


def _c(name: str, removed: str, seed: int, traces: int, tests: int, arity: int, changes: int, kinds: str, **kw):
    """A configuration written compactly: removed predicates and trace kinds as words."""
    benchmark = {"rovers": "rovers", "miner": "gold-miner", "packing": "packing", **FOREIGN_NAMES}[name.split("-")[0]]
    tests_kinds = tuple(kw.pop("test_kinds", "").split())
    return Configuration(
        name, benchmark, tuple(removed.split()), seed, traces, tests, arity, changes,
        trace_kinds=tuple(kinds.split()), test_kinds=tests_kinds, **kw,
    )  # fmt: skip


FRAGILE = "the paper's motivating predicate (Fig. 1): static, true in initial states"

CONFIGS: tuple[Configuration, ...] = (
    # Rovers: calibrated (camera, rover), have_image (rover, objective, mode), have_soil_analysis
    # and have_rock_analysis (rover, waypoint).
    _c("rovers-cal", "calibrated", 1, 4, 8, 2, 3, "image2 cameras image mixed"),
    _c("rovers-img", "have_image", 2, 4, 8, 3, 2, "cameras image2 image mixed"),
    _c("rovers-soil", "have_soil_analysis", 3, 3, 8, 2, 2, "soil mixed"),
    _c("rovers-rock", "have_rock_analysis", 4, 3, 8, 2, 2, "rock mixed"),
    _c("rovers-cal-soil", "calibrated have_soil_analysis", 1, 6, 8, 2, 5, "image2 soil cameras mixed"),
    _c("rovers-soil-rock", "have_soil_analysis have_rock_analysis", 2, 4, 8, 2, 4, "soil rock mixed"),
    _c("rovers-cal-rock", "calibrated have_rock_analysis", 4, 6, 8, 2, 5, "image2 rock cameras mixed"),
    _c("rovers-cal-soil-rock", "calibrated have_soil_analysis have_rock_analysis", 1, 6, 8, 2, 7,
       "image2 soil rock cameras mixed mixed"),
    _c("rovers-img-soil-rock", "have_image have_soil_analysis have_rock_analysis", 2, 6, 8, 3, 6,
       "cameras soil rock image2 mixed mixed"),
    _c("rovers-cal-img-soil", "calibrated have_image have_soil_analysis", 3, 6, 8, 3, 7,
       "image2 cameras soil cameras image2 mixed"),
    # Gold-miner with deposit: holds-laser, holds-bomb, holds-gold (all 0-ary). A "bomb" trace
    # of gap 0 shows the laser unused. With all three removed, the first trace is a tool-free
    # one, so that OS's first iteration has a single predicate to explain.
    _c("miner-laser", "holds-laser", 5, 4, 10, 1, 4, "laser bomb", trace_gaps=(1, 0), test_kinds="laser bomb"),
    _c("miner-bomb", "holds-bomb", 2, 2, 10, 1, 3, "bomb", trace_gaps=(2,)),
    _c("miner-gold", "holds-gold", 3, 2, 10, 1, 3, "deposit2 open"),
    _c("miner-laser-bomb", "holds-laser holds-bomb", 1, 4, 10, 1, 7, "laser bomb", trace_gaps=(1, 2),
       test_kinds="laser bomb"),
    _c("miner-laser-gold", "holds-laser holds-gold", 3, 4, 10, 1, 7, "laser deposit2 laser open"),
    _c("miner-bomb-gold", "holds-bomb holds-gold", 2, 4, 10, 1, 6, "bomb deposit2 bomb open", trace_gaps=(2, 1)),
    *(
        _c(f"miner-all-{seed}", "holds-gold holds-bomb holds-laser", seed, 6, 10, 1, 10,
           "free bomb laser deposit2 bomb laser", trace_gaps=(1, 2, 1))
        for seed in (1, 2, 3)
    ),
    # Packing: box_open, holding, and the paper's not_fragile (waived, one start fact per trace;
    # holding with not_fragile is left out: a single two-place predicate explains both and its
    # plans fail). on_top appears only with three removed, with traces of every kind: then the one
    # candidate is a single 8-edit predicate whose optimal costs equal M*'s on every problem tried
    # (benchmarks/identifiability.py), so no optimal trace refutes it; its robust plans may stack an
    # item onto itself or into another open box, which M* forbids.
    _c("packing-box", "box_open", 1, 2, 10, 2, 3, "fragile"),
    _c("packing-hold", "holding", 2, 2, 10, 2, 5, ""),
    _c("packing-fragile", "not_fragile", 4, 3, 10, 2, 1, "one-sturdy", init_facts=1, waiver=FRAGILE,
       test_kinds="one-sturdy"),
    *(_c(f"packing-box-hold-{seed}", "box_open holding", seed, 3, 10, 2, 8, "fragile") for seed in (1, 2)),
    _c("packing-box-fragile", "box_open not_fragile", 2, 4, 10, 2, 4, "one-sturdy", init_facts=1, waiver=FRAGILE,
       test_kinds="one-sturdy"),
    *(
        _c(f"packing-all-{seed}", "box_open holding on_top", seed, 4, 10, 2, 12, "sturdy fragile one-sturdy",
           test_kinds="fragile one-sturdy")
        for seed in (1, 2)
    ),
    _c("packing-box-hold-fragile", "box_open holding not_fragile", 3, 6, 10, 2, 9, "one-sturdy", init_facts=1,
       waiver=FRAGILE, test_kinds="one-sturdy"),
)  # fmt: skip


HAND = "the free hand (handempty, empty-ferry, handsfree) holds in every initial state"

FOREIGN: tuple[Configuration, ...] = (
    # The foreign suite (`foreign`): public domains the paper never used, one or two removed predicates.
    # A second configuration of a domain often has traces of one kind only (`blocks-hold-tower`,
    # `logistics-in-truck`, ...) and tests of every kind: the traces then do not show every constraint.
    # Blocks: holding (added by pick-up and unstack, required and deleted by put-down and stack).
    _c("blocks-hold", "holding", 1, 4, 8, 1, 6, "tower restack"),
    _c("blocks-hold-tower", "holding", 2, 3, 8, 1, 6, "tower"),
    _c("blocks-hold-hand", "holding handempty", 3, 4, 8, 1, 12, "restack tower", init_facts=1, waiver=HAND),
    # Gripper: carry (ball, gripper), added by pick, required and deleted by drop.
    _c("gripper-carry", "carry", 1, 3, 8, 2, 3, "one two"),
    _c("gripper-carry-one", "carry", 2, 3, 10, 2, 3, "one", test_kinds="two one"),
    # Ferry (declares :negative-preconditions): on (car), added by board, required and deleted by debark.
    _c("ferry-on", "on", 1, 3, 8, 1, 3, "one many"),
    _c("ferry-on-one", "on", 2, 3, 8, 1, 3, "one"),
    _c("ferry-on-empty", "on empty-ferry", 3, 4, 8, 1, 6, "many one", init_facts=1, waiver=HAND),
    # Logistics: in (package, vehicle), added by the loads, required and deleted by the unloads.
    _c("logistics-in", "in", 1, 4, 8, 2, 6, "truck air"),
    _c("logistics-in-truck", "in", 2, 3, 10, 2, 6, "truck", test_kinds="air truck"),
    # Miconic: boarded (passenger), added by board, required and deleted by depart.
    _c("miconic-board", "boarded", 1, 3, 8, 1, 3, "up down"),
    _c("miconic-board-up", "boarded", 2, 3, 10, 1, 3, "up", test_kinds="down up"),
    # Driverlog: driving (driver, truck), added by board-truck, required by drive-truck and by
    # disembark-truck, which deletes it; in (obj, truck), as in logistics.
    _c("driverlog-driving", "driving", 1, 3, 8, 2, 4, "drive deliver"),
    _c("driverlog-in", "in", 2, 3, 8, 2, 3, "deliver"),
    _c("driverlog-driving-in", "driving in", 3, 4, 8, 2, 7, "drive deliver"),
    # Satellite: calibrated (instrument), added by calibrate, required by take_image, deleted by switch_on;
    # power_on (instrument), added by switch_on, required by calibrate and take_image, deleted by switch_off.
    _c("satellite-cal", "calibrated", 1, 3, 8, 1, 3, "one two"),
    _c("satellite-power", "power_on", 2, 3, 8, 1, 5, "two one"),
    _c("satellite-cal-power", "calibrated power_on", 3, 4, 8, 1, 8, "two one"),
    # Spanner: carrying (man, spanner), added by pickup_spanner, required by tighten_nut, never deleted.
    _c("spanner-carry", "carrying", 1, 3, 8, 2, 2, "one two"),
    _c("spanner-carry-one", "carrying", 2, 3, 10, 2, 2, "one", test_kinds="two"),
    # Childsnack (declares :negative-preconditions): ontray (sandwich, tray), added by put_on_tray,
    # required and deleted by the serves; at_kitchen_sandwich (sandwich), added by the makes, required
    # and deleted by put_on_tray.
    _c("childsnack-tray", "ontray", 1, 3, 8, 2, 5, "plain gluten"),
    _c("childsnack-kitchen", "at_kitchen_sandwich", 2, 3, 8, 1, 4, "plain gluten"),
    _c("childsnack-tray-kitchen", "ontray at_kitchen_sandwich", 3, 4, 8, 2, 9, "plain gluten"),
    # Grid (IPC 1998, a key held and a door unlocked): holding (key), added by pickup and
    # pickup-and-loose, required by unlock and putdown, deleted by putdown and pickup-and-loose.
    _c("grid-hold", "holding", 1, 3, 8, 1, 7, "door deliver"),
    _c("grid-hold-door", "holding", 2, 3, 8, 1, 7, "door", test_kinds="deliver door"),
    # Doors (PDDLGym): unlocked (room), added by pick, required by moveto.
    _c("doors-unlock", "unlocked", 1, 3, 8, 1, 2, "long short"),
    _c("doors-unlock-short", "unlocked", 2, 3, 10, 1, 2, "short", test_kinds="long"),
    # Search and rescue (PDDLGym): carrying (robot, person), added by pickup-person, required and
    # deleted by dropoff-person.
    _c("rescue-carry", "carrying", 1, 3, 8, 2, 3, "open walls"),
    _c("rescue-carry-walls", "carrying", 2, 3, 8, 2, 3, "walls"),
    _c("rescue-carry-hands", "carrying handsfree", 3, 4, 8, 2, 6, "open walls", init_facts=1, waiver=HAND,
       trace_gaps=(1, 0)),
)  # fmt: skip


def configuration(name: str) -> Configuration:
    """The configuration called `name` (of the paper's CONFIGS or of FOREIGN)."""
    for c in (*CONFIGS, *FOREIGN):
        if c.name == name:
            return c
    raise KeyError(f"no configuration '{name}' (known: {', '.join(c.name for c in (*CONFIGS, *FOREIGN))})")
