"""Numbers are read exactly or refused: costs stay exact integers end to end (no float above
2^53), every numeric option refuses nan and inf (which JSON cannot hold), and the plan and
check commands agree on a plan's cost. The corpus (tests/bad_inputs/) has the PDDL cases
that are errors: a cost function given two values, a missing value, a decimal point above 2^53.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from concretize.cli import main
from concretize.errors import SettingError
from concretize.learning.settings import LearnSettings

BAD = Path(__file__).resolve().parent / "bad_inputs"
COSTS = BAD / "ok" / "costs-domain.pddl"
FAR = BAD / "ok" / "costs-problem.pddl"  # one move costs 2^53 + 1
TRACES = BAD / "traces" / "ok"
P1 = str(TRACES / "p1.pddl")


def test_a_cost_above_2_to_the_53_stays_exact(tmp_path, capsys):
    plan = tmp_path / "far.plan"
    assert main(["solve", str(COSTS), str(FAR), "--out", str(plan)]) == 0
    assert "cost 9007199254740995" in capsys.readouterr().out  # 1 + (2^53 + 1) + 1; a float says ...996
    assert plan.read_text().splitlines()[-1] == "; cost = 9007199254740995 (general cost)"
    assert main(["check", str(COSTS), str(FAR), "--plan", str(plan)]) == 0
    last = capsys.readouterr().out.splitlines()[-1]
    assert last == f"{plan}: 3 steps, cost 9007199254740995; GE: valid; strict: valid"


def test_a_401_digit_action_cost_is_an_exact_integer(tmp_path, capsys):
    """The issue's OverflowError: int(float(...)) of a 401-digit cost."""
    huge = "1" + "0" * 400
    domain = tmp_path / "huge.pddl"
    pick = "(increase (total-cost) 1)))\n  (:action drop"
    domain.write_text(COSTS.read_text().replace(pick, pick.replace(" 1)", f" {huge})")))
    assert huge in domain.read_text()
    assert main(["solve", str(domain), str(FAR)]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[-1] == f"; cost = {int(huge) + 9007199254740993 + 1} (general cost)"


@pytest.mark.parametrize(
    "argv",
    [
        ["learn", "--traces", str(TRACES), "--out", "{out}", "--time-limit", "{x}"],
        ["run", "--traces", str(TRACES), "--problem", P1, "--out", "{out}", "--time-limit", "{x}"],
        ["run", "--traces", str(TRACES), "--problem", P1, "--out", "{out}", "--plan-time-limit", "{x}"],
        ["plan", "--candidates", "{cand}", "--problem", P1, "--out", "{out}", "--time-limit", "{x}"],
        ["compile", "--candidates", "{cand}", "--problem", P1, "--out", "{out}", "--threshold", "{x}"],
        ["bench", "--suite", "quick", "--results", "{out}", "--time-limit", "{x}"],
        ["suggest", "--candidates", "{out}", "--problems", P1, "--time-limit", "{x}"],
    ],
    ids=["learn", "run", "run-plan", "plan", "compile", "bench", "suggest"],
)
@pytest.mark.parametrize("x", ["nan", "inf", "-inf", "NaN", "Infinity"])
def test_non_finite_numbers_are_refused_in_every_numeric_option(tmp_path, capsys, argv, x):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exit_info:
        *rest, option, _ = [a.format(out=out, x=x, cand=tmp_path) for a in argv]
        main([*rest, f"{option}={x}"])  # -inf would read as an option otherwise
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert f"must be a finite number, got '{x}'" in err and "Traceback" not in err
    assert not out.exists()


def test_the_float_options_are_all_finite():
    """Every float-typed option of every command is one of those above (a new one must be finite too)."""
    from concretize.cli import build_parser
    from concretize.cli.options import finite_float

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    floats = {
        (name, "/".join(a.option_strings))
        for name, p in sub.choices.items()
        for a in p._actions
        if a.type in (float, finite_float)
    }
    assert all(
        next(a for a in sub.choices[n]._actions if "/".join(a.option_strings) == o).type is finite_float
        for n, o in floats
    )
    assert floats == {("learn", "--time-limit"), ("run", "--time-limit"), ("run", "--plan-time-limit"),
                      ("plan", "--time-limit"), ("compile", "--threshold"), ("bench", "--time-limit"),
                      ("suggest", "--time-limit"), ("plan", "--caution"), ("run", "--caution"),
                      ("suggest", "--caution")}  # fmt: skip


@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_the_api_refuses_non_finite_time_limits(value):
    with pytest.raises(SettingError, match="time_limit must be positive and finite"):
        LearnSettings(time_limit=value).check()


def test_a_manifest_is_written_as_strict_json(tmp_path):
    assert main(["learn", "--traces", str(TRACES), "--out", str(tmp_path / "c"), "--time-limit", "30"]) == 0
    text = (tmp_path / "c" / "manifest.json").read_text()
    json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in the manifest"))


@pytest.mark.parametrize("text", ["", "; nothing but a comment\n"])
def test_check_on_an_empty_plan_says_so(tmp_path, capsys, text):
    """The issue's `strict: step None None fails`."""
    plan = tmp_path / "empty.plan"
    plan.write_text(text)
    code = main(["check", str(BAD / "ok" / "domain.pddl"), str(BAD / "ok" / "problem.pddl"), "--plan", str(plan)])
    assert code == 1
    line = capsys.readouterr().out.splitlines()[-1]
    assert line == f"{plan}: 0 steps, cost 0; GE: goal not reached; strict: no steps, goal not reached"


def test_solve_names_the_problem_whose_cost_value_is_missing(capsys):
    problem = BAD / "problem" / "missing-cost-value.pddl"
    assert main(["solve", str(COSTS), str(problem)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"concretize: error: {problem}: the cost (distance hall kitchen) of action")
