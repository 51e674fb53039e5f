"""Rescue, a domain of the foreign suite (public, never used by the paper): `data/foreign/searchandrescue`."""

from __future__ import annotations

import random

from concretize.evaluation.domains.base import HAND, BenchmarkDomain, Configuration, foreign_domain, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem

NAME = "searchandrescue"


DIRECTIONS = {"up": (-1, 0), "down": (1, 0), "left": (0, -1), "right": (0, 1)}


def _connected(cells: list[tuple[int, int]]) -> bool:
    seen, todo = {cells[0]}, [cells[0]]
    while todo:
        r, c = todo.pop()
        for dr, dc in DIRECTIONS.values():
            y = (r + dr, c + dc)
            if y in cells and y not in seen:
                seen.add(y)
                todo.append(y)
    return len(seen) == len(cells)


def searchandrescue(rng: random.Random, name: str, kind: str) -> Problem:
    """PDDLGym Search and rescue (level 1): a robot on a 3x3 or 3x4 grid carries the person to the
    hospital; `open`: no walls, `walls`: one or two walls off the robot's, person's and hospital's cells."""
    rows, cols = rng.choice(((3, 3), (3, 4)))
    cells = [(r, c) for r in range(rows) for c in range(cols)]
    robot, person, hospital = rng.sample(cells, 3)
    walls: list[tuple[int, int]] = []
    if kind == "walls":
        free = [x for x in cells if x not in (robot, person, hospital)]
        walls = rng.sample(free, rng.randint(1, 2))
        if not _connected([x for x in cells if x not in walls]):
            walls = walls[:1] if _connected([x for x in cells if x != walls[0]]) else []
    name_of = {x: f"f{x[0]}-{x[1]}f" for x in cells}
    init = {Atom("robot-at", ("robot0", name_of[robot])), Atom("handsfree", ("robot0",))}
    init |= {Atom("person-at", ("person0", name_of[person])), Atom("hospital-at", ("hospital0", name_of[hospital]))}
    init |= {Atom("clear", (name_of[x],)) for x in cells if x != robot and x not in walls}
    init |= {Atom("wall-at", (f"wall{x[0]}-{x[1]}", name_of[x])) for x in walls}
    for x in cells:
        for d, (dr, dc) in DIRECTIONS.items():
            y = (x[0] + dr, x[1] + dc)
            if y in name_of:
                init.add(Atom("conn", (name_of[x], name_of[y], d)))
    goal = [Atom("person-at", ("person0", name_of[hospital]))]
    objects = {
        "location": sorted(name_of.values()),
        "robot": ["robot0"],
        "person": ["person0"],
        "hospital": ["hospital0"],
        "wall": [f"wall{x[0]}-{x[1]}" for x in walls],
    }
    return problem(name, complete_domain(NAME).name, {t: v for t, v in objects.items() if v}, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Search and rescue (PDDLGym): carrying (robot, person), added by pickup-person, required and
    # deleted by dropoff-person.
    Configuration(
        name="rescue-carry", benchmark=NAME, removed=("carrying",), seed=1, traces=3, tests=8, max_arity=2,
        max_changes=3, trace_kinds=("open", "walls"),
    ),
    Configuration(
        name="rescue-carry-walls", benchmark=NAME, removed=("carrying",), seed=2, traces=3, tests=8, max_arity=2,
        max_changes=3, trace_kinds=("walls",),
    ),
    Configuration(
        name="rescue-carry-hands", benchmark=NAME, removed=("carrying", "handsfree"), seed=3, traces=4, tests=8,
        max_arity=2, max_changes=6, init_facts=1, trace_kinds=("open", "walls"), trace_gaps=(1, 0), waiver=HAND,
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="PDDLGym",
    display="Rescue",
    load=lambda: foreign_domain(NAME, pddlgym=True),
    generate=searchandrescue,
    kinds=("open", "walls"),
    max_cost=14,
    configurations=CONFIGURATIONS,
)
