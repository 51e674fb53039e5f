"""Miconic, a domain of the foreign suite (public, never used by the paper): `data/ipc/miconic`."""

from __future__ import annotations

import random

from concretize.evaluation.domains.base import BenchmarkDomain, Configuration, foreign_domain, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem

NAME = "miconic"


def miconic(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC Miconic (simple): an elevator over 3-4 floors serves 1-3 passengers; `up` and `down`: all go that way."""
    floors = [f"f{i}" for i in range(rng.randint(3, 4))]
    passengers = [f"p{i}" for i in range(1, rng.randint(1, 3) + 1)]
    init = {Atom("lift-at", (rng.choice(floors),))}
    init |= {Atom("above", (floors[i], floors[j])) for i in range(len(floors)) for j in range(i + 1, len(floors))}
    for p in passengers:
        a, b = sorted(rng.sample(range(len(floors)), 2))
        origin, destin = (a, b) if kind == "up" else (b, a)
        init |= {Atom("origin", (p, floors[origin])), Atom("destin", (p, floors[destin]))}
        init |= {Atom("not-boarded", (p,)), Atom("not-served", (p,))}
    goal = [Atom("served", (p,)) for p in passengers]
    return problem(name, complete_domain(NAME).name, {"floor": floors, "passenger": passengers}, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Miconic: boarded (passenger), added by board, required and deleted by depart.
    Configuration(
        name="miconic-board", benchmark=NAME, removed=("boarded",), seed=1, traces=3, tests=8, max_arity=1,
        max_changes=3, trace_kinds=("up", "down"),
    ),
    Configuration(
        name="miconic-board-up", benchmark=NAME, removed=("boarded",), seed=2, traces=3, tests=10, max_arity=1,
        max_changes=3, trace_kinds=("up",), test_kinds=("down", "up"),
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="IPC",
    display="Miconic",
    load=lambda: foreign_domain(NAME),
    generate=miconic,
    kinds=("up", "down"),
    max_cost=14,
    configurations=CONFIGURATIONS,
)
