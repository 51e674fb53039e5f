"""Gripper, a domain of the foreign suite (public, never used by the paper): `data/ipc/gripper`."""

from __future__ import annotations

import random

from concretize.evaluation.domains.base import BenchmarkDomain, Configuration, foreign_domain, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem

NAME = "gripper"


def gripper(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC Gripper (untyped): 1-3 balls in 2-3 rooms to other rooms; `one`: one gripper, `two`: left and right."""
    rooms = [f"room{i}" for i in range(1, rng.randint(2, 3) + 1)]
    balls = [f"ball{i}" for i in range(1, rng.randint(1, 3 if kind == "one" else 2) + 1)]
    grippers = ["left"] if kind == "one" else ["left", "right"]
    init = {Atom("at-robby", (rng.choice(rooms),))}
    init |= {Atom("room", (r,)) for r in rooms} | {Atom("ball", (b,)) for b in balls}
    init |= {Atom("gripper", (g,)) for g in grippers} | {Atom("free", (g,)) for g in grippers}
    goal = []
    for b in balls:
        here, there = rng.sample(rooms, 2)
        init.add(Atom("at", (b, here)))
        goal.append(Atom("at", (b, there)))
    return problem(name, complete_domain(NAME).name, {"object": rooms + balls + grippers}, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Gripper: carry (ball, gripper), added by pick, required and deleted by drop.
    Configuration(
        name="gripper-carry", benchmark=NAME, removed=("carry",), seed=1, traces=3, tests=8, max_arity=2,
        max_changes=3, trace_kinds=("one", "two"),
    ),
    Configuration(
        name="gripper-carry-one", benchmark=NAME, removed=("carry",), seed=2, traces=3, tests=10, max_arity=2,
        max_changes=3, trace_kinds=("one",), test_kinds=("two", "one"),
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="IPC",
    display="Gripper",
    load=lambda: foreign_domain(NAME),
    generate=gripper,
    kinds=("one", "two"),
    max_cost=14,
    configurations=CONFIGURATIONS,
)
