"""Grid, a domain of the foreign suite (public, never used by the paper): `data/ipc/grid`."""

from __future__ import annotations

import random

from concretize.evaluation.domains.base import BenchmarkDomain, Configuration, foreign_domain, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem

NAME = "grid"


def grid(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC Grid (untyped): a corridor of 4-5 places, one of them locked; the key of its shape lies on the
    robot's side, a key of another shape too. `door`: the robot to a place behind the lock; `deliver`:
    the lock's key to another place (behind the lock or not)."""
    n = rng.randint(4, 5)
    places = [f"node{i}" for i in range(n)]
    door = rng.randint(2, n - 2)
    shapes = rng.sample(["circle", "square", "triangle"], 2)
    init = {Atom("arm-empty"), Atom("at-robot", (places[rng.randrange(door)],))}
    init |= {Atom("place", (p,)) for p in places} | {Atom("shape", (s,)) for s in shapes}
    init |= {Atom("conn", (places[i], places[j])) for i in range(n) for j in (i - 1, i + 1) if 0 <= j < n}
    init |= {Atom("open", (p,)) for i, p in enumerate(places) if i != door}
    init |= {Atom("locked", (places[door],)), Atom("lock-shape", (places[door], shapes[0]))}
    keys = {"key0": shapes[0], "key1": shapes[1]}
    where = {k: rng.randrange(door) for k in keys}
    for k, shape in keys.items():
        init |= {Atom("key", (k,)), Atom("key-shape", (k, shape)), Atom("at", (k, places[where[k]]))}
    if kind == "door":
        goal = [Atom("at-robot", (places[rng.randint(door, n - 1)],))]
    else:
        goal = [Atom("at", ("key0", places[rng.choice([i for i in range(n) if i != where["key0"]])]))]
    return problem(name, complete_domain(NAME).name, {"object": places + shapes + list(keys)}, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Grid (IPC 1998, a key held and a door unlocked): holding (key), added by pickup and
    # pickup-and-loose, required by unlock and putdown, deleted by putdown and pickup-and-loose.
    Configuration(
        name="grid-hold", benchmark=NAME, removed=("holding",), seed=1, traces=3, tests=8, max_arity=1, max_changes=7,
        trace_kinds=("door", "deliver"),
    ),
    Configuration(
        name="grid-hold-door", benchmark=NAME, removed=("holding",), seed=2, traces=3, tests=8, max_arity=1,
        max_changes=7, trace_kinds=("door",), test_kinds=("deliver", "door"),
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="IPC",
    display="Grid",
    load=lambda: foreign_domain(NAME),
    generate=grid,
    kinds=("door", "deliver"),
    max_cost=14,
    configurations=CONFIGURATIONS,
)
