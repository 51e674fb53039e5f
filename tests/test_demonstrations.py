"""Teacher demonstrations: the embedded ones are optimal in M*, and `traces --plans` keeps given plans."""

from __future__ import annotations

import re

import pytest

from concretize.cli import main
from concretize.data import data_path, demonstrations
from concretize.planning.backends import BuiltinPlanner, FastDownwardPlanner, Instance
from concretize.planning.execution import execute, plan_cost
from concretize.planning.grounding import ground
from concretize.strips.pddl_io import parse_domain
from concretize.traces.teacher import demonstrated_traces, load_trace_dir

EMBEDDED = [
    ("packing", "paper"),
    ("packing", "train2"),
    ("robot_packing", "train1"),
    ("robot_packing", "train2"),
    ("robot_packing", "train3"),
    ("robot_packing", "train4"),
]


@pytest.fixture(scope="module")
def fd():
    planner = FastDownwardPlanner()
    yield planner
    planner.close()


def test_every_embedded_plan_is_listed():
    """A demonstration added to the package data is checked here too."""
    folders = ("packing", "robot_packing")
    assert sorted((f, p.stem) for f in folders for p in data_path(f).glob("*.plan")) == sorted(EMBEDDED)


@pytest.mark.parametrize(("folder", "name"), EMBEDDED, ids=[f"{f}/{n}" for f, n in EMBEDDED])
def test_embedded_demonstration_is_optimal_in_the_complete_model(folder, name, fd):
    """Strictly executable in M*, reaching the goal, at the cost both planners find optimal and
    the file's `; cost = N` line states (the paper's assumption 1: the teacher is optimal)."""
    complete = parse_domain(data_path(folder, "domain.pddl"))
    [(_, problem, plan)] = demonstrations(folder, [name], complete)
    task = ground(complete, problem)
    steps = [task.action(op, args) for op, args in plan.steps]
    assert execute(task, steps).strictly_valid
    cost = plan_cost(steps)
    stated = re.search(r"^; cost = (\d+)", data_path(folder, f"{name}.plan").read_text(), re.MULTILINE)
    assert stated and int(stated.group(1)) == cost
    for planner in (BuiltinPlanner(), fd):
        assert planner.solve(Instance(complete, problem)).answer().cost == cost, planner.name
        assert planner.solve(Instance(complete, problem), bound=cost).answer() is None, planner.name


def test_traces_with_plans_writes_the_given_plans(tmp_path, capsys):
    """`traces --plans DIR` takes DIR/NAME.plan as the teacher's plan: the trace directory holds
    the embedded demonstrations, as `demo --visual` learns from them."""
    d = data_path("robot_packing")
    names = ("train1", "train2", "train3", "train4")
    argv = ["traces", "--domain", str(d / "domain.pddl"), "--remove", "not_fragile", "--plans", str(d)]
    assert main([*argv, *(str(d / f"{n}.pddl") for n in names), "--out", str(tmp_path)]) == 0
    printed = [line for line in capsys.readouterr().out.splitlines() if not line.startswith("    dropped ")]
    assert printed[:4] == [
        "train1: 3 steps, cost 5 (given, optimal in M*)",
        "train2: 5 steps, cost 7 (given, optimal in M*)",
        "train3: 8 steps, cost 12 (given, optimal in M*)",
        "train4: 7 steps, cost 10 (given, optimal in M*)",
    ]
    incomplete, traces = load_trace_dir(tmp_path)
    complete = parse_domain(d / "domain.pddl")
    expected_domain, expected = demonstrated_traces(
        complete, frozenset({"not_fragile"}), demonstrations("robot_packing", names, complete), BuiltinPlanner()
    )
    assert incomplete == expected_domain
    assert [(t.name, t.problem, t.plan, t.cost) for t in traces] == [
        (t.name, t.problem, t.plan, t.cost) for t in expected
    ]


def test_traces_without_plans_solves_the_problems(tmp_path, capsys):
    d = data_path("packing")
    argv = ["traces", "--domain", str(d / "domain.pddl"), "--remove", "not_fragile", str(d / "paper.pddl")]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().out.splitlines()[0] == "paper: 8 steps, cost 8 (solved in M*)"
