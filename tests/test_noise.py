"""Imperfect teachers (docs/search.md, "Imperfect teachers"): what noise.py names before any search,
and the relaxed model test (--slack, --unjustified, --drop-traces) on hand-made cases."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from concretize.api import learn
from concretize.cli import main
from concretize.errors import SettingError
from concretize.evaluation.configs import configuration, instances
from concretize.learning.candidates import read_candidates, write_candidates
from concretize.learning.diagnosis import why_no_candidate
from concretize.learning.modeltest import variants
from concretize.learning.noise import find_noise
from concretize.learning.settings import LearnSettings
from concretize.planning.backends import BuiltinPlanner
from concretize.strips.plans import Plan
from concretize.traces.teacher import make_trace, teacher_traces, write_trace_dir

from helpers import keys

TAKE = "(take_image rover0 waypoint1 objective0 camera0 colour)"


@pytest.fixture(scope="module")
def rovers():
    """The issue's case: Rovers without `calibrated`, two traces (rovers-cal's first two)."""
    config = configuration("rovers-cal")
    planner = BuiltinPlanner()
    incomplete, traces = teacher_traces(
        config.complete, frozenset(config.removed), instances(config, planner).traces[:2], planner
    )
    return incomplete, traces, config.settings("ss")


def with_steps(trace, incomplete, steps):
    return make_trace(trace.name, incomplete, trace.problem, Plan(tuple(steps)))


def repeated(trace, incomplete, k: int):
    """The trace with step k (from 0) done twice."""
    steps = list(trace.plan.steps)
    return with_steps(trace, incomplete, [*steps[: k + 1], steps[k], *steps[k + 1 :]])


def test_clean_traces_have_no_finding(rovers):
    incomplete, traces, settings = rovers
    assert find_noise(traces, settings) == []
    assert len(learn(incomplete, traces, settings).candidates) == 2


def test_a_repeated_take_image_is_named_and_nothing_is_searched(rovers):
    incomplete, traces, settings = rovers
    noisy = [repeated(traces[0], incomplete, 1), traces[1]]
    result = learn(incomplete, noisy, settings)
    assert [f.line() for f in result.noise] == [
        f"trace 't01', step 3 (repeated): {TAKE} repeats step 2 with nothing in between: it is never needed (C2); "
        "no model explains it"
    ]
    assert result.candidates == []
    assert result.stats.unexplained == ["t01"]
    assert result.stats.models_searched == 0


def test_the_repeated_step_excused_gives_the_clean_candidates(rovers):
    incomplete, traces, settings = rovers
    clean = learn(incomplete, traces, settings)
    noisy = [repeated(traces[0], incomplete, 1), traces[1]]
    result = learn(incomplete, noisy, replace(settings, unjustified=1))
    assert keys(result) == keys(clean)
    for c in result.candidates:
        assert c.excused == {"t01": [(2,), (3,)]}  # either copy of the step, the same demonstration
        assert c.set_aside == []
    assert [f.proven for f in result.noise] == [False]  # an excused step lifts the proof


def test_setting_the_noisy_trace_aside_names_it(rovers):
    incomplete, traces, settings = rovers
    noisy = [repeated(traces[0], incomplete, 1), traces[1]]
    result = learn(incomplete, noisy, replace(settings, drop_traces=1))
    alone = learn(incomplete, traces[1:], settings)
    assert keys(result) == keys(alone)
    assert all(c.set_aside == ["t01"] for c in result.candidates)


def test_a_slack_does_not_excuse_a_step_that_cannot_apply(rovers):
    # take_image deletes `calibrated` in M*; in every candidate the second take_image is skipped, and a
    # skipped step fails C1 under every relaxation: the repeat needs --unjustified, not --slack.
    incomplete, traces, settings = rovers
    noisy = [repeated(traces[0], incomplete, 1), traces[1]]
    result = learn(incomplete, noisy, replace(settings, slack=1))
    assert result.complete and result.candidates == []


def test_steps_after_the_goal_are_named(rovers):
    incomplete, traces, settings = rovers
    t = traces[0]
    steps = list(t.plan.steps)
    extra = with_steps(t, incomplete, [*steps, steps[0]])  # calibrate again at the end
    findings = find_noise([extra], settings)
    assert [(f.kind, f.steps, f.proven) for f in findings] == [("after-goal", (7,), True)]
    assert "the goal holds after step 6 already" in findings[0].why
    assert [f.proven for f in find_noise([extra], replace(settings, slack=1))] == [False]


def test_a_detour_is_named_not_proven(rovers):
    incomplete, traces, settings = rovers
    t = traces[1]
    steps = list(t.plan.steps)
    assert steps[2] == ("navigate", ("rover0", "waypoint2", "waypoint0"))
    away = ("navigate", ("rover0", "waypoint0", "waypoint2"))
    detour = with_steps(t, incomplete, [*steps[:3], away, steps[2], *steps[3:]])
    findings = find_noise([detour], settings)
    # the first return: steps 3-4 (there and back) leave the same plan as the inserted 4-5 would
    assert [(f.kind, f.steps, f.proven) for f in findings] == [("detour", (3, 4), False)]
    assert findings[0].why.startswith(
        "(navigate rover0 waypoint2 waypoint0) .. (navigate rover0 waypoint0 waypoint2) return to the M~ state "
        "after step 2 (they cost 2)"
    )
    # a model needs an add and a precondition edit to explain a detour: with 1 edit at most, proven
    assert [f.proven for f in find_noise([detour], replace(settings, max_changes=1))] == [True]
    # the detour excused, the clean candidates
    clean = learn(incomplete, traces, settings)
    result = learn(incomplete, [traces[0], detour], replace(settings, unjustified=2))
    assert keys(result) == keys(clean)
    assert all(c.excused == {"t02": [(3, 4), (4, 5)]} for c in result.candidates)
    # the fewest excused steps first: no model within the bounds excuses 0 or 1 step of the two traces
    assert [t["excused"] for t in result.stats.excused_tiers] == [0, 1, 2]


def test_variants_keep_only_what_m_tilde_runs_to_the_goal(rovers):
    incomplete, traces, _ = rovers
    noisy = repeated(traces[0], incomplete, 1)
    # every single step but the calibrates and a copy of take_image is needed in M~
    assert variants(noisy, 1) == [(0,), (1,), (2,), (4,)]
    assert variants(traces[0], 1) == [(0,), (3,)]


def test_relaxations_are_recorded_in_the_manifest(rovers, tmp_path):
    incomplete, traces, settings = rovers
    noisy = [repeated(traces[0], incomplete, 1), traces[1]]
    result = learn(incomplete, noisy, replace(settings, unjustified=1))
    write_candidates(tmp_path / "c", result)
    back = read_candidates(tmp_path / "c")
    assert [c.excused for c in back.candidates] == [c.excused for c in result.candidates]
    assert back.noise == result.noise
    assert back.settings.unjustified == 1


def test_learn_names_the_step_and_exits_5(rovers, tmp_path, capsys):
    incomplete, traces, _ = rovers
    write_trace_dir(tmp_path / "t", incomplete, [repeated(traces[0], incomplete, 1), traces[1]])
    out = tmp_path / "c"
    assert main(["learn", "--traces", str(tmp_path / "t"), "--out", str(out), "--max-changes", "3"]) == 5
    printed = capsys.readouterr().out
    assert f"noise: trace 't01', step 3 (repeated): {TAKE} repeats step 2" in printed
    assert "why: no model explains trace(s) 't01', whatever it adds (the noise lines above): nothing was searched" in (
        printed
    )
    assert "why: to learn from them anyway: --drop-traces 1 (set them aside) or --unjustified 1" in printed
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["stats"]["unexplained"] == ["t01"]
    assert [f["steps"] for f in manifest["noise"]] == [[3]]
    args = ["learn", "--traces", str(tmp_path / "t"), "--out", str(out), "--force", "--max-changes", "3"]
    assert main([*args, "--unjustified", "1"]) == 0
    assert "excuses trace 't01' step(s) 2 or 3" in capsys.readouterr().out


def test_relaxation_settings_are_checked():
    with pytest.raises(SettingError, match="slack must be at least 0"):
        LearnSettings(slack=-1).check()
    with pytest.raises(SettingError, match="unjustified must be at most 4"):
        LearnSettings(unjustified=5).check()
    with pytest.raises(SettingError, match="drop_traces works with bf and ss"):
        LearnSettings(method="os", drop_traces=1).check()
    with pytest.raises(SettingError, match="unjustified and drop_traces cannot be combined"):
        LearnSettings(unjustified=1, drop_traces=1).check()


def test_two_traces_that_contradict_each_other_are_named(rovers):
    # t01's problem shown a second time, by a teacher who never calibrates: M~ explains that alone, but
    # wherever it runs it is cheaper than t01, and wherever it does not it fails.
    incomplete, traces, settings = rovers
    t = traces[0]
    uncalibrated = [s for s in t.plan.steps if s[0] != "calibrate"]
    other = make_trace("t01b", incomplete, t.problem, Plan(tuple(uncalibrated)))
    noisy = [t, other, traces[1]]
    result = learn(incomplete, noisy, settings)
    assert result.complete and result.candidates == [] and result.noise == []
    why = why_no_candidate(incomplete, noisy, settings, result.stats)
    assert "the smallest set that contradicts itself: traces 't01' and 't01b' (no model explains both; " in "".join(
        why
    )
