"""The trace pools of benchmarks/scaling.py: every case has its traces (or the reason it has none), and each
trace directory a case builds is one `concretize learn` reads (plans that M~ runs, at the cost they state)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from concretize.traces.teacher import load_trace_dir

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import scaling


@pytest.mark.parametrize("case", scaling.CASES)
def test_every_case_has_its_traces_or_says_why_not(case, tmp_path):
    why = scaling.missing(case)
    if why is not None:
        assert why.startswith("no optimal plan from Fast Downward")
        return
    steps = scaling.trace_dir(case, tmp_path)
    _, traces = load_trace_dir(tmp_path, None)
    assert sorted(len(t.plan) for t in traces) == sorted(steps)
    if case.startswith("goals-"):
        assert steps == [{3: 9, 4: 12, 5: 15, 6: 19, 7: 22}[int(case.split("-")[1])]]
    if case.startswith(("traces-", "btraces-")):
        assert len(steps) == int(case.split("-")[1]) and set(steps) <= set(scaling.GENERATED_STEPS)


def test_the_builtin_teachers_traces_are_the_same_problems_at_the_same_costs():
    fd, builtin = scaling.POOLS / "rovers", scaling.POOLS / "rovers-builtin"
    for name in scaling.pool_of("btraces-8")[1]:
        assert (fd / f"{name}.pddl").read_text() == (builtin / f"{name}.pddl").read_text()
        cost_lines = [(pool / f"{name}.plan").read_text().splitlines()[-1] for pool in (fd, builtin)]
        assert cost_lines[0] == cost_lines[1] and cost_lines[0].startswith("; cost = ")
