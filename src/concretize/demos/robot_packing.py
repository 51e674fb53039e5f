"""The simulated robot packing domain (paper IV.B, Fig. 3): problems and the end-to-end scenario.

The domain is embedded in `data/robot_packing/` (complete `domain.pddl`, incomplete
`incomplete.pddl`, four teaching problems and the standard `scenario.pddl`). The
scenario: teacher traces from M*, candidate models learned from them, a robust plan
and the default plan (optimal in M~) for a new problem, both judged in M*.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from typing import TYPE_CHECKING

from concretize.data import data_path, demonstrations
from concretize.errors import InputError
from concretize.planning.backends import Instance, Planner, make_planner
from concretize.planning.plan_evaluation import PlanEvaluation, evaluate_plan
from concretize.strips.model import Domain, Part, Problem
from concretize.strips.pddl_io import parse_domain, parse_problem, parse_problem_text
from concretize.strips.plans import Plan
from concretize.traces.projection import project_problem

if TYPE_CHECKING:
    from concretize.learning.candidates import Candidate, CandidateSet
    from concretize.traces.teacher import Trace

DATA = "robot_packing"
REMOVED = frozenset({"not_fragile"})
TEACHING = ("train1", "train2", "train3", "train4")
# Fragility is a property of one item (arity 1), and one teaching problem has two
# sturdy items dropped one onto the other, so a trace needs two unknown start facts.
LEARN_SETTINGS = {"method": "ss", "init_facts": 2, "max_arity": 1}

FRAGILE_NAMES = ("glass", "vase", "cup", "bowl", "lamp", "egg", "mug", "plate", "bulb")
STURDY_NAMES = ("tin", "brick", "book", "can", "drill", "ball", "block", "toy", "stone")


def complete_domain() -> Domain:
    """M*: the domain with the fragility predicate."""
    return parse_domain(data_path(DATA, "domain.pddl"))


def incomplete_domain() -> Domain:
    """M~: the robot's model, without `not_fragile`."""
    return parse_domain(data_path(DATA, "incomplete.pddl"))


def embedded_problem(name: str, domain: Domain | None = None) -> Problem:
    """An embedded problem (`scenario`, `train1`...) of the complete domain."""
    return parse_problem(data_path(DATA, f"{name}.pddl"), domain or complete_domain())


def fragile_items(problem: Problem) -> list[str]:
    """The items of a complete-domain problem without `(not_fragile ...)` in the initial state."""
    sturdy = {a.args[0] for a in problem.init if a.predicate == "not_fragile"}
    return [o.name for o in problem.objects if o.types == ("item",) and o.name not in sturdy]


def generate_problem(
    seed: int,
    items: int = 3,
    fragile: int = 1,
    in_containers: int = 1,
    cluttered: int = 0,
    boxes: int | None = None,
) -> Problem:
    """A random problem of the complete domain, the same for the same arguments.

    Of `items` items, `fragile` are fragile, `in_containers` stand in a container
    (one each, opened from the top by its button) and `cluttered` lack clear
    surroundings (no horizontal grasp); the three choices are independent. Every box
    holds at most one fragile item (on top), so `boxes` (default: enough for the
    fragile items, at least one) must be at least `fragile`.
    """
    boxes = max(1, fragile) if boxes is None else boxes
    for what, value in (("fragile", fragile), ("in_containers", in_containers), ("cluttered", cluttered)):
        if not 0 <= value <= items:
            raise InputError(f"{what} must be between 0 and the number of items ({items}), got {value}")
    if items < 1 or boxes < max(1, fragile):
        raise InputError(
            f"need at least one item and one box per fragile item (items {items}, fragile {fragile}, boxes {boxes})"
        )
    rng = random.Random(seed)
    order = list(range(items))
    fragile_set = set(rng.sample(order, fragile))
    container_set = set(rng.sample(order, in_containers))
    cluttered_set = set(rng.sample(order, cluttered))
    names = _item_names(rng, [i in fragile_set for i in order])
    boxes_ = [f"box{k + 1}" for k in range(boxes)]
    init = ["(handempty)", "(= (total-cost) 0)", *(f"(box_empty {b})" for b in boxes_)]
    containers = []
    for i, name in enumerate(names):
        init.append(f"(loose {name})")
        if i not in cluttered_set:
            init.append(f"(clear {name})")
        if i in container_set:
            containers.append(f"bin{len(containers) + 1}")
            init.append(f"(in_container {name} {containers[-1]})")
        else:
            init.append(f"(top_free {name})")
        if i not in fragile_set:
            init.append(f"(not_fragile {name})")
    objects = f"{' '.join(names)} - item {' '.join(boxes_)} - box"
    if containers:
        objects += f" {' '.join(containers)} - container"
    text = (
        f"(define (problem robot-packing-{seed})\n  (:domain robot_packing)\n  (:objects {objects})\n"
        f"  (:init {' '.join(init)})\n"
        f"  (:goal (and {' '.join(f'(item_packed {n})' for n in names)}))\n"
        "  (:metric minimize (total-cost)))\n"
    )
    return parse_problem_text(text, complete_domain(), f"<generated seed {seed}>")


