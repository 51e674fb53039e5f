"""The grounding's semi-naive indexed join against the plain nested-loop join it replaced.

`reference_actions` is the fixpoint as it was before the indexes (every layer joined again
over every reached fact): on random typed domains with constants, repeated variables,
zero-arity, static and negated static preconditions and equalities, `ground` must produce
the same ground actions in the same order (the planners' tie-breaks follow that order).
"""

from __future__ import annotations

import random
from itertools import product

import pytest

from concretize.planning.grounding import _OperatorJoin, ground
from concretize.strips.pddl_io import parse_domain_text, parse_problem_text


def _plain_bindings(join: _OperatorJoin, reached: dict, static_true: dict):
    """Every binding the reached facts support, by a nested-loop join over `join.order`."""
    values: list = [None] * len(join.params)

    def term(x):
        return values[x] if isinstance(x, int) else x

    def consistent() -> bool:
        for a, b, eq in join.equalities:
            if (term(a) == term(b)) != eq:
                return False
        return all(tuple(term(x) for x in args) not in static_true.get(p, ()) for p, args in join.static_neg)

    def rec(k: int):
        if k == len(join.order):
            for combo in product(*(join.allowed_sorted[i] for i in join.free)):
                for i, v in zip(join.free, combo, strict=True):
                    values[i] = v
                if consistent():
                    yield tuple(values)
            for i in join.free:
                values[i] = None
            return
        pred, args = join.order[k]
        for fact in reached.get(pred, ()):
            assigned = []
            ok = True
            for x, v in zip(args, fact, strict=True):
                if isinstance(x, int):
                    if values[x] is None:
                        if v not in join.allowed[x]:
                            ok = False
                            break
                        values[x] = v
                        assigned.append(x)
                    elif values[x] != v:
                        ok = False
                        break
                elif x != v:
                    ok = False
                    break
            if ok:
                yield from rec(k + 1)
            for x in assigned:
                values[x] = None

    yield from rec(0)


def reference_actions(domain, problem) -> list[tuple[str, tuple[str, ...]]]:
    """The ground actions of the plain fixpoint, in the order it finds them."""
    objects_by_type = domain.objects_by_type(problem.objects)
    fluent = {a.predicate for op in domain.operators for a in (*op.add, *op.delete)}
    static = frozenset(p.name for p in domain.predicates if p.name not in fluent)
    static_by_pred: dict = {}
    for a in problem.init:
        if a.predicate in static:
            static_by_pred.setdefault(a.predicate, set()).add(a.args)
    reached: dict = {}
    for a in sorted(problem.init):
        reached.setdefault(a.predicate, {})[a.args] = None
    joins = [_OperatorJoin(op, domain, objects_by_type, static, {}) for op in domain.operators]
    found: dict = {}
    dirty = set(reached) | {"__always__"}
    while dirty:
        new_preds = set()
        for join in joins:
            if "__always__" not in dirty and not (join.predicates & dirty):
                continue
            for values in list(_plain_bindings(join, reached, static_by_pred)):
                if (join.op.name, values) in found:
                    continue
                found[(join.op.name, values)] = None
                binding = dict(zip(join.params, values, strict=True))
                for a in join.op.add:
                    g = a.substitute(binding)
                    bucket = reached.setdefault(g.predicate, {})
                    if g.args not in bucket:
                        bucket[g.args] = None
                        new_preds.add(g.predicate)
        dirty = new_preds
    return list(found)


