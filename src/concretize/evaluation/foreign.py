"""The foreign suite's domains: public PDDL domains the paper never used, and their problem generators.

Each domain file is copied byte for byte into `concretize/data/foreign/<benchmark>/domain.pddl`
(provenance and licence per file in `data/foreign/SOURCES.md`): ten IPC domains and two
robot-style domains of PDDLGym. PDDLGym writes its actions as predicates too (the
`; (:actions ...)` line lists them) and requires them in the preconditions: they stand for
the agent's choice, not for facts of the world, so `domain` drops them when it reads the file.

Every generator is seeded and deterministic like those of `generators`: small problems of a
few kinds, solvable in M* by construction, with optimal plans of 2-14 steps. The
generators are registered in `generators.GENERATORS`; the configurations are
`configs.FOREIGN`, the suite `foreign` of `suites`.
"""

from __future__ import annotations

import random
import re
from collections.abc import Callable
from dataclasses import replace
from functools import cache

from concretize.data import data_path
from concretize.strips.model import Atom, Domain, Problem, TypedName
from concretize.strips.pddl_io import domain_to_pddl, parse_domain, parse_domain_text

PDDLGYM = ("doors", "searchandrescue")


@cache
def domain(benchmark: str) -> Domain:
    """The complete model M* of a foreign benchmark (PDDLGym's action literals dropped)."""
    path = data_path("foreign", benchmark, "domain.pddl")
    parsed = parse_domain(path)
    if benchmark not in PDDLGYM:
        return parsed
    listed = re.search(r";\s*\(:actions([^)]*)\)", path.read_text())
    literals = set(listed.group(1).split()) if listed else set()
    operators = tuple(
        replace(op, pre=tuple(a for a in op.pre if a.predicate not in literals)) for op in parsed.operators
    )
    stripped = replace(
        parsed, predicates=tuple(p for p in parsed.predicates if p.name not in literals), operators=operators
    )
    return parse_domain_text(domain_to_pddl(stripped), f"{path} (action literals dropped)")


def _problem(benchmark: str, name: str, objects: dict[str, list[str]], init: set[Atom], goal: list[Atom]) -> Problem:
    """A problem with its objects sorted by name (as the PDDL reader keeps them)."""
    typed = sorted((TypedName(o, (t,)) for t, names in objects.items() for o in names), key=lambda o: o.name)
    return Problem(name, domain(benchmark).name, tuple(typed), frozenset(init), tuple(goal))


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
            return _problem("blocksworld", name, {"block": blocks}, init, goal)


