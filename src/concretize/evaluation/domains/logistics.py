"""Logistics, a domain of the foreign suite (public, never used by the paper): `data/ipc/logistics`."""

from __future__ import annotations

import random

from concretize.evaluation.domains.base import BenchmarkDomain, Configuration, foreign_domain, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem

NAME = "logistics"


def logistics(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC Logistics: `truck`: 1-2 packages within one city of 2-3 places; `air`: one package to another city."""
    n_cities = 1 if kind == "truck" else 2
    objects: dict[str, list[str]] = {"city": [], "airport": [], "location": [], "truck": [], "airplane": []}
    objects["package"] = [f"p{i}" for i in range(1, (rng.randint(1, 2) if kind == "truck" else 1) + 1)]
    init: set[Atom] = set()
    places: dict[str, list[str]] = {}
    for c in range(1, n_cities + 1):
        city = f"city{c}"
        objects["city"].append(city)
        airport, others = f"apt{c}", [f"loc{c}-{k}" for k in range(1, rng.randint(1, 2) + 1)]
        objects["airport"].append(airport)
        objects["location"] += others
        places[city] = [airport, *others]
        init |= {Atom("in-city", (p, city)) for p in places[city]}
        objects["truck"].append(f"truck{c}")
        init.add(Atom("at", (f"truck{c}", rng.choice(places[city]))))
    if kind == "air":
        objects["airplane"].append("plane1")
        init.add(Atom("at", ("plane1", rng.choice(objects["airport"]))))
    goal = []
    for p in objects["package"]:
        if kind == "truck":
            here, there = rng.sample(places["city1"], 2)
        else:
            src, dst = rng.sample(objects["city"], 2)
            here, there = rng.choice(places[src]), rng.choice(places[dst])
        init.add(Atom("at", (p, here)))
        goal.append(Atom("at", (p, there)))
    return problem(name, complete_domain(NAME).name, {t: sorted(v) for t, v in objects.items() if v}, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Logistics: in (package, vehicle), added by the loads, required and deleted by the unloads.
    Configuration(
        name="logistics-in", benchmark=NAME, removed=("in",), seed=1, traces=4, tests=8, max_arity=2, max_changes=6,
        trace_kinds=("truck", "air"),
    ),
    Configuration(
        name="logistics-in-truck", benchmark=NAME, removed=("in",), seed=2, traces=3, tests=10, max_arity=2,
        max_changes=6, trace_kinds=("truck",), test_kinds=("air", "truck"),
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="IPC",
    display="Logistics",
    load=lambda: foreign_domain(NAME),
    generate=logistics,
    kinds=("truck", "air"),
    max_cost=14,
    configurations=CONFIGURATIONS,
)
