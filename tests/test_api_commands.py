"""`evaluate` and `compile` go through the Python API (api.evaluate, api.compile_pff): the command's output is
the API's result, written or printed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from concretize import api
from concretize.cli import main
from concretize.data import data_path
from concretize.planning.backends import optimal_plan
from concretize.planning.outcome import BudgetStop
from concretize.strips.pddl_io import parse_domain, parse_problem
from concretize.traces.projection import project_domain, project_problem

from helpers import packing_cli_dir


@pytest.fixture(scope="module")
def packing(tmp_path_factory) -> Path:
    """Packing traces without not_fragile, their candidates, the projected demo problem, and the plan optimal in M~."""
    d = packing_cli_dir(tmp_path_factory.mktemp("packing"))
    domain, demo = str(data_path("packing", "domain.pddl")), str(data_path("packing", "demo.pddl"))
    complete = parse_domain(domain)
    incomplete = project_domain(complete, frozenset({"not_fragile"}))
    projected = project_problem(parse_problem(demo, complete), frozenset({"not_fragile"}))
    found = optimal_plan(incomplete, projected)
    (d / "default.plan").write_text("".join(f"({op} {' '.join(args)})\n" for op, args in found.steps))
    return d


def test_evaluate_prints_what_api_evaluate_returns(packing, capsys):
    domain, demo = data_path("packing", "domain.pddl"), data_path("packing", "demo.pddl")
    argv = ["evaluate", "--true-domain", str(domain), "--problem", str(demo), "--plan", str(packing / "default.plan")]
    assert main([*argv, "--json", "--planner", "builtin"]) == 1  # the default plan fails in M* (the paper's story)
    printed = json.loads(capsys.readouterr().out)
    plan, judged = api.evaluate(domain, demo, packing / "default.plan")
    assert printed == judged.to_json() and not judged.success_ge and len(plan) > 0
    assert api.evaluate(domain, demo, packing / "default.plan", planner=None)[1].optimal_cost is None


def test_compile_writes_what_api_compile_pff_writes(packing, tmp_path, capsys):
    problem = packing / "projected" / "demo.pddl"
    argv = ["compile", "--candidates", str(packing / "cand"), "--problem", str(problem), "--threshold", "0.5",
            "--plan", str(packing / "default.plan"), "--out", str(tmp_path / "cli")]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    header = f"; Written by `concretize compile` from {packing / 'cand'} and {problem} (Probabilistic-FF input)."
    done = api.compile_pff(packing / "cand", problem, tmp_path / "api", 0.5, plan=packing / "default.plan",
                           header=header)  # fmt: skip
    for name in ("domain.pddl", "problem.pddl"):
        assert (tmp_path / "api" / name).read_text() == (tmp_path / "cli" / name).read_text()
    assert done.domain_file == tmp_path / "api" / "domain.pddl"
    assert f"P(goal) = {done.p_compiled:.6f} in the compiled problem" in out
    assert f"{done.p_worlds:.6f} over the worlds" in out
    assert done.p_compiled == pytest.approx(done.p_worlds)  # Theorem 5
    with pytest.raises(BudgetStop, match="time limit"):
        api.compile_pff(packing / "cand", problem, tmp_path / "stopped", 0.5, time_limit=1e-9)
    assert not (tmp_path / "stopped" / "domain.pddl").exists()
