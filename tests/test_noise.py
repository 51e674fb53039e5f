"""Imperfect teachers (docs/search.md, "Imperfect teachers"): what noise.py names before any search,
and the relaxed model test (--slack, --unjustified, --drop-traces, --cut-detours, --as-reached,
--reorder) on hand-made cases."""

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
from concretize.learning.modeltest import reordered_trace, reorderings, variants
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


def with_detour(trace, incomplete):
    """The trace with a detour after its step 3: to waypoint2 and back (steps 3-4 return to the state after 2)."""
    steps = list(trace.plan.steps)
    away = ("navigate", ("rover0", "waypoint0", "waypoint2"))
    return with_steps(trace, incomplete, [*steps[:3], away, steps[2], *steps[3:]])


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
    assert traces[1].plan.steps[2] == ("navigate", ("rover0", "waypoint2", "waypoint0"))
    detour = with_detour(traces[1], incomplete)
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


def test_a_detour_cut_gives_the_clean_candidates_in_one_search(rovers):
    incomplete, traces, settings = rovers
    detour = with_detour(traces[1], incomplete)
    clean = learn(incomplete, traces, settings)
    result = learn(incomplete, [traces[0], detour], replace(settings, cut_detours=True))
    assert keys(result) == keys(clean)
    assert all(c.excused == {"t02": [(3, 4)]} for c in result.candidates)  # exactly the steps the finding names
    assert [t["excused"] for t in result.stats.excused_tiers] == [2]  # one search: the smallest total that cuts
    assert [f.proven for f in result.noise] == [False]
    # without a detour there is nothing to cut: the exact test
    assert keys(learn(incomplete, traces, replace(settings, cut_detours=True))) == keys(clean)


def wrong_goal(trace, incomplete):
    """t01 shown as a demonstration of its first goal only: the teacher went on to the second one."""
    return make_trace(trace.name, incomplete, replace(trace.problem, goal=trace.problem.goal[:1]), trace.plan)


def test_a_trace_that_goes_on_after_its_goal_judged_by_the_state_it_reached(rovers, tmp_path):
    incomplete, traces, settings = rovers
    noisy = [wrong_goal(traces[0], incomplete), traces[1]]
    assert learn(incomplete, noisy, settings).stats.unexplained == ["t01"]
    clean = learn(incomplete, traces, settings)
    result = learn(incomplete, noisy, replace(settings, as_reached=1))
    assert keys(result) == keys(clean)
    assert all(c.as_reached == ["t01"] and c.set_aside == [] for c in result.candidates)
    assert [f.proven for f in result.noise] == [False]  # judged by what it reached, the prefix is no plan of it
    # setting it aside instead loses what it showed
    assert keys(learn(incomplete, noisy, replace(settings, drop_traces=1))) != keys(clean)
    write_candidates(tmp_path / "c", result)
    back = read_candidates(tmp_path / "c")
    assert [c.as_reached for c in back.candidates] == [["t01"]] * len(result.candidates)
    assert back.settings.as_reached == 1


def test_learn_cut_detours_and_as_reached_on_the_command_line(rovers, tmp_path, capsys):
    incomplete, traces, _ = rovers
    write_trace_dir(tmp_path / "t", incomplete, [wrong_goal(traces[0], incomplete), traces[1]])
    args = ["learn", "--traces", str(tmp_path / "t"), "--out", str(tmp_path / "c"), "--max-changes", "3"]
    assert main(args) == 5
    assert "or --as-reached 1 (judge them by the state they reached, not by their goal)" in capsys.readouterr().out
    args.append("--force")
    assert main([*args, "--as-reached", "1"]) == 0
    printed = capsys.readouterr().out
    assert "judges trace(s) t01 by the state they reached (not their goal)" in printed
    manifest = json.loads((tmp_path / "c" / "manifest.json").read_text())
    assert manifest["settings"]["as_reached"] == 1 and "cut_detours" not in manifest["settings"]
    assert main([*args, "--cut-detours"]) == 5  # no detour to cut: the after-goal proof stands


