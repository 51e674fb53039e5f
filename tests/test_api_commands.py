"""Every library command goes through the Python API (api.evaluate, api.compile_pff, api.solve, api.check,
api.remove, api.make_traces, api.compare): the command's output is the API's result, written or printed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from concretize import api
from concretize.cli import main
from concretize.data import data_path
from concretize.errors import InputError
from concretize.planning.backends import optimal_plan
from concretize.planning.outcome import BudgetStop, Status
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


def test_solve_finds_what_concretize_solve_prints(tmp_path, capsys):
    domain, problem = data_path("ipc", "blocksworld", "domain.pddl"), data_path("ipc", "blocksworld", "p01.pddl")
    assert main(["solve", str(domain), str(problem), "--planner", "builtin"]) == 0
    printed = capsys.readouterr().out
    solved = api.solve(domain, problem, out=tmp_path / "p01.plan")
    found = solved.outcome.answer()
    assert solved.text == printed and f"; cost = {found.cost} (unit cost)" in printed
    assert solved.file == tmp_path / "p01.plan" and solved.file.read_text() == printed
    assert len(found.steps) == found.cost  # unit costs: the optimum the CLI printed
    none = api.solve(domain, problem, bound=found.cost)  # nothing cheaper than the optimum
    assert none.outcome.status is Status.NONE and none.text is None and none.file is None


def test_check_returns_what_concretize_check_prints(capsys):
    domain, paper, plan = (data_path("packing", n) for n in ("domain.pddl", "paper.pddl", "paper.plan"))
    assert main(["check", str(domain), str(paper), "--plan", str(plan)]) == 0
    printed = capsys.readouterr().out.splitlines()
    seen = []
    checked = api.check(domain, paper, plan, progress=seen.append)
    assert [c.problem is None for c in seen] == [True, False]  # after the domain, after the problem
    ev = checked.evaluation
    assert ev.success_ge and ev.success_strict and len(checked.plan) > 0
    assert printed[-1] == f"{plan}: {len(checked.plan)} steps, cost {ev.cost}; GE: valid; strict: valid"
    assert api.check(domain).problem is None and api.check(domain, paper).evaluation is None
    with pytest.raises(InputError, match="--plan needs --problem"):
        api.check(domain, plan=plan)


def test_remove_writes_what_concretize_remove_writes(packing, tmp_path):
    domain, demo = data_path("packing", "domain.pddl"), data_path("packing", "demo.pddl")
    done = api.remove(domain, "not_fragile", [demo], out=tmp_path / "m")
    assert done.directory == tmp_path / "m" and done.removed == {"not_fragile"} and list(done.problems) == ["demo.pddl"]
    for name in ("domain.pddl", "demo.pddl"):
        assert (tmp_path / "m" / name).read_text() == (packing / "projected" / name).read_text()
    written = parse_domain(tmp_path / "m" / "domain.pddl")
    assert not written.has_predicate("not_fragile") and parse_domain(domain).has_predicate("not_fragile")
    in_memory = api.remove(parse_domain(domain), {"not_fragile"})  # nothing written without out
    assert in_memory.directory is None and in_memory.domain == written
    with pytest.raises(InputError, match="not_a_predicate"):
        api.remove(domain, "not_a_predicate", out=tmp_path / "bad")
    assert not (tmp_path / "bad").exists()


def test_make_traces_writes_what_concretize_traces_writes(packing, tmp_path):
    domain = data_path("packing", "domain.pddl")
    problems = [data_path("packing", f"{n}.pddl") for n in ("paper", "train2")]
    made = api.make_traces(domain, "not_fragile", problems, out=tmp_path / "t")
    assert made.directory == tmp_path / "t" and not made.given and made.stop_reason is None
    assert [t.name for t in made.traces] == ["paper", "train2"]
    for name in ("domain.pddl", "paper.pddl", "paper.plan", "train2.pddl", "train2.plan"):
        assert (tmp_path / "t" / name).read_text() == (packing / "t" / name).read_text()
    given = api.make_traces(domain, {"not_fragile"}, problems, plans=data_path("packing", "paper.plan").parent)
    assert given.given and given.directory is None and [t.cost for t in given.traces] == [t.cost for t in made.traces]
    assert not made.incomplete.has_predicate("not_fragile")


def test_compare_returns_what_concretize_compare_prints(packing, capsys):
    domain = data_path("packing", "domain.pddl")
    code = main(["compare", "--true-domain", str(domain), "--candidates", str(packing / "cand"), "--json"])
    printed = json.loads(capsys.readouterr().out)
    done = api.compare(domain, packing / "cand")
    assert done.counts == printed["counts"] and done.missing == printed["missing_predicates"] == ["not_fragile"]
    assert [c.to_json() for c in done.comparisons] == [
        {k: v for k, v in c.items() if k not in ("file", "weight")} for c in printed["candidates"]
    ]
    assert code == (0 if done.counts["equal"] else 1)
