"""Ferry, a domain of the foreign suite (public, never used by the paper): `data/ipc/ferry`."""

from __future__ import annotations

import random

from concretize.evaluation.domains.base import HAND, BenchmarkDomain, Configuration, foreign_domain, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem

NAME = "ferry"


def ferry(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC 2023 Ferry: 1-3 cars on 2-4 banks, each to another bank; `one`: a single car."""
    locations = [f"l{i}" for i in range(1, rng.randint(2, 4) + 1)]
    cars = [f"c{i}" for i in range(1, (1 if kind == "one" else rng.randint(2, 3)) + 1)]
    init = {Atom("at-ferry", (rng.choice(locations),)), Atom("empty-ferry")}
    goal = []
    for c in cars:
        here, there = rng.sample(locations, 2)
        init.add(Atom("at", (c, here)))
        goal.append(Atom("at", (c, there)))
    return problem(name, complete_domain(NAME).name, {"location": locations, "car": cars}, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Ferry (declares :negative-preconditions): on (car), added by board, required and deleted by debark.
    Configuration(
        name="ferry-on", benchmark=NAME, removed=("on",), seed=1, traces=3, tests=8, max_arity=1, max_changes=3,
        trace_kinds=("one", "many"),
    ),
    Configuration(
        name="ferry-on-one", benchmark=NAME, removed=("on",), seed=2, traces=3, tests=8, max_arity=1, max_changes=3,
        trace_kinds=("one",),
    ),
    Configuration(
        name="ferry-on-empty", benchmark=NAME, removed=("on", "empty-ferry"), seed=3, traces=4, tests=8, max_arity=1,
        max_changes=6, init_facts=1, trace_kinds=("many", "one"), waiver=HAND,
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="IPC",
    display="Ferry",
    load=lambda: foreign_domain(NAME),
    generate=ferry,
    kinds=("one", "many"),
    max_cost=14,
    configurations=CONFIGURATIONS,
)
