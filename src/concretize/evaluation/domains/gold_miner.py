"""Gold-miner (IPC 2008 learning track) in the paper's "slightly modified version": a paper domain.

The IPC domain plus an action `deposit-gold` that drops the held gold in a cell, and the goal is
the gold deposited in a given cell. In the IPC original `holds-gold` is the goal and is required
by no action, so it could not be one of the removed predicates.
"""

from __future__ import annotations

import random
from dataclasses import replace

from concretize.evaluation.domains.base import BenchmarkDomain, Configuration, ipc_dir, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Domain, Operator, PredicateDef, Problem, TypedName
from concretize.strips.pddl_io import domain_to_pddl, parse_domain, parse_domain_text

NAME = "gold-miner"


GOLD_KINDS = ("bomb", "laser", "open", "deposit2", "free")


def _gold_miner_deposit(ipc: Domain) -> Domain:
    """IPC Gold-miner plus `(deposit-gold ?x)`: holding the gold at ?x, leave it there."""
    x = TypedName("?x", ("loc",))
    deposit = Operator(
        "deposit-gold",
        (x,),
        pre=(Atom("robot-at", ("?x",)), Atom("holds-gold")),
        add=(Atom("arm-empty"), Atom("gold-deposited", ("?x",))),
        delete=(Atom("holds-gold"),),
    )
    extended = replace(
        ipc,
        name="gold-miner-deposit",
        predicates=(*ipc.predicates, PredicateDef("gold-deposited", (x,))),
        operators=(*ipc.operators, deposit),
    )
    return parse_domain_text(domain_to_pddl(extended), "gold-miner-deposit")  # canonical order, validated


def _cell(rc: tuple[int, int]) -> str:
    return f"f{rc[0]}-{rc[1]}f"


def _path(rng: random.Random, cells: list[tuple[int, int]], a: tuple[int, int], b: tuple[int, int]) -> list:
    """A random shortest path from `a` to `b` through `cells` (4-neighbourhood), both included."""
    parent = {a: a}
    layer = [a]
    while b not in parent:
        nxt = []
        for r, c in layer:
            steps = [(r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)]
            rng.shuffle(steps)
            for x in steps:
                if x in cells and x not in parent:
                    parent[x] = (r, c)
                    nxt.append(x)
        layer = nxt
    path = [b]
    while path[-1] != a:
        path.append(parent[path[-1]])
    return path[::-1]


def _distance(a: tuple[int, int], b: tuple[int, int]) -> int:
    return abs(a[0] - b[0]) + abs(a[1] - b[1])


