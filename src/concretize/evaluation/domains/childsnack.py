"""Childsnack, a domain of the foreign suite (public, never used by the paper): `data/ipc/childsnack`."""

from __future__ import annotations

import random

from concretize.evaluation.domains.base import BenchmarkDomain, Configuration, foreign_domain, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem

NAME = "childsnack"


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
    return problem(name, complete_domain(NAME).name, objects, init, goal)


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Childsnack (declares :negative-preconditions): ontray (sandwich, tray), added by put_on_tray,
    # required and deleted by the serves; at_kitchen_sandwich (sandwich), added by the makes, required
    # and deleted by put_on_tray.
    Configuration(
        name="childsnack-tray", benchmark=NAME, removed=("ontray",), seed=1, traces=3, tests=8, max_arity=2,
        max_changes=5, trace_kinds=("plain", "gluten"),
    ),
    Configuration(
        name="childsnack-kitchen", benchmark=NAME, removed=("at_kitchen_sandwich",), seed=2, traces=3, tests=8,
        max_arity=1, max_changes=4, trace_kinds=("plain", "gluten"),
    ),
    Configuration(
        name="childsnack-tray-kitchen", benchmark=NAME, removed=("ontray", "at_kitchen_sandwich"), seed=3, traces=4,
        tests=8, max_arity=2, max_changes=9, trace_kinds=("plain", "gluten"),
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="IPC",
    display="Childsnack",
    load=lambda: foreign_domain(NAME),
    generate=childsnack,
    kinds=("plain", "gluten"),
    max_cost=14,
    configurations=CONFIGURATIONS,
)
