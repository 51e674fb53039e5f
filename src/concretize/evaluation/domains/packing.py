"""Packing, the paper's own domain (Fig. 1), embedded in `data/packing`: a paper domain."""

from __future__ import annotations

import random

from concretize.data import data_path
from concretize.evaluation.domains.base import BenchmarkDomain, Configuration, problem
from concretize.evaluation.generators import complete_domain
from concretize.strips.model import Atom, Problem
from concretize.strips.pddl_io import parse_domain

NAME = "packing"
FRAGILE = "the paper's motivating predicate (Fig. 1): static, true in initial states"


PACKING_KINDS = ("sturdy", "one-fragile", "one-sturdy", "fragile")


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
    return problem(name, complete_domain(NAME).name, objects, init, [Atom("item_packed", (i,)) for i in items])


CONFIGURATIONS: tuple[Configuration, ...] = (
    # Packing: box_open, holding, and the paper"s not_fragile (waived, one start fact per trace;
    # holding with not_fragile is left out: a single two-place predicate explains both and its
    # plans fail). on_top appears only with three removed, with traces of every kind: then the one
    # candidate is a single 8-edit predicate whose optimal costs equal M*"s on every problem tried
    # (benchmarks/identifiability.py), so no optimal trace refutes it; its robust plans may stack an
    # item onto itself or into another open box, which M* forbids.
    Configuration(
        name="packing-box", benchmark=NAME, removed=("box_open",), seed=1, traces=2, tests=10, max_arity=2,
        max_changes=3, trace_kinds=("fragile",),
    ),
    Configuration(
        name="packing-hold", benchmark=NAME, removed=("holding",), seed=2, traces=2, tests=10, max_arity=2,
        max_changes=5,
    ),
    Configuration(
        name="packing-fragile", benchmark=NAME, removed=("not_fragile",), seed=4, traces=3, tests=10, max_arity=2,
        max_changes=1, init_facts=1, trace_kinds=("one-sturdy",), test_kinds=("one-sturdy",), waiver=FRAGILE,
    ),
    Configuration(
        name="packing-box-hold-1", benchmark=NAME, removed=("box_open", "holding"), seed=1, traces=3, tests=10,
        max_arity=2, max_changes=8, trace_kinds=("fragile",),
    ),
    Configuration(
        name="packing-box-hold-2", benchmark=NAME, removed=("box_open", "holding"), seed=2, traces=3, tests=10,
        max_arity=2, max_changes=8, trace_kinds=("fragile",),
    ),
    Configuration(
        name="packing-box-fragile", benchmark=NAME, removed=("box_open", "not_fragile"), seed=2, traces=4, tests=10,
        max_arity=2, max_changes=4, init_facts=1, trace_kinds=("one-sturdy",), test_kinds=("one-sturdy",),
        waiver=FRAGILE,
    ),
    Configuration(
        name="packing-all-1", benchmark=NAME, removed=("box_open", "holding", "on_top"), seed=1, traces=4, tests=10,
        max_arity=2, max_changes=12, trace_kinds=("sturdy", "fragile", "one-sturdy"),
        test_kinds=("fragile", "one-sturdy"),
    ),
    Configuration(
        name="packing-all-2", benchmark=NAME, removed=("box_open", "holding", "on_top"), seed=2, traces=4, tests=10,
        max_arity=2, max_changes=12, trace_kinds=("sturdy", "fragile", "one-sturdy"),
        test_kinds=("fragile", "one-sturdy"),
    ),
    Configuration(
        name="packing-box-hold-fragile", benchmark=NAME, removed=("box_open", "holding", "not_fragile"), seed=3,
        traces=6, tests=10, max_arity=2, max_changes=9, init_facts=1, trace_kinds=("one-sturdy",),
        test_kinds=("one-sturdy",), waiver=FRAGILE,
    ),
)

DOMAIN = BenchmarkDomain(
    name=NAME,
    origin="paper",
    display="Packing",
    load=lambda: parse_domain(data_path("packing", "domain.pddl")),
    generate=packing,
    kinds=PACKING_KINDS,
    max_cost=14,
    configurations=CONFIGURATIONS,
)
