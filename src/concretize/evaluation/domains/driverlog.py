"""Driverlog, a domain of the foreign suite (public, never used by the paper): `data/ipc/driverlog`."""

from __future__ import annotations

import random

from concretize.evaluation.domains.base import BenchmarkDomain, Configuration, foreign_domain, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem

NAME = "driverlog"


def driverlog(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC Driverlog: a truck on a road ring of 3-4 places, 1-2 drivers who walk paths between them;
    `deliver`: 1-2 packages to carry; `drive`: the truck (and a driver) to bring elsewhere."""
    n = rng.randint(3, 4)
    places = [f"s{i}" for i in range(n)]
    init: set[Atom] = set()
    for i in range(n):
        a, b = places[i], places[(i + 1) % n]
        init |= {Atom("link", (a, b)), Atom("link", (b, a)), Atom("path", (a, b)), Atom("path", (b, a))}
    drivers = [f"driver{i}" for i in range(1, rng.randint(1, 2) + 1)]
    truck_at = rng.choice(places)
    init |= {Atom("at", ("truck1", truck_at)), Atom("empty", ("truck1",))}
    init |= {Atom("at", (d, rng.choice(places))) for d in drivers}
    packages = [f"pkg{i}" for i in range(1, (rng.randint(1, 2) if kind == "deliver" else 0) + 1)]
    goal = []
    for p in packages:
        here, there = rng.sample(places, 2)
        init.add(Atom("at", (p, here)))
        goal.append(Atom("at", (p, there)))
    if kind == "drive":
        goal.append(Atom("at", ("truck1", rng.choice([s for s in places if s != truck_at]))))
        goal.append(Atom("at", (drivers[0], rng.choice(places))))
    objects = {"location": places, "driver": drivers, "truck": ["truck1"], "obj": packages}
    return problem(name, complete_domain(NAME).name, {t: v for t, v in objects.items() if v}, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Driverlog: driving (driver, truck), added by board-truck, required by drive-truck and by
    # disembark-truck, which deletes it; in (obj, truck), as in logistics.
    Configuration(
        name="driverlog-driving", benchmark=NAME, removed=("driving",), seed=1, traces=3, tests=8, max_arity=2,
        max_changes=4, trace_kinds=("drive", "deliver"),
    ),
    Configuration(
        name="driverlog-in", benchmark=NAME, removed=("in",), seed=2, traces=3, tests=8, max_arity=2, max_changes=3,
        trace_kinds=("deliver",),
    ),
    Configuration(
        name="driverlog-driving-in", benchmark=NAME, removed=("driving", "in"), seed=3, traces=4, tests=8,
        max_arity=2, max_changes=7, trace_kinds=("drive", "deliver"),
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="IPC",
    display="Driverlog",
    load=lambda: foreign_domain(NAME),
    generate=driverlog,
    kinds=("deliver", "drive"),
    max_cost=14,
    configurations=CONFIGURATIONS,
)
