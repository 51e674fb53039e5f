"""Seeded, deterministic problem generators for the benchmark domains (paper IV).

Rovers and Gold-miner are the IPC domains shipped in the package (`concretize/data/ipc`,
provenance in its SOURCES.md; `$CONCRETIZE_IPC_DIR` points elsewhere); packing is the
paper's domain, also embedded.
Gold-miner is used in the paper's "slightly modified version": the IPC domain plus
an action `deposit-gold` that drops the held gold in a cell, and the goal is the
gold deposited in a given cell. In the IPC original `holds-gold` is the goal and is
required by no action, so it could not be one of the removed predicates.

Every generator builds problems that are solvable in the complete model by
construction (and the tests check it with the planner): small (1-2 rovers and 3-5
waypoints; 3x3 and 3x4 grids; 2-4 items in 2-4 boxes), of several kinds, so that the
optimal plans take well under a second. The same (benchmark, seed, count, kinds)
always gives the same problems: all randomness comes from one `random.Random(seed)`.
The foreign suite's domains and generators (`foreign`) are registered here too.
"""

from __future__ import annotations

import os
import random
from collections.abc import Callable, Sequence
from dataclasses import replace
from functools import cache
from itertools import cycle
from pathlib import Path

from concretize.data import data_path
from concretize.evaluation import foreign
from concretize.strips.model import Atom, Domain, Operator, PredicateDef, Problem, TypedName
from concretize.strips.pddl_io import domain_to_pddl, parse_domain, parse_domain_text

BENCHMARKS = ("rovers", "gold-miner", "packing")
IPC_ENV = "CONCRETIZE_IPC_DIR"

MODES = ("colour", "high_res", "low_res")
ROVER_KINDS = ("soil", "rock", "image", "image2", "cameras", "mixed")
GOLD_KINDS = ("bomb", "laser", "open", "deposit2", "free")
PACKING_KINDS = ("sturdy", "one-fragile", "one-sturdy", "fragile")


def ipc_dir() -> Path:
    """The directory of the IPC domains: `$CONCRETIZE_IPC_DIR` if set, else the package's own copies."""
    if os.environ.get(IPC_ENV):
        return Path(os.environ[IPC_ENV])
    return data_path("ipc")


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


@cache
def complete_domain(benchmark: str) -> Domain:
    """The complete model M* of a benchmark."""
    if benchmark == "rovers":
        return parse_domain(ipc_dir() / "rovers" / "domain.pddl")
    if benchmark == "gold-miner":
        return _gold_miner_deposit(parse_domain(ipc_dir() / "gold-miner" / "domain.pddl"))
    if benchmark == "packing":
        return parse_domain(data_path("packing", "domain.pddl"))
    if benchmark in foreign.GENERATORS:
        return foreign.domain(benchmark)
    raise ValueError(f"unknown benchmark '{benchmark}' (choose one of: {', '.join(BENCHMARKS + foreign.BENCHMARKS)})")


def _problem(name: str, domain: str, objects: dict[str, list[str]], init: set[Atom], goal: list[Atom]) -> Problem:
    """A problem with its objects sorted by name (as the PDDL reader keeps them)."""
    typed = sorted((TypedName(o, (t,)) for t, names in objects.items() for o in names), key=lambda o: o.name)
    return Problem(name, domain, tuple(typed), frozenset(init), tuple(goal))


def _spanning_edges(rng: random.Random, nodes: Sequence[int], edges: set[tuple[int, int]]) -> set[tuple[int, int]]:
    """A random spanning tree of the connected graph (`nodes`, `edges`), as undirected edges."""
    seen = {rng.choice(list(nodes))}
    tree: set[tuple[int, int]] = set()
    while len(seen) < len(nodes):
        frontier = sorted(e for e in edges if (e[0] in seen) != (e[1] in seen))
        a, b = rng.choice(frontier)
        tree.add((a, b))
        seen |= {a, b}
    return tree


