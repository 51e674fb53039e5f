"""Satellite, a domain of the foreign suite (public, never used by the paper): `data/ipc/satellite`."""

from __future__ import annotations

import random

from concretize.evaluation.domains.base import BenchmarkDomain, Configuration, foreign_domain, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem

NAME = "satellite"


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
    return problem(name, complete_domain(NAME).name, objects, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Satellite: calibrated (instrument), added by calibrate, required by take_image, deleted by switch_on;
    # power_on (instrument), added by switch_on, required by calibrate and take_image, deleted by switch_off.
    Configuration(
        name="satellite-cal", benchmark=NAME, removed=("calibrated",), seed=1, traces=3, tests=8, max_arity=1,
        max_changes=3, trace_kinds=("one", "two"),
    ),
    Configuration(
        name="satellite-power", benchmark=NAME, removed=("power_on",), seed=2, traces=3, tests=8, max_arity=1,
        max_changes=5, trace_kinds=("two", "one"),
    ),
    Configuration(
        name="satellite-cal-power", benchmark=NAME, removed=("calibrated", "power_on"), seed=3, traces=4, tests=8,
        max_arity=1, max_changes=8, trace_kinds=("two", "one"),
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="IPC",
    display="Satellite",
    load=lambda: foreign_domain(NAME),
    generate=satellite,
    kinds=("one", "two"),
    max_cost=14,
    configurations=CONFIGURATIONS,
)
