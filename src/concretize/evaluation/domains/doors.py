"""Doors, a domain of the foreign suite (public, never used by the paper): `data/foreign/doors`."""

from __future__ import annotations

import random

from concretize.evaluation.domains.base import BenchmarkDomain, Configuration, foreign_domain, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem

NAME = "doors"


def doors(rng: random.Random, name: str, kind: str) -> Problem:
    """PDDLGym Doors: rooms of 1-2 locations, each locked until its key is picked up; the robot starts
    where the first key lies, and the goal is a location of the last room of a row, each room's key in
    the room before (the last key opens the start room); `long`: 3-4 rooms, `short`: 2."""
    n_rooms = rng.randint(3, 4) if kind == "long" else 2
    rooms = [f"room{i}" for i in range(n_rooms)]
    locs = {r: [f"loc{i}-{k}" for k in range(rng.randint(1, 2))] for i, r in enumerate(rooms)}
    start = rng.choice(locs[rooms[0]])
    init = {Atom("at", (start,))}
    init |= {Atom("locinroom", (loc, r)) for r in rooms for loc in locs[r]}
    keys = [f"key{i}" for i in range(1, n_rooms + 1)]
    for k, key in enumerate(keys):
        opens = rooms[(k + 1) % n_rooms]
        init.add(Atom("keyforroom", (key, opens)))
        where = start if k == 0 else rng.choice(locs[rooms[k]])
        init.add(Atom("keyat", (key, where)))
    goal = [Atom("at", (rng.choice(locs[rooms[-1]]),))]
    objects = {"location": sorted(x for v in locs.values() for x in v), "room": rooms, "key": keys}
    return problem(name, complete_domain(NAME).name, objects, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Doors (PDDLGym): unlocked (room), added by pick, required by moveto.
    Configuration(
        name="doors-unlock", benchmark=NAME, removed=("unlocked",), seed=1, traces=3, tests=8, max_arity=1,
        max_changes=2, trace_kinds=("long", "short"),
    ),
    Configuration(
        name="doors-unlock-short", benchmark=NAME, removed=("unlocked",), seed=2, traces=3, tests=10, max_arity=1,
        max_changes=2, trace_kinds=("short",), test_kinds=("long",),
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="PDDLGym",
    display="Doors",
    load=lambda: foreign_domain(NAME, pddlgym=True),
    generate=doors,
    kinds=("long", "short"),
    max_cost=14,
    configurations=CONFIGURATIONS,
)