def _item_names(rng: random.Random, is_fragile: list[bool]) -> list[str]:
    """Names a person can read fragility from (the robot cannot: names mean nothing to it)."""
    pools = {True: list(FRAGILE_NAMES), False: list(STURDY_NAMES)}
    for pool in pools.values():
        rng.shuffle(pool)
    used = {True: 0, False: 0}
    names = []
    for f in is_fragile:
        pool, k = pools[f], used[f]
        names.append(pool[k] if k < len(pool) else f"{pool[k % len(pool)]}{k // len(pool) + 1}")
        used[f] += 1
    return names


def is_true_constraint(candidate: Candidate, complete: Domain) -> bool:
    """Whether a candidate is M*'s `not_fragile` up to renaming: one item predicate, the same edits."""
    model = candidate.model
    if model.n_predicates != 1 or [p.types for p in model.predicate_defs[0].parameters] != [("item",)]:
        return False
    edits = {(op, part, atom.args) for op, part, atom in model.edit_atoms()}
    truth = {(op.name, Part.PRE, a.args) for op in complete.operators for a in op.pre if a.predicate in REMOVED}
    return edits == truth


@dataclass
class Judged:
    """A plan for the scenario's problem, judged in M*."""

    plan: Plan
    cost: int
    in_true_model: PlanEvaluation
    probability: float  # of reaching the goal over the candidate worlds


@dataclass
class Scenario:
    """Everything the end-to-end scenario produced."""

    complete: Domain
    incomplete: Domain
    problem: Problem  # the new problem, complete
    traces: list[Trace]
    learned: CandidateSet
    default: Judged
    robust: Judged

    @property
    def true_constraint_learned(self) -> bool:
        return any(is_true_constraint(c, self.complete) for c in self.learned.candidates)


def run_scenario(problem: Problem | None = None, planner_name: str = "builtin") -> Scenario:
    """Learn from the embedded teaching problems, then plan for `problem` (default: the standard scenario)."""
    from concretize.api import learn, robust_plan
    from concretize.robust.planner import evaluate_steps
    from concretize.traces.teacher import demonstrated_traces

    planner = make_planner(planner_name)
    complete = complete_domain()
    problem = problem or embedded_problem("scenario", complete)
    incomplete, traces = demonstrated_traces(complete, REMOVED, demonstrations(DATA, TEACHING, complete), planner)
    learned = learn(incomplete, traces, planner=planner_name, **LEARN_SETTINGS)
    projected = project_problem(problem, REMOVED)
    default = planner.solve(Instance(incomplete, projected)).answer()
    if default is None:
        raise InputError(f"problem '{problem.name}' has no plan even in the incomplete model")
    robust = robust_plan(learned, projected, planner=planner_name)
    p_default, _ = evaluate_steps(robust.worlds, list(default.steps))
    return Scenario(
        complete=complete,
        incomplete=incomplete,
        problem=problem,
        traces=traces,
        learned=learned,
        default=_judge(default.plan, default.cost, complete, problem, planner, float(p_default)),
        robust=_judge(robust.plan, robust.cost, complete, problem, planner, robust.probability),
    )


def _judge(plan: Plan, cost: int, complete: Domain, problem: Problem, planner: Planner, probability: float) -> Judged:
    return Judged(plan, cost, evaluate_plan(complete, problem, plan, planner), probability)
