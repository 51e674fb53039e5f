"""Spanner, a domain of the foreign suite (public, never used by the paper): `data/ipc/spanner`."""

from __future__ import annotations

import random

from concretize.evaluation.domains.base import BenchmarkDomain, Configuration, foreign_domain, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem

NAME = "spanner"


def spanner(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC 2023 Spanner: a man walks a one-way corridor of 3-4 places to the gate, picking spanners
    (each tightens one nut) on the way; `one`: one loose nut, `two`: two."""
    n = rng.randint(3, 4)
    places = ["shed", *(f"loc{i}" for i in range(1, n - 1)), "gate"]
    nuts = [f"nut{i}" for i in range(1, (1 if kind == "one" else 2) + 1)]
    spanners = [f"spanner{i}" for i in range(1, len(nuts) + rng.randint(0, 1) + 1)]
    init = {Atom("link", (places[i], places[i + 1])) for i in range(n - 1)}
    init.add(Atom("at", ("bob", "shed")))
    init |= {Atom("at", (s, rng.choice(places[:-1]))) for s in spanners} | {Atom("usable", (s,)) for s in spanners}
    init |= {Atom("at", (x, "gate")) for x in nuts} | {Atom("loose", (x,)) for x in nuts}
    goal = [Atom("tightened", (x,)) for x in nuts]
    objects = {"location": places, "man": ["bob"], "nut": nuts, "spanner": spanners}
    return problem(name, complete_domain(NAME).name, objects, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Spanner: carrying (man, spanner), added by pickup_spanner, required by tighten_nut, never deleted.
    Configuration(
        name="spanner-carry", benchmark=NAME, removed=("carrying",), seed=1, traces=3, tests=8, max_arity=2,
        max_changes=2, trace_kinds=("one", "two"),
    ),
    Configuration(
        name="spanner-carry-one", benchmark=NAME, removed=("carrying",), seed=2, traces=3, tests=10, max_arity=2,
        max_changes=2, trace_kinds=("one",), test_kinds=("two",),
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="IPC",
    display="Spanner",
    load=lambda: foreign_domain(NAME),
    generate=spanner,
    kinds=("one", "two"),
    max_cost=14,
    configurations=CONFIGURATIONS,
)
