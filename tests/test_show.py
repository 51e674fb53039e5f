"""`concretize show` and `concretize demo --visual`: frames, sizes, red violations, clear errors."""

from __future__ import annotations

from pathlib import Path

import pytest
from PIL import Image

from concretize.cli import main
from concretize.data import data_path
from concretize.demos.robot_packing import REMOVED, complete_domain, embedded_problem, incomplete_domain
from concretize.demos.visual import BAND_H, FRAME_H, FRAME_W, storyboard
from concretize.strips.plans import parse_plan_text
from concretize.traces.projection import project_problem

DOMAIN = str(data_path("robot_packing", "domain.pddl"))
SCENARIO = str(data_path("robot_packing", "scenario.pddl"))
DEFAULT = "(open_box box1)\n(horizontal_grasp cup)\n(drop cup box1)\n(horizontal_grasp tin)\n(drop_on tin cup box1)\n"
ROBUST = "(open_box box1)\n(horizontal_grasp tin)\n(drop tin box1)\n(vertical_grasp cup)\n(place_on cup tin box1)\n"


def _plan_file(tmp_path: Path, text: str) -> str:
    path = tmp_path / "plan.txt"
    path.write_text(text)
    return str(path)


def _show(tmp_path: Path, plan: str, out: Path, domain: str = DOMAIN, problem: str = SCENARIO) -> int:
    return main(
        ["show", "--domain", domain, "--problem", problem, "--plan", _plan_file(tmp_path, plan), "--out", str(out)]
    )


def _is_red(pixel) -> bool:
    r, g, b = pixel[:3]
    return r > 150 and g < 90 and b < 90


def test_show_writes_one_frame_per_action_plus_the_start(tmp_path, capsys):
    out = tmp_path / "pics" / "robust.png"
    assert _show(tmp_path, ROBUST, out) == 0
    printed = capsys.readouterr().out
    assert f"wrote {out}" in printed and f"wrote {out.with_suffix('.gif')}" in printed
    with Image.open(out) as png:
        assert png.size == (6 * FRAME_W, 2 * BAND_H + FRAME_H)
    with Image.open(out.with_suffix(".gif")) as gif:
        assert gif.n_frames == 6
        assert gif.size == (FRAME_W, FRAME_H)


def test_violated_constraint_is_drawn_red(tmp_path):
    out = tmp_path / "default.png"
    assert _show(tmp_path, DEFAULT, out) == 0
    with Image.open(out) as png:
        rgb = png.convert("RGB")
        y = 2 * BAND_H + FRAME_H // 2
        border = [rgb.getpixel((k * FRAME_W + 3, y)) for k in range(6)]
    # frames: start, open_box, grasp cup (fine); drop cup (fragile), then the plan is stuck
    assert [_is_red(p) for p in border] == [False, False, False, True, True, True]


def test_storyboard_reports_unmet_preconditions_and_the_stacks():
    domain, problem = complete_domain(), embedded_problem("scenario")
    bad = storyboard(domain, problem, parse_plan_text(DEFAULT, domain, problem))
    assert [f.unmet for f in bad.frames][3] == ["(not_fragile cup)"]
    assert bad.frames[3].held == "cup" and not bad.reaches_goal and bad.violations == 3
    good = storyboard(domain, problem, parse_plan_text(ROBUST, domain, problem))
    assert good.frames[-1].stacks == {"box1": ["tin", "cup"]}
    assert good.frames[4].from_top is True and good.frames[2].from_top is False
    assert good.frames[-1].goal is True and good.violations == 0
    assert good.frames[0].fragile == {"cup": True, "tin": False}


def test_the_robots_model_does_not_know_which_item_is_fragile():
    domain = incomplete_domain()
    problem = project_problem(embedded_problem("scenario"), REMOVED)
    board = storyboard(domain, problem, parse_plan_text(DEFAULT, domain, problem))
    assert board.frames[0].fragile == {"cup": None, "tin": None}
    assert board.reaches_goal and board.violations == 0  # in M~ the default plan is fine


def test_bad_plan_file_is_a_clear_error(tmp_path, capsys):
    plan = _plan_file(tmp_path, "(open_box box1)\n(horizontal_grasp teapot)\n")
    code = main(["show", "--domain", DOMAIN, "--problem", SCENARIO, "--plan", plan, "--out", str(tmp_path / "x.png")])
    err = capsys.readouterr().err
    assert code == 2
    assert f"{plan}:2: unknown object 'teapot'" in err and "Traceback" not in err
    plan = _plan_file(tmp_path, "(juggle cup)\n")
    assert main(["show", "--domain", DOMAIN, "--problem", SCENARIO, "--plan", plan, "--out", str(tmp_path / "x")]) == 2
    assert "unknown action 'juggle'" in capsys.readouterr().err
    assert not list(tmp_path.glob("x*"))


def test_show_refuses_domains_without_items_and_boxes(tmp_path, capsys):
    coffee = Path(__file__).parent / "domains"
    assert _show(tmp_path, "", tmp_path / "x.png", str(coffee / "coffee.pddl"), str(coffee / "coffee-1.pddl")) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"concretize: error: {coffee / 'coffee.pddl'}: ") and "needs the types item and box" in err


def test_show_refuses_very_long_plans_at_once(tmp_path, capsys):
    """The issue's case: 3000 steps ran past 60 s; more than MAX_STEPS are refused before anything is drawn."""
    from concretize.demos.visual import MAX_STEPS

    plan = _plan_file(tmp_path, "(open_box box1)\n" * 3000)
    code = main(["show", "--domain", DOMAIN, "--problem", SCENARIO, "--plan", plan, "--out", str(tmp_path / "x.png")])
    err = capsys.readouterr().err
    assert code == 2
    assert err == (
        f"concretize: error: {plan}: the plan has 3000 steps; `show` draws plans of at most {MAX_STEPS} steps "
        "(one frame each); `concretize check` executes longer ones\n"
    )
    assert not list(tmp_path.glob("x*"))


def test_show_draws_the_simple_packing_domain_too(tmp_path):
    """Fig. 1's domain: one kind of grasp, no containers; frames still one per step."""
    plan = "(open_box box1)\n(grasp book)\n(place book box1)\n"
    out = tmp_path / "fig1.png"
    packing = [str(data_path("packing", f)) for f in ("domain.pddl", "demo.pddl")]
    assert _show(tmp_path, plan, out, *packing) == 0
    with Image.open(out.with_suffix(".gif")) as gif:
        assert gif.n_frames == 4


@pytest.mark.slow
def test_demo_visual_draws_both_plans_one_above_the_other(tmp_path, capsys):
    assert main(["demo", "--visual", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    png, gif = tmp_path / "robot_packing.png", tmp_path / "robot_packing.gif"
    assert f"wrote {png}" in printed and f"wrote {gif}" in printed
    assert "violates (not_fragile cup)" in printed
    rows = 2 if "Robust plan" in printed else 1
    with Image.open(png) as im:
        assert im.size == (6 * FRAME_W, 2 * BAND_H + rows * (BAND_H + FRAME_H))
    with Image.open(gif) as im:
        assert im.n_frames == 6 and im.size == (FRAME_W, rows * FRAME_H)
