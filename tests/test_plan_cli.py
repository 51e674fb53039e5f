"""`concretize plan`, `run` and `evaluate`, the Python API, the demo's robust part, and bad inputs."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import concretize.api
from concretize.cli import main
from concretize.data import data_path
from concretize.demos.packing_demo import run_demo
from concretize.learning.candidates import CandidateSet, read_candidates, write_candidates
from concretize.strips.pddl_io import parse_domain
from concretize.strips.plans import read_plan

DOMAIN = str(data_path("packing", "domain.pddl"))
DEMO = str(data_path("packing", "demo.pddl"))


@pytest.fixture(scope="module")
def setup(tmp_path_factory) -> dict[str, Path]:
    """Traces of the two teaching problems, the learned candidates, the projected demo problem."""
    d = tmp_path_factory.mktemp("pipeline")
    teaching = [str(data_path("packing", f"{n}.pddl")) for n in ("paper", "train2")]
    assert main(["traces", "--domain", DOMAIN, "--remove", "not_fragile", *teaching, "--out", str(d / "traces")]) == 0
    assert main(["learn", "--traces", str(d / "traces"), "--init-facts", "1", "--out", str(d / "cand")]) == 0
    assert main(["remove", "--predicates", "not_fragile", DOMAIN, DEMO, "--out", str(d / "projected")]) == 0
    return {"dir": d, "traces": d / "traces", "cand": d / "cand", "problem": d / "projected" / "demo.pddl"}


def test_plan_writes_the_plan_and_a_report(setup, capsys):
    plan = setup["dir"] / "robust.plan"
    code = main(["plan", "--candidates", str(setup["cand"]), "--problem", str(setup["problem"]), "--out", str(plan)])
    out = capsys.readouterr().out
    assert code == 0
    assert "robust plan: 11 steps, cost 11, success probability 0.4029 over the worlds (optimal)" in out
    assert "default plan (optimal in M~): 7 steps, cost 7, success probability 0.0000" in out
    cs = read_candidates(setup["cand"])
    steps = read_plan(plan, cs.incomplete, concretize.api.read_projected_problem(setup["problem"], cs))
    report = json.loads((setup["dir"] / "robust.plan.json").read_text())
    assert report["plan"] == list(steps.lines()) and report["cost"] == 11
    assert report["probability"] == pytest.approx(141 / 350) and report["upper_bound"] == report["probability"]
    assert report["complete"] and report["worlds"]["count"] == 64 and report["worlds"]["exact"]
    # Each candidate, then its safe completion (its one context: no item stacked on itself).
    assert [m["worlds"] for m in report["worlds"]["models"]] == [4, 4, 4, 4, 10, 10, 7, 7, 7, 7]
    failing = report["failing_worlds"]
    assert len(failing) == 40 and sum(w["probability"] for w in failing) == pytest.approx(1 - 141 / 350)
    first = failing[0]
    assert first["model"] == "candidate_01.pddl" and first["mu"] == []
    assert first["goal_false"] == ["(item_packed vase)"]
    assert first["skipped"][0] == {"step": 6, "action": "(stack glass book box1)", "unmet": ["(pred_1 glass)"]}


def test_plan_powerset_sampled_reports_an_interval(setup):
    plan = setup["dir"] / "sampled.plan"
    args = ["plan", "--candidates", str(setup["cand"]), "--problem", str(setup["problem"]), "--out", str(plan)]
    assert main([*args, "--init-completions", "powerset", "--max-worlds", "100", "--samples", "300"]) == 0
    report = json.loads((setup["dir"] / "sampled.plan.json").read_text())
    assert report["worlds"]["population"] == 2 * 656 and not report["worlds"]["exact"]  # candidates, safe completions
    low, high = report["estimate"]["ci95"]
    assert low < report["estimate"]["estimate"] < high and report["estimate"]["samples"] == 300


def test_time_limit_gives_a_partial_result(setup, capsys):
    plan = setup["dir"] / "partial.plan"
    args = ["plan", "--candidates", str(setup["cand"]), "--problem", str(setup["problem"]), "--out", str(plan)]
    assert main([*args, "--time-limit", "1e-9", "--report", str(setup["dir"] / "partial.json")]) == 3
    assert "not proven optimal" in capsys.readouterr().out
    report = json.loads((setup["dir"] / "partial.json").read_text())
    assert not report["complete"] and report["stop_reason"].startswith("time limit")
    assert report["probability"] <= 141 / 350 <= report["upper_bound"]


def test_run_learns_and_plans(setup, capsys):
    plan = setup["dir"] / "run.plan"
    code = main(
        [
            *("run", "--traces", str(setup["traces"]), "--init-facts", "1", "--problem", str(setup["problem"])),
            *("--out", str(plan), "--candidates-out", str(setup["dir"] / "run-cand")),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "learned 5 candidate model(s) from 2 trace(s)" in out
    assert plan.read_text() == (setup["dir"] / "robust.plan").read_text()
    assert len(read_candidates(setup["dir"] / "run-cand").candidates) == 5


def test_evaluate_judges_plans_in_the_true_model(setup, capsys):
    robust = setup["dir"] / "robust.plan"
    assert main(["evaluate", "--true-domain", DOMAIN, "--problem", DEMO, "--plan", str(robust), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["success_ge"] and not result["success_strict"]
    assert (result["cost"], result["optimal_cost"]) == (11, 8)
    assert result["failed_step"] == 7 and result["unmet"] == ["(holding glass)"]

    default = setup["dir"] / "default.plan"
    assert main(["solve", str(setup["cand"] / "incomplete.pddl"), str(setup["problem"]), "--out", str(default)]) == 0
    capsys.readouterr()
    assert main(["evaluate", "--true-domain", DOMAIN, "--problem", DEMO, "--plan", str(default)]) == 1
    out = capsys.readouterr().out
    assert "generous execution: goal NOT reached" in out
    # Which fragile item the default plan stacks on is a planner tie; that it does is not.
    assert re.search(r"step \d+ \(stack \w+ (vase|glass) box\d\) fails, unmet \(not_fragile (vase|glass)\)", out)
    assert "optimal cost 8: no cost increase, the plan does not reach the goal" in out  # not -1


def test_evaluate_on_an_empty_plan_reports_no_cost_increase(setup, tmp_path, capsys):
    empty = tmp_path / "empty.plan"
    empty.write_text("; no steps\n")
    argv = ["evaluate", "--true-domain", DOMAIN, "--problem", DEMO, "--plan", str(empty)]
    assert main(argv) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[1:] == [
        "  generous execution: goal NOT reached",
        "  strict execution: no steps, goal NOT reached",
        "  optimal cost 8: no cost increase, the plan does not reach the goal",
    ]
    assert main([*argv, "--json"]) == 1
    result = json.loads(capsys.readouterr().out)
    assert (result["cost"], result["optimal_cost"], result["cost_increase"]) == (0, 8, None)


@pytest.mark.slow
def test_api_robust_plan(setup, tmp_path):
    result = concretize.api.robust_plan(setup["cand"], setup["problem"], out=tmp_path / "api.plan")
    assert result.complete and result.cost == 11 and result.probability == pytest.approx(141 / 350)
    assert result.default is not None and result.default.probability == 0
    assert json.loads((tmp_path / "api.plan.json").read_text())["cost"] == 11
    paper = concretize.api.robust_plan(setup["cand"], setup["problem"], init_completions="powerset", caution=0)
    assert paper.probability == pytest.approx(0.8) and paper.default.probability == pytest.approx(0.25)
    # With the safe completions, whose start states hold at most one pred_1 atom (an invariant of the traces).
    powerset = concretize.api.robust_plan(setup["cand"], setup["problem"], init_completions="powerset")
    assert powerset.probability == pytest.approx(421 / 700) and powerset.default.probability == pytest.approx(1 / 8)


def test_demo_compares_the_default_and_the_robust_plan():
    lines: list[str] = []
    assert run_demo(out=lines.append) == 0
    table = lines[lines.index(next(x for x in lines if x.startswith("Robust planning"))) :]
    assert "default plan (optimal in M~)" in table[2] and "robust plan" in table[2]
    rows = {line.split("  ")[1]: line.split() for line in table if line.startswith("  ") and "  " in line[2:]}
    assert rows["cost"][-2:] == ["7", "11"]
    assert rows["P(success), worlds"][-2:] == ["0.00", "0.40"]
    assert next(x for x in table if "in M* (GE)" in x).split("NOT reached")[1].strip() == "goal reached"


def _empty_candidates(directory: Path) -> Path:
    write_candidates(directory, CandidateSet(parse_domain(DOMAIN).without_predicates(frozenset({"not_fragile"})), []))
    return directory


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("empty", "the candidate set is empty"),
        ("unknown-object", "unknown object 'cup'"),
        ("unsolvable", "the problem is unsolvable"),
        ("not-projected", "undeclared predicate 'not_fragile'"),
    ],
)
def test_bad_inputs_exit_2_with_a_clear_message(setup, tmp_path, capsys, case, message):
    cand, problem = setup["cand"], tmp_path / "p.pddl"
    text = Path(setup["problem"]).read_text()
    if case == "empty":
        cand = _empty_candidates(tmp_path / "empty")
        problem = setup["problem"]
    elif case == "unknown-object":
        problem.write_text(text.replace("(on_shelf book)", "(on_shelf cup)"))
    elif case == "unsolvable":  # no box can be opened in any world: every box is missing
        problem.write_text(text.replace("box1 box2 - box", "").replace("(box_empty box1) (box_empty box2)", ""))
    else:
        problem = Path(DEMO)
    for command in ("plan", "compile"):
        extra = ["--threshold", "0.5"] if command == "compile" else []
        out = tmp_path / command
        code = main([command, "--candidates", str(cand), "--problem", str(problem), "--out", str(out), *extra])
        err = capsys.readouterr().err
        if case == "unsolvable" and command == "compile":
            assert code == 0  # compiling an unsolvable problem is fine: its goal probability is 0
            continue
        assert code == 2, err
        assert message in err and err.startswith("concretize: error:")