def _both_ways(pred: str, prefix: tuple[str, ...], edges: set[tuple[int, int]], names: list[str]) -> set[Atom]:
    return {Atom(pred, (*prefix, names[a], names[b])) for x, y in edges for a, b in ((x, y), (y, x))}


def rovers(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC Rovers: 1-2 rovers on 3-5 waypoints, 1-2 cameras; goals of `kind` (see ROVER_KINDS).

    `soil`, `rock`: 1-2 samples to communicate; `image`: one image; `image2`: two images
    in two modes of one camera (it must be calibrated twice); `cameras`: two images, each
    in the only mode of one of two cameras; `mixed`: a soil, a rock and an image goal.
    Every rover can reach every waypoint, so every goal is reachable.
    """
    n_way = rng.randint(3, 5)
    ways = [f"waypoint{i}" for i in range(n_way)]
    rover_names = [f"rover{i}" for i in range(rng.randint(1, 2))]
    complete = {(a, b) for a in range(n_way) for b in range(a + 1, n_way)}
    visible = _spanning_edges(rng, range(n_way), complete)
    visible |= set(rng.sample(sorted(complete - visible), rng.randint(0, len(complete - visible))))
    lander = rng.randrange(n_way)
    init = {Atom("at_lander", ("general", ways[lander])), Atom("channel_free", ("general",))}
    init |= _both_ways("visible", (), visible, ways)
    needs = {"soil": {"soil"}, "rock": {"rock"}}.get(kind, {"soil", "rock"} if kind == "mixed" else set())
    equipped: dict[str, list[str]] = {e: [] for e in ("soil", "rock", "imaging")}
    for r in rover_names:
        for e in equipped:
            if rng.random() < 0.6:
                equipped[e].append(r)
    for e in sorted(needs | {"imaging"}):
        if not equipped[e]:
            equipped[e].append(rng.choice(rover_names))
    for r in rover_names:
        tree = _spanning_edges(rng, range(n_way), visible)
        traverse = tree | {e for e in sorted(visible - tree) if rng.random() < 0.5}
        init |= _both_ways("can_traverse", (r,), traverse, ways)
        store = f"{r}store"
        init |= {
            Atom("at", (r, rng.choice(ways))),
            Atom("available", (r,)),
            Atom("store_of", (store, r)),
            Atom("empty", (store,)),
        }
    for e, rs in equipped.items():
        init |= {Atom(f"equipped_for_{e}" if e == "imaging" else f"equipped_for_{e}_analysis", (r,)) for r in rs}
    objectives = [f"objective{i}" for i in range(rng.randint(1, 2))]
    if kind == "cameras":  # two cameras, each the only one with its mode
        modes = rng.sample(MODES, 2)
        supports = {"camera0": [modes[0]], "camera1": [modes[1]]}
    else:
        low = 2 if kind == "image2" else 1
        supports = {
            f"camera{i}": sorted(rng.sample(MODES, rng.randint(low, 3))) for i in range(rng.randint(1, 3 - low))
        }
    cameras = sorted(supports)
    for c in cameras:
        init |= {
            Atom("on_board", (c, rng.choice(equipped["imaging"]))),
            Atom("calibration_target", (c, rng.choice(objectives))),
        }
        init |= {Atom("supports", (c, m)) for m in supports[c]}
    for o in objectives:
        init |= {Atom("visible_from", (o, w)) for w in rng.sample(ways, rng.randint(1, 2))}
    soil = rng.sample(ways, rng.randint(1, n_way))
    rock = rng.sample(ways, rng.randint(1, n_way))
    init |= {Atom("at_soil_sample", (w,)) for w in soil} | {Atom("at_rock_sample", (w,)) for w in rock}
    goal: list[Atom] = []
    samples = 1 if kind == "mixed" else rng.randint(1, 2)
    if kind in ("soil", "mixed"):
        goal += [Atom("communicated_soil_data", (w,)) for w in sorted(rng.sample(soil, min(len(soil), samples)))]
    if kind in ("rock", "mixed"):
        goal += [Atom("communicated_rock_data", (w,)) for w in sorted(rng.sample(rock, min(len(rock), samples)))]
    if kind in ("image", "mixed"):
        c = rng.choice(cameras)
        goal.append(Atom("communicated_image_data", (rng.choice(objectives), rng.choice(supports[c]))))
    if kind == "image2":
        m1, m2 = rng.sample(supports[cameras[0]], 2)
        goal += [Atom("communicated_image_data", (rng.choice(objectives), m)) for m in sorted((m1, m2))]
    if kind == "cameras":
        goal += [Atom("communicated_image_data", (rng.choice(objectives), supports[c][0])) for c in cameras]
    objects = {
        "lander": ["general"],
        "mode": list(MODES),
        "rover": rover_names,
        "store": [f"{r}store" for r in rover_names],
        "waypoint": ways,
        "camera": cameras,
        "objective": objectives,
    }
    return _problem(name, complete_domain("rovers").name, objects, init, goal)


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
    return _problem(name, complete_domain("gold-miner").name, objects, init, goal)


def packing(rng: random.Random, name: str, kind: str) -> Problem:
    """Packing: 2-4 items into 2-4 boxes; how many are fragile is set by `kind` (see PACKING_KINDS).

    A box holds a stack whose items below the top are all sturdy (`not_fragile`), so a
    problem is solvable iff there are no more fragile items than boxes. `one-sturdy`
    needs exactly one stack, onto its sturdy item; `fragile` has a fragile item per box.
    """
    n_boxes = rng.randint(2, 4)
    if kind == "sturdy":
        n_items, n_fragile = rng.randint(2, 4), 0
    elif kind == "one-fragile":
        n_items, n_fragile = rng.randint(2, 4), 1
    elif kind == "one-sturdy":
        n_items = rng.randint(3, min(4, n_boxes + 1))
        n_fragile = n_items - 1
    else:
        n_items = rng.randint(n_boxes, 4)
        n_fragile = n_boxes
    items = [f"i{k}" for k in range(1, n_items + 1)]
    boxes = [f"b{k}" for k in range(1, n_boxes + 1)]
    fragile = set(rng.sample(items, n_fragile))
    init = {Atom("handempty")} | {Atom("box_empty", (b,)) for b in boxes}
    init |= {Atom("on_shelf", (i,)) for i in items} | {Atom("not_fragile", (i,)) for i in items if i not in fragile}
    objects = {"item": items, "box": boxes}
    return _problem(name, complete_domain("packing").name, objects, init, [Atom("item_packed", (i,)) for i in items])


GENERATORS: dict[str, tuple[Callable[[random.Random, str, str], Problem], tuple[str, ...]]] = {
    "rovers": (rovers, ROVER_KINDS),
    "gold-miner": (gold_miner, GOLD_KINDS),
    "packing": (packing, PACKING_KINDS),
    **foreign.GENERATORS,  # the foreign suite's domains
}


def kinds(benchmark: str) -> tuple[str, ...]:
    """The kinds of problem the benchmark's generator makes."""
    return GENERATORS[benchmark][1]


def problem_stream(benchmark: str, seed: int | str, kind_order: Sequence[str] | None = None, prefix: str = "p"):
    """An endless stream of (kind, problem) named `{prefix}{k}`, cycling through `kind_order`."""
    make, all_kinds = GENERATORS[benchmark]
    for k in kind_order or all_kinds:
        if k not in all_kinds:
            raise ValueError(f"unknown {benchmark} problem kind '{k}' (choose from: {', '.join(all_kinds)})")
    rng = random.Random(seed)
    for number, kind in enumerate(cycle(kind_order or all_kinds), start=1):
        yield kind, make(rng, f"{prefix}{number:02d}", kind)


def generate(benchmark: str, seed: int, count: int, kind_order: Sequence[str] | None = None) -> list[Problem]:
    """`count` problems of the benchmark, deterministic in `seed`, cycling through the kinds."""
    stream = problem_stream(benchmark, seed, kind_order)
    return [next(stream)[1] for _ in range(count)]
