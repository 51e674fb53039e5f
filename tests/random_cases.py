"""Random domains, problems, models and learning cases, shared by the tests that check against references."""

from __future__ import annotations

import heapq
import random

from concretize.errors import ConcretizeError
from concretize.learning.modelspace import CandidateModel, ModelSpace
from concretize.learning.modeltest import ModelTester
from concretize.planning.backends import BuiltinPlanner, Instance
from concretize.planning.grounding import Task
from concretize.strips.pddl_io import parse_domain_text, parse_problem_text
from concretize.traces.teacher import teacher_traces

from helpers import single_edits


def random_domain(rng: random.Random, negative: bool = False) -> tuple[str, list[str], list[tuple[str, list[str]]]]:
    """A domain whose operators tend to chain: each needs something another adds; with `negative`, it
    declares `:negative-preconditions` and its operators may require atoms false (often one they add,
    a one-time action, the kind a negative precondition edit learns)."""
    types = ["t1", "t2"][: rng.randint(1, 2)]
    preds = [(f"p{i}", [rng.choice(types) for _ in range(rng.randint(0, 2))]) for i in range(rng.randint(3, 5))]
    n_ops = rng.randint(2, 4)
    adds_of = [rng.sample(range(len(preds)), rng.randint(1, 2)) for _ in range(n_ops)]
    ops = []
    for j in range(n_ops):
        params = [rng.choice(types) for _ in range(rng.randint(1, 2))]

        def atom(i: int, params: list[str] = params) -> str | None:
            name, arg_types = preds[i]
            args = []
            for t in arg_types:
                fitting = [f"?x{k}" for k, pt in enumerate(params) if pt == t]
                if not fitting:
                    return None
                args.append(rng.choice(fitting))
            return f"({' '.join([name, *args])})"

        others = [i for k, a in enumerate(adds_of) if k != j for i in a]
        needs = rng.sample(others, min(len(others), rng.randint(0, 2))) if others else []
        pre = {a for a in map(atom, needs) if a}
        add = {a for a in map(atom, adds_of[j]) if a}
        delete = {a for a in (atom(rng.randrange(len(preds))) for _ in range(rng.randint(0, 1))) if a} - add
        conditions = sorted(pre)
        if negative:
            neg = {rng.choice(sorted(add))} if add and rng.random() < 0.6 else set()
            neg |= {a for a in (atom(rng.randrange(len(preds))) for _ in range(rng.randint(0, 1))) if a}
            conditions += [f"(not {a})" for a in sorted(neg - pre)]
        ptext = " ".join(f"?x{k} - {t}" for k, t in enumerate(params))
        effect = " ".join(sorted(add)) + " " + " ".join(f"(not {a})" for a in sorted(delete))
        ops.append(
            f"(:action a{j} :parameters ({ptext}) :precondition (and {' '.join(conditions)}) :effect (and {effect}))"
        )
    decl = " ".join(f"({n} {' '.join(f'?v{k} - {t}' for k, t in enumerate(ts))})" for n, ts in preds)
    requirements = ":strips :typing :negative-preconditions" if negative else ":strips :typing"
    header = f"(define (domain r) (:requirements {requirements}) (:types {' '.join(types)})"
    text = f"{header} (:predicates {decl}) {' '.join(ops)})"
    return text, types, preds


def random_problem(rng: random.Random, types: list[str], preds, i: int) -> str:
    objects = {t: [f"{t}o{k}" for k in range(rng.randint(1, 2))] for t in types}

    def atom() -> str:
        name, arg_types = rng.choice(preds)
        return f"({' '.join([name] + [rng.choice(objects[t]) for t in arg_types])})"

    init = sorted({atom() for _ in range(rng.randint(0, 3))})
    goal = sorted({atom() for _ in range(rng.randint(1, 2))})
    otext = " ".join(f"{' '.join(v)} - {t}" for t, v in objects.items())
    body = f"(:objects {otext}) (:init {' '.join(init)}) (:goal (and {' '.join(goal)}))"
    return f"(define (problem q{i}) (:domain r) {body})"


def draw_case(rng: random.Random, negative: bool = False):
    """One draw: (M~, traces, settings), or None if no problem is solvable, nothing is removable or M~ passes
    (`negative`: a domain with negative preconditions, `random_domain`)."""
    text, types, preds = random_domain(rng, negative)
    try:
        domain = parse_domain_text(text)
    except ConcretizeError:
        return None
    problems = []
    for i in range(rng.randint(1, 2)):
        try:
            problem = parse_problem_text(random_problem(rng, types, preds, i), domain)
        except ConcretizeError:
            continue
        if BuiltinPlanner().solve(Instance(domain, problem)).answer() is not None:
            problems.append((f"q{i}", problem))
    if not problems:
        return None
    in_goals = {a.predicate for _, p in problems for a in p.goal}
    removable = [p.name for p in domain.predicates if p.name not in in_goals]
    if not removable:
        return None
    removed = frozenset(rng.sample(removable, min(len(removable), rng.randint(1, 2))))
    incomplete, traces = teacher_traces(domain, removed, problems, BuiltinPlanner())
    settings = {
        "max_arity": rng.randint(0, 2),
        "max_changes": 3,
        "max_predicates": rng.randint(1, 2),
        "init_facts": rng.randint(0, 1),
        **({"negative_edits": True} if negative else {}),  # the fourth list searched
    }
    tester = ModelTester(ModelSpace(incomplete, settings["max_arity"]), traces)
    if all(o.passed for o in tester.test(CandidateModel(tester.space, ()))):
        return None  # M~ already explains the traces: nothing to learn
    return incomplete, traces, settings


MAX_DRAWS = 100


def cheapest_cost(task: Task, init: int, below: int) -> int | None:
    """The cost of a cheapest strict plan from `init` if it is below `below`, by plain Dijkstra."""
    if below <= 0:
        return None
    best = {init: 0}
    heap = [(0, init)]
    while heap:
        g, s = heapq.heappop(heap)
        if g > best[s]:
            continue
        if task.is_goal(s):
            return g
        for a in task.actions:
            if s & a.pre == a.pre and not s & a.pre_neg:
                t = (s & ~a.delete) | a.add
                if g + a.cost < min(below, best.get(t, below)):
                    best[t] = g + a.cost
                    heapq.heappush(heap, (g + a.cost, t))
    return None


def first_case(seed: int, negative: bool = False):
    """(M~, traces, settings) of the first draw of `draw_case` where M~ fails."""
    rng = random.Random(seed)
    for _ in range(100):
        case = draw_case(rng, negative)
        if case is not None:
            return case
    return None


def random_models(space: ModelSpace, rng: random.Random, count: int, max_edits: int) -> list[CandidateModel]:
    """Random walks of single edits from M~; each walk's models in order, so that models
    with more preconditions or deletes than an earlier one come up (ProvenTasks covers them)."""
    models: dict = {}
    while len(models) < count:
        key = ()
        for _ in range(rng.randint(1, max_edits)):
            succ = sorted(single_edits(space, key, space.max_arity, 2))
            if not succ:
                break
            key = rng.choice(succ)
            models.setdefault(key, None)
    return [CandidateModel(space, k) for k in models]
