"""Blocks, a domain of the foreign suite (public, never used by the paper): `data/ipc/blocksworld`."""

from __future__ import annotations

import random

from concretize.evaluation.domains.base import HAND, BenchmarkDomain, Configuration, foreign_domain, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem

NAME = "blocksworld"


def _towers(rng: random.Random, blocks: list[str], most: int) -> list[list[str]]:
    """The blocks shuffled into towers (bottom first), the first at most `most` blocks high."""
    order = rng.sample(blocks, len(blocks))
    towers: list[list[str]] = []
    while order:
        height = rng.randint(1, min(most, len(order)))
        towers.append(order[:height])
        order = order[height:]
    return towers


def blocksworld(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC Blocks (4 operators), 3-4 blocks: `tower`: build one tower of 3; `restack`: towers to other towers."""
    blocks = [f"b{i}" for i in range(1, rng.randint(3, 4) + 1)]
    while True:
        start = _towers(rng, blocks, 2 if kind == "tower" else 3)
        goal_towers = [rng.sample(blocks, 3)] if kind == "tower" else _towers(rng, blocks, 3)
        goal = sorted(Atom("on", (t[k + 1], t[k])) for t in goal_towers for k in range(len(t) - 1))
        init = {Atom("handempty")}
        for t in start:
            init |= {Atom("ontable", (t[0],)), Atom("clear", (t[-1],))}
            init |= {Atom("on", (t[k + 1], t[k])) for k in range(len(t) - 1)}
        if goal and not set(goal) <= init:
            return problem(name, complete_domain(NAME).name, {"block": blocks}, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Blocks: holding (added by pick-up and unstack, required and deleted by put-down and stack).
    Configuration(
        name="blocks-hold", benchmark=NAME, removed=("holding",), seed=1, traces=4, tests=8, max_arity=1,
        max_changes=6, trace_kinds=("tower", "restack"),
    ),
    Configuration(
        name="blocks-hold-tower", benchmark=NAME, removed=("holding",), seed=2, traces=3, tests=8, max_arity=1,
        max_changes=6, trace_kinds=("tower",),
    ),
    Configuration(
        name="blocks-hold-hand", benchmark=NAME, removed=("holding", "handempty"), seed=3, traces=4, tests=8,
        max_arity=1, max_changes=12, init_facts=1, trace_kinds=("restack", "tower"), waiver=HAND,
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="IPC",
    display="Blocks",
    load=lambda: foreign_domain(NAME),
    generate=blocksworld,
    kinds=("tower", "restack"),
    max_cost=14,
    configurations=CONFIGURATIONS,
)