def test_the_new_relaxations_are_checked_and_left_out_of_old_settings():
    with pytest.raises(SettingError, match="as_reached must be at least 0"):
        LearnSettings(as_reached=-1).check()
    with pytest.raises(SettingError, match="cut_detours works with bf and ss"):
        LearnSettings(method="os", cut_detours=True).check()
    with pytest.raises(SettingError, match="drop_traces and as_reached cannot be combined"):
        LearnSettings(drop_traces=1, as_reached=1).check()
    # a record of an earlier version (without these keys) keeps the settings it ran under
    assert set(LearnSettings().to_json()) == {
        "method", "max_arity", "max_predicates", "max_changes", "init_facts", "time_limit", "max_models",
        "memory_limit", "planner", "recheck", "pure_os", "slack", "unjustified", "drop_traces",
    }  # fmt: skip
    assert LearnSettings.from_json(LearnSettings(cut_detours=True).to_json()).cut_detours


def test_a_slack_as_a_share_of_the_trace_cost(rovers, tmp_path, capsys):
    assert LearnSettings(slack_ratio=0.29).slack_for(100) == 29  # the decimal as written, not 28.999...
    assert LearnSettings(slack=2, slack_ratio=0.1).slack_for(10) == 2  # the larger of the two
    incomplete, traces, settings = rovers
    steps = list(traces[0].plan.steps)
    extra = with_steps(traces[0], incomplete, [*steps, steps[0]])  # cost 7, one step after the goal
    assert [f.proven for f in find_noise([extra], replace(settings, slack_ratio=0.1))] == [True]  # 0.7: 0
    assert [f.proven for f in find_noise([extra], replace(settings, slack_ratio=0.15))] == [False]  # 1.05: 1
    write_trace_dir(tmp_path / "t", incomplete, [extra, traces[1]])
    args = ["learn", "--traces", str(tmp_path / "t"), "--out", str(tmp_path / "c"), "--max-changes", "3"]
    assert main([*args, "--slack", "15%"]) == 0
    manifest = json.loads((tmp_path / "c" / "manifest.json").read_text())
    assert (manifest["settings"]["slack"], manifest["settings"]["slack_ratio"]) == (0, 0.15)
    for bad in ("0.5", "150%", "-1", "x%"):
        with pytest.raises(SystemExit) as stop:
            main([*args, "--force", "--slack", bad])
        assert stop.value.code == 2
        assert "--slack: must be" in capsys.readouterr().err
    with pytest.raises(SettingError, match="slack_ratio must be between 0 and 1"):
        LearnSettings(slack_ratio=1.5).check()


def test_a_detour_the_candidates_explain_is_said_to_be_explained():
    """Clean Rovers traces without `calibrated` return to an M~ state (calibrate .. take_image changes what M~
    sees and back): a suspect, not proven; once candidates pass the traces whole, learn says they explain it."""
    from concretize.cli.learn import explained_as_given

    config = configuration("rovers-img")
    planner = BuiltinPlanner()
    incomplete, traces = teacher_traces(config.complete, frozenset(config.removed), instances(config, planner).traces,
                                        planner)  # fmt: skip
    result = learn(incomplete, traces, config.settings("ss"))
    suspects = {f.trace for f in result.noise}
    assert result.candidates and suspects and not any(f.proven for f in result.noise)
    assert explained_as_given(result) == suspects
    assert all(f.line(True).endswith("the candidates explain it as it stands (likely what M~ lacks, not a mistake)")
               for f in result.noise)  # fmt: skip


def test_a_trace_a_candidate_excuses_is_not_said_to_be_explained(rovers):
    from concretize.cli.learn import explained_as_given

    incomplete, traces, settings = rovers
    detour = with_detour(traces[1], incomplete)
    result = learn(incomplete, [traces[0], detour], replace(settings, unjustified=2))
    assert result.candidates and [f.kind for f in result.noise] == ["detour"]
    assert explained_as_given(result) == set()


def test_a_detour_is_named_before_the_search_starts(rovers):
    """Suspects were printed only with the result: a detour the search needs minutes to settle was named then."""
    import io

    from concretize.cli.progress import ProgressLine

    incomplete, traces, settings = rovers
    detour = with_detour(traces[1], incomplete)
    seen: list[dict] = []
    learn(incomplete, [traces[0], detour], replace(settings, unjustified=2), progress=seen.append)
    notes = [i for i, info in enumerate(seen) if "note" in info]
    assert notes == [0] and len(seen) > 1  # the note first, then the search's counters
    assert seen[0]["note"].startswith("noise (before the search): trace 't02', steps 3-4 (detour): ")
    assert seen[0]["note"].endswith("; the search tells whether a model explains it")
    # the CLI's progress line writes a note as a line of its own, the counters after it
    stream = io.StringIO()
    line = ProgressLine(stream, interval=0.0)
    for info in seen[:2]:
        line(info)
    line.done()
    assert stream.getvalue().splitlines()[0] == seen[0]["note"]
    assert stream.getvalue().splitlines()[1].startswith("models ")