def random_task(rng: random.Random) -> tuple[str, str]:
    """A random typed domain (with a constant) and a problem over it, as PDDL text."""
    types = ["ta", "tb"]
    preds = [(f"p{i}", [rng.choice(types) for _ in range(rng.randint(0, 3))]) for i in range(rng.randint(3, 6))]
    ops = []
    for j in range(rng.randint(1, 4)):
        params = [rng.choice(types) for _ in range(rng.randint(0, 3))]

        def atom(params=params):
            name, arg_types = preds[rng.randrange(len(preds))]
            args = []
            for t in arg_types:
                fitting = [f"?x{k}" for k, pt in enumerate(params) if pt == t]
                if t == "ta" and rng.random() < 0.15:
                    fitting = ["c0"]
                if not fitting:
                    return None
                args.append(rng.choice(fitting))
            return f"({' '.join([name, *args])})"

        pre = {a for a in (atom() for _ in range(rng.randint(0, 3))) if a}
        neg = {a for a in (atom() for _ in range(rng.randint(0, 1))) if a} - pre
        add = {a for a in (atom() for _ in range(rng.randint(1, 2))) if a}
        ptext = " ".join(f"?x{k} - {t}" for k, t in enumerate(params))
        eq = ""
        same = [(a, b) for a in range(len(params)) for b in range(a + 1, len(params)) if params[a] == params[b]]
        if same and rng.random() < 0.4:
            a, b = rng.choice(same)
            eq = f"(not (= ?x{a} ?x{b}))" if rng.random() < 0.7 else f"(= ?x{a} ?x{b})"
        body = " ".join(sorted(pre)) + " " + " ".join(f"(not {a})" for a in sorted(neg)) + " " + eq
        ops.append(
            f"(:action a{j} :parameters ({ptext}) :precondition (and {body}) :effect (and {' '.join(sorted(add))}))"
        )
    decl = " ".join(f"({n} {' '.join(f'?v{k} - {t}' for k, t in enumerate(ts))})" for n, ts in preds)
    domain = (
        "(define (domain r) (:requirements :strips :typing :negative-preconditions :equality)"
        f" (:types ta tb) (:constants c0 - ta) (:predicates {decl}) {' '.join(ops)})"
    )
    objects = {
        "ta": ["c0", *(f"a{i}" for i in range(rng.randint(1, 4)))],
        "tb": [f"b{i}" for i in range(rng.randint(1, 4))],
    }
    init = set()
    for _ in range(rng.randint(1, 12)):
        name, arg_types = rng.choice(preds)
        init.add(f"({' '.join([name, *(rng.choice(objects[t]) for t in arg_types)])})")
    obj_text = " ".join(objects["ta"][1:]) + " - ta " + " ".join(objects["tb"]) + " - tb"
    problem = (
        f"(define (problem q) (:domain r) (:objects {obj_text}) (:init {' '.join(sorted(init))})"
        " (:goal (and)))"
    )
    return domain, problem


@pytest.mark.parametrize("seed", range(120))
def test_indexed_grounding_is_the_plain_one(seed: int) -> None:
    rng = random.Random(seed)
    domain_text, problem_text = random_task(rng)
    domain = parse_domain_text(domain_text, "d.pddl")
    problem = parse_problem_text(problem_text, domain, "p.pddl")
    task = ground(domain, problem)
    assert [(a.operator, a.args) for a in task.actions] == reference_actions(domain, problem)


def test_chain_grounds_every_move() -> None:
    """A chain of rooms: each move between neighbours, in the order the plain join found them."""
    n = 30
    domain = parse_domain_text(
        "(define (domain chain) (:requirements :strips :typing) (:types room)"
        " (:predicates (at ?r - room) (connected ?a ?b - room))"
        " (:action move :parameters (?from ?to - room) :precondition (and (at ?from) (connected ?from ?to))"
        " :effect (and (at ?to) (not (at ?from)))))",
        "chain.pddl",
    )
    links = " ".join(f"(connected r{i} r{i + 1}) (connected r{i + 1} r{i})" for i in range(n - 1))
    problem = parse_problem_text(
        f"(define (problem c) (:domain chain) (:objects {' '.join(f'r{i}' for i in range(n))} - room)"
        f" (:init (at r0) {links}) (:goal (at r{n - 1})))",
        domain,
        "p.pddl",
    )
    actions = [(a.operator, a.args) for a in ground(domain, problem).actions]
    assert len(actions) == 2 * (n - 1)
    assert actions == reference_actions(domain, problem)
