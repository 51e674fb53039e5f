"""IPC Rovers (IPC 2002 STRIPS), shipped in `data/ipc` (`$CONCRETIZE_IPC_DIR` points elsewhere): a paper domain."""

from __future__ import annotations

import random
from collections.abc import Sequence

from concretize.evaluation.domains.base import BenchmarkDomain, Configuration, ipc_dir, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem
from concretize.strips.pddl_io import parse_domain

NAME = "rovers"


MODES = ("colour", "high_res", "low_res")


ROVER_KINDS = ("soil", "rock", "image", "image2", "cameras", "mixed")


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
    return problem(name, complete_domain(NAME).name, objects, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Rovers: calibrated (camera, rover), have_image (rover, objective, mode), have_soil_analysis
    # and have_rock_analysis (rover, waypoint).
    Configuration(
        name="rovers-cal", benchmark=NAME, removed=("calibrated",), seed=1, traces=4, tests=8, max_arity=2,
        max_changes=3, trace_kinds=("image2", "cameras", "image", "mixed"),
    ),
    Configuration(
        name="rovers-img", benchmark=NAME, removed=("have_image",), seed=2, traces=4, tests=8, max_arity=3,
        max_changes=2, trace_kinds=("cameras", "image2", "image", "mixed"),
    ),
    Configuration(
        name="rovers-soil", benchmark=NAME, removed=("have_soil_analysis",), seed=3, traces=3, tests=8, max_arity=2,
        max_changes=2, trace_kinds=("soil", "mixed"),
    ),
    Configuration(
        name="rovers-rock", benchmark=NAME, removed=("have_rock_analysis",), seed=4, traces=3, tests=8, max_arity=2,
        max_changes=2, trace_kinds=("rock", "mixed"),
    ),
    Configuration(
        name="rovers-cal-soil", benchmark=NAME, removed=("calibrated", "have_soil_analysis"), seed=1, traces=6,
        tests=8, max_arity=2, max_changes=5, trace_kinds=("image2", "soil", "cameras", "mixed"),
    ),
    Configuration(
        name="rovers-soil-rock", benchmark=NAME, removed=("have_soil_analysis", "have_rock_analysis"), seed=2,
        traces=4, tests=8, max_arity=2, max_changes=4, trace_kinds=("soil", "rock", "mixed"),
    ),
    Configuration(
        name="rovers-cal-rock", benchmark=NAME, removed=("calibrated", "have_rock_analysis"), seed=4, traces=6,
        tests=8, max_arity=2, max_changes=5, trace_kinds=("image2", "rock", "cameras", "mixed"),
    ),
    Configuration(
        name="rovers-cal-soil-rock", benchmark=NAME,
        removed=("calibrated", "have_soil_analysis", "have_rock_analysis"), seed=1, traces=6, tests=8, max_arity=2,
        max_changes=7, trace_kinds=("image2", "soil", "rock", "cameras", "mixed", "mixed"),
    ),
    Configuration(
        name="rovers-img-soil-rock", benchmark=NAME,
        removed=("have_image", "have_soil_analysis", "have_rock_analysis"), seed=2, traces=6, tests=8, max_arity=3,
        max_changes=6, trace_kinds=("cameras", "soil", "rock", "image2", "mixed", "mixed"),
    ),
    Configuration(
        name="rovers-cal-img-soil", benchmark=NAME, removed=("calibrated", "have_image", "have_soil_analysis"),
        seed=3, traces=6, tests=8, max_arity=3, max_changes=7,
        trace_kinds=("image2", "cameras", "soil", "cameras", "image2", "mixed"),
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="IPC",
    display="Rovers",
    load=lambda: parse_domain(ipc_dir() / "rovers" / "domain.pddl"),
    generate=rovers,
    kinds=ROVER_KINDS,
    max_cost=12,
    configurations=CONFIGURATIONS,
)