@pytest.mark.parametrize(
    ("contradicting", "unknown", "expected"),
    [
        ({"a", "b", "c"}, set(), ("a", "b", "c")),  # no pair contradicts: the first triple that does
        ({"b", "d"}, set(), ("b", "d")),
        ({"a", "b", "c", "d"}, set(), ("a", "b", "c", "d")),  # every smaller set has a model: the whole set
        ({"a", "b", "c"}, {("a", "d")}, None),  # a pair the budget cut off: no triple can be called the smallest
    ],
)
def test_the_smallest_contradicting_set_is_searched_by_size(monkeypatch, contradicting, unknown, expected):
    """Issue 26: the smallest set of traces no model explains together, not only a pair (the searches of each
    set are diagnosis._explained_alone's; here a stand-in that knows which sets have a model)."""
    import time
    from types import SimpleNamespace

    from concretize.learning import diagnosis

    asked = []

    def explained(domain, subset, settings, seconds):
        names = tuple(t.name for t in subset)
        asked.append(names)
        return None if names in unknown else not contradicting <= set(names)

    monkeypatch.setattr(diagnosis, "_explained_alone", explained)
    traces = [SimpleNamespace(name=n) for n in "abcd"]
    found = diagnosis._smallest_contradicting_set(None, traces, None, time.monotonic() + 60)
    assert found == expected
    sizes = [len(names) for names in asked]
    assert sizes == sorted(sizes)  # smaller sets first
    if expected is not None and len(expected) < 4:
        assert asked[-1] == expected  # and it stops at the first that contradicts


def swapped(trace, incomplete, exchanges):
    """The trace with the steps at positions k and j (from 0) exchanged, for each (k, j) in turn."""
    return make_trace(trace.name, incomplete, trace.problem, reordered_trace(trace, exchanges).plan)


def test_the_orders_m_tilde_cannot_tell_from_a_trace(rovers):
    _, traces, _ = rovers
    # t01: calibrate, take_image, communicate, calibrate, take_image, communicate (M~ has no `calibrated`)
    assert reorderings(traces[0], 1) == [((0, 1),), ((2, 3),), ((2, 4),), ((3, 4),)]
    two = reorderings(traces[0], 2)
    orders = [reordered_trace(traces[0], r).plan.steps for r in two]
    assert two[:4] == reorderings(traces[0], 1) and len(set(orders)) == len(orders) == 19  # each order once
    assert ((0, 1), (3, 4)) in two  # both take_images before their calibrate
    assert reorderings(traces[0], 0) == []


def test_a_take_image_swapped_before_its_calibrate_reordered_gives_the_clean_candidates(rovers, tmp_path):
    # M~ cannot tell take_image before calibrate (it lacks `calibrated`); M* can: no model explains the trace
    # as shown, and `--drop-traces 1` loses what it showed. Judged in the order with the two exchanged back,
    # exactly the clean candidates, each saying so.
    incomplete, traces, settings = rovers
    clean = learn(incomplete, traces, settings)
    noisy = [swapped(traces[0], incomplete, ((0, 1),)), traces[1]]
    exact = learn(incomplete, noisy, settings)
    assert exact.complete and exact.candidates == [] and exact.noise == []
    # the why: lines name the relaxation, with how many orders M~ cannot tell from each trace
    why = why_no_candidate(incomplete, noisy, settings, exact.stats)
    assert why[-2] == (
        "if a teacher did steps out of order: --reorder 1 judges a trace in an order of its steps M~ cannot tell "
        "from it (such orders, one exchange away: trace 't01' 6, trace 't02' 2)"
    )
    assert [len(reorderings(t, 1)) for t in noisy] == [6, 2]
    result = learn(incomplete, noisy, replace(settings, reorder=1))
    assert result.complete and keys(result) == keys(clean)
    assert [c.weight for c in result.candidates] == [c.weight for c in clean.candidates]
    assert all(c.reordered == {"t01": [((1, 2),)]} and c.set_aside == [] for c in result.candidates)
    # the safe completion is built from the order the candidate explained: the clean one's
    assert [c.unobserved for c in result.candidates] == [c.unobserved for c in clean.candidates]
    assert [c.links for c in result.candidates] == [c.links for c in clean.candidates]
    write_candidates(tmp_path / "c", result)
    back = read_candidates(tmp_path / "c")
    assert [c.reordered for c in back.candidates] == [{"t01": [((1, 2),)]}] * 2
    assert back.settings.reorder == 1