def gripper(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC Gripper (untyped): 1-3 balls in 2-3 rooms to other rooms; `one`: one gripper, `two`: left and right."""
    rooms = [f"room{i}" for i in range(1, rng.randint(2, 3) + 1)]
    balls = [f"ball{i}" for i in range(1, rng.randint(1, 3 if kind == "one" else 2) + 1)]
    grippers = ["left"] if kind == "one" else ["left", "right"]
    init = {Atom("at-robby", (rng.choice(rooms),))}
    init |= {Atom("room", (r,)) for r in rooms} | {Atom("ball", (b,)) for b in balls}
    init |= {Atom("gripper", (g,)) for g in grippers} | {Atom("free", (g,)) for g in grippers}
    goal = []
    for b in balls:
        here, there = rng.sample(rooms, 2)
        init.add(Atom("at", (b, here)))
        goal.append(Atom("at", (b, there)))
    return _problem("gripper", name, {"object": rooms + balls + grippers}, init, goal)


def ferry(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC 2023 Ferry: 1-3 cars on 2-4 banks, each to another bank; `one`: a single car."""
    locations = [f"l{i}" for i in range(1, rng.randint(2, 4) + 1)]
    cars = [f"c{i}" for i in range(1, (1 if kind == "one" else rng.randint(2, 3)) + 1)]
    init = {Atom("at-ferry", (rng.choice(locations),)), Atom("empty-ferry")}
    goal = []
    for c in cars:
        here, there = rng.sample(locations, 2)
        init.add(Atom("at", (c, here)))
        goal.append(Atom("at", (c, there)))
    return _problem("ferry", name, {"location": locations, "car": cars}, init, goal)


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
    return _problem("logistics", name, {t: sorted(v) for t, v in objects.items() if v}, init, goal)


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
    return _problem("miconic", name, {"floor": floors, "passenger": passengers}, init, goal)


def driverlog(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC Driverlog: a truck on a road ring of 3-4 places, 1-2 drivers who walk paths between them;
    `deliver`: 1-2 packages to carry; `drive`: the truck (and a driver) to bring elsewhere."""
    n = rng.randint(3, 4)
    places = [f"s{i}" for i in range(n)]
    init: set[Atom] = set()
    for i in range(n):
        a, b = places[i], places[(i + 1) % n]
        init |= {Atom("link", (a, b)), Atom("link", (b, a)), Atom("path", (a, b)), Atom("path", (b, a))}
    drivers = [f"driver{i}" for i in range(1, rng.randint(1, 2) + 1)]
    truck_at = rng.choice(places)
    init |= {Atom("at", ("truck1", truck_at)), Atom("empty", ("truck1",))}
    init |= {Atom("at", (d, rng.choice(places))) for d in drivers}
    packages = [f"pkg{i}" for i in range(1, (rng.randint(1, 2) if kind == "deliver" else 0) + 1)]
    goal = []
    for p in packages:
        here, there = rng.sample(places, 2)
        init.add(Atom("at", (p, here)))
        goal.append(Atom("at", (p, there)))
    if kind == "drive":
        goal.append(Atom("at", ("truck1", rng.choice([s for s in places if s != truck_at]))))
        goal.append(Atom("at", (drivers[0], rng.choice(places))))
    objects = {"location": places, "driver": drivers, "truck": ["truck1"], "obj": packages}
    return _problem("driverlog", name, {t: v for t, v in objects.items() if v}, init, goal)


def satellite(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC Satellite: one satellite with 1-2 instruments, 3-4 directions, 1-2 images to take;
    `one`: one instrument; `two`: two instruments sharing the power, each the only one with its mode."""
    directions = [f"d{i}" for i in range(rng.randint(3, 4))]
    instruments = ["inst1"] if kind == "one" else ["inst1", "inst2"]
    modes = ["m1", "m2"] if kind == "two" else ["m1", "m2"][: rng.randint(1, 2)]
    init = {Atom("pointing", ("sat1", rng.choice(directions))), Atom("power_avail", ("sat1",))}
    for k, i in enumerate(instruments):
        init |= {Atom("on_board", (i, "sat1")), Atom("calibration_target", (i, rng.choice(directions)))}
        init |= {Atom("supports", (i, m)) for m in (modes if kind == "one" else [modes[k]])}
    if kind == "two":
        goal = sorted(Atom("have_image", (rng.choice(directions), m)) for m in modes)
    else:
        count = rng.randint(1, 2)
        goal = sorted({Atom("have_image", (rng.choice(directions), rng.choice(modes))) for _ in range(count)})
    objects = {"satellite": ["sat1"], "instrument": instruments, "mode": modes, "direction": directions}
    return _problem("satellite", name, objects, init, goal)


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
    return _problem("spanner", name, objects, init, goal)


def childsnack(rng: random.Random, name: str, kind: str) -> Problem:
    """IPC 2023 Childsnack: 1-2 children waiting at tables, one tray in the kitchen, a sandwich each
    to make; `gluten`: the first child is allergic (gluten-free bread and content exist for them)."""
    children = [f"child{i}" for i in range(1, rng.randint(1, 2) + 1)]
    tables = [f"table{i}" for i in range(1, rng.randint(1, 2) + 1)]
    n_sandwiches = len(children) + rng.randint(0, 1)
    breads = [f"bread{i}" for i in range(1, len(children) + 1)]
    contents = [f"content{i}" for i in range(1, len(children) + 1)]
    sandwiches = [f"sandw{i}" for i in range(1, n_sandwiches + 1)]
    init = {Atom("at", ("tray1", "kitchen"))}
    init |= {Atom("at_kitchen_bread", (b,)) for b in breads} | {Atom("at_kitchen_content", (c,)) for c in contents}
    init |= {Atom("notexist", (s,)) for s in sandwiches}
    for k, c in enumerate(children):
        allergic = kind == "gluten" and k == 0
        init.add(Atom("allergic_gluten" if allergic else "not_allergic_gluten", (c,)))
        init.add(Atom("waiting", (c, rng.choice(tables))))
    if kind == "gluten":
        init |= {Atom("no_gluten_bread", (breads[0],)), Atom("no_gluten_content", (contents[0],))}
    goal = [Atom("served", (c,)) for c in children]
    objects = {
        "child": children,
        "bread-portion": breads,
        "content-portion": contents,
        "sandwich": sandwiches,
        "tray": ["tray1"],
        "place": tables,
    }
    return _problem("childsnack", name, objects, init, goal)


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
    return _problem("doors", name, objects, init, goal)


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
    return _problem("grid", name, {"object": places + shapes + list(keys)}, init, goal)


DIRECTIONS = {"up": (-1, 0), "down": (1, 0), "left": (0, -1), "right": (0, 1)}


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
    return _problem("searchandrescue", name, {t: v for t, v in objects.items() if v}, init, goal)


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


GENERATORS: dict[str, tuple[Callable[[random.Random, str, str], Problem], tuple[str, ...]]] = {
    "blocksworld": (blocksworld, ("tower", "restack")),
    "gripper": (gripper, ("one", "two")),
    "ferry": (ferry, ("one", "many")),
    "logistics": (logistics, ("truck", "air")),
    "miconic": (miconic, ("up", "down")),
    "driverlog": (driverlog, ("deliver", "drive")),
    "satellite": (satellite, ("one", "two")),
    "spanner": (spanner, ("one", "two")),
    "childsnack": (childsnack, ("plain", "gluten")),
    "grid": (grid, ("door", "deliver")),
    "doors": (doors, ("long", "short")),
    "searchandrescue": (searchandrescue, ("open", "walls")),
}
BENCHMARKS = tuple(GENERATORS)
DISPLAY_NAMES = {  # as the report names them
    "blocksworld": "Blocks",
    "gripper": "Gripper",
    "ferry": "Ferry",
    "logistics": "Logistics",
    "miconic": "Miconic",
    "driverlog": "Driverlog",
    "satellite": "Satellite",
    "spanner": "Spanner",
    "childsnack": "Childsnack",
    "grid": "Grid",
    "doors": "Doors",
    "searchandrescue": "Rescue",
}