def gold_miner(rng: random.Random, name: str, kind: str) -> Problem:
    """Gold-miner (with deposit) on a 3x3 or 3x4 grid; rocks placed by `kind` (see GOLD_KINDS).

    Except in `free`, the gold lies under soft rock (as in IPC), so a bomb is needed for
    it; a clear path leads from the robot to the laser, and the laser can clear every
    other cell, so the problem is solvable. `laser`: hard rock walls the gold in and the laser is at least
    3 steps away; `bomb`: soft rock only, the bomb next to the robot and the laser far;
    `open`: no rock but on the gold; `deposit2`: as `open`, the gold to be left in two
    cells (it is picked twice: IPC's gold, like its bombs, does not run out); `free`: as
    `deposit2` with no rock at all, so that neither bomb nor laser is needed.
    """
    rows, cols = rng.choice(((3, 3), (3, 4)))
    cells = [(r, c) for r in range(rows) for c in range(cols)]
    start = rng.choice(cells)
    gold = rng.choice([x for x in cells if _distance(x, start) >= 2])
    others = [x for x in cells if x != gold]
    far = [x for x in others if _distance(x, start) >= 3] or others
    laser = rng.choice(far if kind in ("laser", "bomb") else others)
    if kind == "bomb":
        bomb = rng.choice([x for x in others if _distance(x, start) <= 1])
    else:
        bomb = laser if rng.random() < 0.3 else rng.choice(others)
    deposits = rng.sample(others, 2 if kind in ("deposit2", "free") else 1)
    clear = {start, laser, bomb, *_path(rng, others, start, laser)}
    init = {Atom("arm-empty"), Atom("robot-at", (_cell(start),)), Atom("gold-at", (_cell(gold),))}
    init |= {Atom("laser-at", (_cell(laser),)), Atom("bomb-at", (_cell(bomb),))}
    init |= {Atom("connected", (_cell(x), _cell(y))) for x in cells for y in cells if _distance(x, y) == 1}
    for x in cells:
        if x == gold and kind != "free":
            rock = "soft"
        elif x in clear or kind in ("open", "deposit2", "free"):
            rock = None
        elif kind == "laser" and _distance(x, gold) == 1:
            rock = "hard"
        else:
            rock = "soft" if rng.random() < 0.3 else None
        init.add(Atom(f"{rock}-rock-at" if rock else "clear", (_cell(x),)))
    objects = {"loc": [_cell(x) for x in cells]}
    goal = [Atom("gold-deposited", (_cell(d),)) for d in sorted(deposits)]
    return problem(name, complete_domain(NAME).name, objects, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Gold-miner with deposit: holds-laser, holds-bomb, holds-gold (all 0-ary). A "bomb" trace
    # of gap 0 shows the laser unused. With all three removed, the first trace is a tool-free
    # one, so that OS's first iteration has a single predicate to explain.
    Configuration(
        name="miner-laser", benchmark=NAME, removed=("holds-laser",), seed=5, traces=4, tests=10, max_arity=1,
        max_changes=4, trace_kinds=("laser", "bomb"), test_kinds=("laser", "bomb"), trace_gaps=(1, 0),
    ),
    Configuration(
        name="miner-bomb", benchmark=NAME, removed=("holds-bomb",), seed=2, traces=2, tests=10, max_arity=1,
        max_changes=3, trace_kinds=("bomb",), trace_gaps=(2,),
    ),
    Configuration(
        name="miner-gold", benchmark=NAME, removed=("holds-gold",), seed=3, traces=2, tests=10, max_arity=1,
        max_changes=3, trace_kinds=("deposit2", "open"),
    ),
    Configuration(
        name="miner-laser-bomb", benchmark=NAME, removed=("holds-laser", "holds-bomb"), seed=1, traces=4, tests=10,
        max_arity=1, max_changes=7, trace_kinds=("laser", "bomb"), test_kinds=("laser", "bomb"), trace_gaps=(1, 2),
    ),
    Configuration(
        name="miner-laser-gold", benchmark=NAME, removed=("holds-laser", "holds-gold"), seed=3, traces=4, tests=10,
        max_arity=1, max_changes=7, trace_kinds=("laser", "deposit2", "laser", "open"),
    ),
    Configuration(
        name="miner-bomb-gold", benchmark=NAME, removed=("holds-bomb", "holds-gold"), seed=2, traces=4, tests=10,
        max_arity=1, max_changes=6, trace_kinds=("bomb", "deposit2", "bomb", "open"), trace_gaps=(2, 1),
    ),
    Configuration(
        name="miner-all-1", benchmark=NAME, removed=("holds-gold", "holds-bomb", "holds-laser"), seed=1, traces=6,
        tests=10, max_arity=1, max_changes=10, trace_kinds=("free", "bomb", "laser", "deposit2", "bomb", "laser"),
        trace_gaps=(1, 2, 1),
    ),
    Configuration(
        name="miner-all-2", benchmark=NAME, removed=("holds-gold", "holds-bomb", "holds-laser"), seed=2, traces=6,
        tests=10, max_arity=1, max_changes=10, trace_kinds=("free", "bomb", "laser", "deposit2", "bomb", "laser"),
        trace_gaps=(1, 2, 1),
    ),
    Configuration(
        name="miner-all-3", benchmark=NAME, removed=("holds-gold", "holds-bomb", "holds-laser"), seed=3, traces=6,
        tests=10, max_arity=1, max_changes=10, trace_kinds=("free", "bomb", "laser", "deposit2", "bomb", "laser"),
        trace_gaps=(1, 2, 1),
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="IPC",
    display="Miner",
    load=lambda: _gold_miner_deposit(parse_domain(ipc_dir() / "gold-miner" / "domain.pddl")),
    generate=gold_miner,
    kinds=GOLD_KINDS,
    max_cost=18,
    configurations=CONFIGURATIONS,
)