def test_a_swap_another_model_explains_reordered_gives_the_clean_candidate():
    # Packing without `holding`: t01 grasps i1 before placing i2 (grasp i1 and grasp i2 exchanged). A 0-ary
    # `holding` with 5 edits explains that order; the clean 3-edit candidate explains the order exchanged back.
    config = configuration("packing-hold")
    planner = BuiltinPlanner()
    incomplete, traces = teacher_traces(
        config.complete, frozenset(config.removed), instances(config, planner).traces, planner
    )
    settings = config.settings("ss")
    clean = learn(incomplete, traces, settings)
    noisy = [swapped(traces[0], incomplete, ((1, 3),)), *traces[1:]]
    exact = learn(incomplete, noisy, settings)
    assert [c.cost for c in exact.candidates] == [5] and keys(exact) != keys(clean)
    result = learn(incomplete, noisy, replace(settings, reorder=1))
    assert keys(result) == keys(clean)
    assert [c.reordered for c in result.candidates] == [{"t01": [((2, 4),)]}]
    # the fewest edits first, a reordering or not: the exact test's 5-edit model is not a candidate at 3
    assert keys(learn(incomplete, noisy, replace(settings, drop_traces=1))) != keys(clean)


def test_reorder_lifts_a_proof_only_as_far_as_it_reaches(rovers):
    incomplete, traces, settings = rovers
    noisy = [repeated(traces[0], incomplete, 1), repeated(traces[1], incomplete, 1)]
    assert learn(incomplete, noisy, settings).stats.unexplained == ["t01", "t02"]
    # in another order the copies are apart, so the proofs are lifted; but both traces need a reordering
    result = learn(incomplete, noisy, replace(settings, reorder=1))
    assert [f.proven for f in result.noise] == [False, False]
    assert result.stats.unexplained == ["t01", "t02"] and result.stats.models_searched == 0


def test_learn_reorder_on_the_command_line(rovers, tmp_path, capsys):
    incomplete, traces, _ = rovers
    write_trace_dir(tmp_path / "t", incomplete, [swapped(traces[0], incomplete, ((0, 1),)), traces[1]])
    args = ["learn", "--traces", str(tmp_path / "t"), "--out", str(tmp_path / "c"), "--max-changes", "3"]
    assert main([*args, "--reorder", "1"]) == 0
    assert "    reorders trace 't01': exchanges step(s) 1<->2\n" in capsys.readouterr().out
    manifest = json.loads((tmp_path / "c" / "manifest.json").read_text())
    assert manifest["settings"]["reorder"] == 1
    assert [c["reordered"] for c in manifest["candidates"]] == [{"t01": [[[1, 2]]]}] * 2
    args.append("--force")
    assert main([*args, "--reorder", "1", "--drop-traces", "1"]) == 2
    assert "--drop-traces and reorder cannot be combined (one at a time)" in capsys.readouterr().err
    assert main([*args, "--reorder", "4"]) == 2
    assert "--reorder must be at most 3, got 4" in capsys.readouterr().err
    assert main([*args, "--reorder", "1", "--method", "os"]) == 2
    assert "--reorder works with bf and ss (OS tests one trace at a time)" in capsys.readouterr().err


def test_reorder_settings_are_checked_and_left_out_of_old_settings():
    with pytest.raises(SettingError, match="reorder must be at least 0"):
        LearnSettings(reorder=-1).check()
    with pytest.raises(SettingError, match="as_reached and reorder cannot be combined"):
        LearnSettings(as_reached=1, reorder=1).check()
    assert "reorder" not in LearnSettings().to_json()
    assert LearnSettings.from_json(LearnSettings(reorder=2).to_json()).reorder == 2
