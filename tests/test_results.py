"""Results files read field by field (issue 25, items 1, 9, 10, 15): an unended last record kept, records
keyed by the conditions they ran under, every field of an accepted record of the kind the report reads."""

from __future__ import annotations

import json

import pytest

from concretize.errors import InputError
from concretize.evaluation.report import table1, write_report
from concretize.evaluation.results import append_record, load_results, merge_results, read_results
from concretize.evaluation.runner import pairs_to_run
from concretize.evaluation.suites import SUITES, parse_shard

from helpers import fixture_records

QUICK = SUITES["quick"]
PAPER = SUITES["paper"]


def ran_under(record: dict, suite) -> bool:
    """Whether bench takes `record` as its pair's result under `suite` (it does not run the pair)."""
    from dataclasses import replace

    one = replace(suite, configurations=(record["config"],), methods=(record["method"],))
    return pairs_to_run(one, [record]) == []


def _write(path, records, end="\n") -> None:
    path.write_text("\n".join(json.dumps(r) for r in records) + end)


def test_a_complete_last_record_without_its_newline_is_read_and_kept_by_the_next_append(tmp_path):
    """Item 1: it was dropped as 'cut short', then removed by the next append."""
    results = tmp_path / "r.jsonl"
    first, second, third = fixture_records()
    _write(results, [first, second], end="")  # as `printf '%s'` writes it
    found = load_results(results)
    assert found.records == [first, second] and found.problems == []
    append_record(results, third)
    assert read_results(results) == [first, second, third]
    assert results.read_text().count("\n") == 3


def test_report_keeps_a_complete_last_record_without_its_newline(tmp_path, capsys):
    from concretize.cli import main

    results = tmp_path / "r.jsonl"
    _write(results, fixture_records(), end="")
    assert main(["report", str(results), "--out", str(tmp_path / "out")]) == 0
    assert capsys.readouterr().err == ""
    assert "| Rovers: calibrated | 3 | - | 412 | 388 |" in (tmp_path / "out" / "table1.md").read_text()


def _record(suite, config="rovers-soil", method="ss", status="ok", **extra) -> dict:
    base = fixture_records()[1]
    return {**base, "config": config, "method": method, "status": status, "suite": suite.name,
            "conditions": suite.conditions(), "tests": 3, "plan_success": 3, **extra}  # fmt: skip


def test_a_record_of_the_quick_suite_is_not_the_paper_suites():
    """Item 9: bench keyed records by (configuration, method) alone and ran nothing ('0 record(s) written')."""
    record = _record(QUICK)
    assert ran_under(record, QUICK) and not ran_under(record, PAPER)
    assert ("rovers-soil", "ss") in pairs_to_run(PAPER, [record])
    assert ("rovers-soil", "ss") not in pairs_to_run(QUICK, [record])


def test_a_timeout_under_a_tiny_time_limit_runs_again_under_a_larger_one():
    from dataclasses import replace

    tiny, larger = replace(QUICK, time_limit=0.01), replace(QUICK, time_limit=20.0)
    record = _record(tiny, status="timeout")
    assert ("rovers-soil", "ss") in pairs_to_run(larger, [record])
    assert ("rovers-soil", "ss") not in pairs_to_run(tiny, [record])


def test_a_record_whose_settings_are_not_the_configurations_runs_again():
    record = _record(QUICK)
    record["settings"] = {"method": "ss", "max_arity": 9, "time_limit": 20.0, "memory_limit": None}
    assert not ran_under(record, QUICK)


@pytest.mark.parametrize(
    ("old", "quick", "paper"),
    [
        ({}, True, True),  # nothing recorded: taken to agree with any suite
        ({"suite": "quick"}, True, False),
        ({"suite": "quick", "settings": {"time_limit": 20.0, "memory_limit": None}}, True, False),
        ({"suite": "quick", "settings": {"time_limit": 0.01, "memory_limit": None}}, False, False),
        ({"suite": "paper", "settings": {"time_limit": 600.0, "memory_limit": None}}, False, True),
        ({"tests": 8}, False, True),  # more tests than the quick suite's 3
    ],
)
def test_records_from_before_the_conditions_are_judged_by_what_they_hold(old, quick, paper):
    record = {**fixture_records()[1], **old}
    record.pop("tests") if "tests" not in old else None
    record.pop("plan_success"), record.pop("default_success")
    assert (ran_under(record, QUICK), ran_under(record, PAPER)) == (quick, paper)


def test_report_uses_the_later_record_of_a_pair_run_again_under_other_conditions(tmp_path):
    from dataclasses import replace

    results = tmp_path / "r.jsonl"
    tiny = _record(replace(QUICK, time_limit=0.01), status="timeout", config="rovers-cal")
    again = _record(replace(QUICK, time_limit=20.0), config="rovers-cal")
    _write(results, [tiny, again])
    merged = merge_results(results)
    assert merged.records == [again]
    assert merged.problems == [
        f"{results}:1: rovers-cal ss ran again under other conditions at {results}:2 (time_limit 0.01 then 20.0); "
        "the later record is used"
    ]


def test_two_records_of_a_pair_under_the_same_conditions_that_differ_are_still_a_conflict(tmp_path):
    results = tmp_path / "r.jsonl"
    a = _record(QUICK, config="rovers-cal")
    _write(results, [a, {**a, "candidates": 5}])
    with pytest.raises(InputError, match="conflicting records of rovers-cal ss"):
        merge_results(results)


def test_report_shows_a_row_of_four_removed_predicates():
    """Item 10: rows whose n_removed was not 1, 2 or 3 were left out of Table 1 without a word."""
    records = fixture_records()
    for r in records:
        r.update(removed=["a", "b", "c", "d"], n_removed=4)
    lines, _ = table1(records)
    assert "| **4 predicates missing at a time** |" + " |" * 17 in lines
    assert any(line.startswith("| Rovers: a b c d | 3 |") for line in lines)


DAMAGES = [
    (lambda r: r.update(plan_success=3, tests=0), "'plan_success' is 3, more than its 0 test(s)"),
    (lambda r: r.update(default_success=9), "'default_success' is 9, more than its 8 test(s)"),
    (lambda r: r.update(domain="atlantis"), "'domain' has the wrong type (\"atlantis\"; expected one of rovers"),
    (lambda r: r.update(version=3), "'version' has the wrong type (3; expected a string)"),
    (lambda r: r.update(removed=7), "'removed' has the wrong type (7; expected a non-empty list of predicate names)"),
    (lambda r: r.update(removed=[7]), "'removed' has the wrong type ([7]"),
    (lambda r: r.update(n_removed=2), "'n_removed' is 2 but 'removed' names 1 predicate(s)"),
    (lambda r: r.update(candidates=-1), "'candidates' has the wrong type (-1; expected a whole number at least 0)"),
    (lambda r: r.update(learn_seconds=float("inf")), "'learn_seconds' has the wrong type"),
    (lambda r: r.update(per_test=[1, 2]), "'per_test' has the wrong type ([1, 2]"),
    (lambda r: r.update(per_test=[{"safe_cost": "x"}]), "'per_test' has the wrong type"),
    (lambda r: r.update(candidates_by_traces=["3"]), "'candidates_by_traces' has the wrong type"),
    (lambda r: r.update(safe_success=1), "it has safe plan figures but no 'per_test'"),
    (lambda r: r.update(config=""), "'config' is missing"),
]


@pytest.mark.parametrize(("damage", "message"), DAMAGES)
def test_a_record_with_a_field_of_the_wrong_kind_is_rejected_saying_which(tmp_path, damage, message):
    """Items 10, 15: such records were accepted, then printed as '3/0' or gave a traceback in `report`."""
    records = fixture_records()
    damage(records[1])
    if "per_test" in message and "safe" in message:
        del records[1]["per_test"]
    results = tmp_path / "r.jsonl"
    _write(results, records)
    found = load_results(results)
    assert found.records == [records[0], records[2]]
    [problem] = found.problems
    assert problem.startswith(f"{results}:2: {message}") and problem.endswith("; the record is rejected"), problem


def test_report_leaves_out_a_record_of_3_successes_in_0_tests_with_a_warning(tmp_path, capsys):
    from concretize.cli import main

    records = fixture_records()
    records[1].update(plan_success=3, tests=0)
    results = tmp_path / "r.jsonl"
    _write(results, records)
    assert main(["report", str(results), "--out", str(tmp_path / "out")]) == 0
    assert capsys.readouterr().err == (
        f"concretize: warning: {results}:2: 'plan_success' is 3, more than its 0 test(s); the record is rejected\n"
    )
    assert "3/0" not in (tmp_path / "out" / "table1.md").read_text()


def _teaching_record(**extra) -> dict:
    return {
        "config": "rovers-cal", "method": "teach", "status": "ok", "domain": "rovers", "removed": ["calibrated"],
        "n_removed": 1, "traces": 4, "curve_own": [3, 2, 1, 1], "curve_suggested": [3, 1], "final_candidates": 1,
        "traces_to_final_own": 3, "traces_to_final_suggested": 2, "version": "fixture",
        "picks": [{"problem": "p1", "score": 0.5, "verdict": "splits", "candidates_before": 3, "candidates_after": 1}],
        **extra,
    }  # fmt: skip


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda r: r.pop("traces_to_final_suggested"), "lacks traces_to_final_suggested"),
        (lambda r: r["picks"][0].pop("verdict"), "'picks' has the wrong type"),
        (lambda r: r.update(curve_suggested=[]), "'curve_suggested' has the wrong type"),
        (lambda r: r.update(stopped={"traces": 1}), "'stopped' has the wrong type"),
    ],
)
def test_a_teaching_record_without_its_fields_is_rejected(tmp_path, damage, message):
    good, bad = _teaching_record(), _teaching_record(config="rovers-soil")
    damage(bad)
    results = tmp_path / "r.jsonl"
    _write(results, [good, bad])
    found = load_results(results)
    assert found.records == [good]
    [problem] = found.problems
    assert problem.startswith(f"{results}:2: ") and message in problem, problem


def test_report_of_teaching_records_with_an_error_record(tmp_path):
    """An error record of the teaching suite (a lost worker) names no domain and no traces."""
    results = tmp_path / "r.jsonl"
    lost = {"config": "rovers-soil", "method": "teach", "status": "error", "error": "the worker was lost"}
    _write(results, [_teaching_record(), lost])
    write_report(results, tmp_path / "out")
    md = (tmp_path / "out" / "teaching.md").read_text()
    assert "| rovers-soil | - | - | - | - | - | - | no curve (error: the worker was lost) |" in md


@pytest.mark.parametrize("text", ["²/3", "2/³", "٢/3", "+1/3", "1 /3x"])
def test_a_shard_with_digits_that_are_not_ascii_is_a_clear_error(text):
    """Item 15: '²'.isdigit() is true, int('²') raised ValueError."""
    with pytest.raises(InputError, match="--shard must be I/N with whole numbers"):
        parse_shard(text)


def test_the_report_knows_every_domain_a_record_may_name():
    from concretize.evaluation.records import KNOWN_DOMAINS
    from concretize.evaluation.report import DOMAIN_NAMES

    assert set(DOMAIN_NAMES) == set(KNOWN_DOMAINS)


def test_a_figure_of_thousands_of_configurations_has_a_legend_of_at_most_24_entries():
    """The hostile pass's 20,000 records: matplotlib laid out a legend of 20,000 lines for minutes."""
    from concretize.evaluation.report import LEGEND_MOST, _legend_label

    labels = [_legend_label(f"c{k}", k, 2000) for k in range(2000)]
    shown = [x for x in labels if x != "_nolegend_"]
    assert len(shown) == LEGEND_MOST == 24
    assert shown[-1] == "(and 1977 more)" and shown[:2] == ["c0", "c1"]
    assert [_legend_label(f"c{k}", k, 24) for k in range(24)] == [f"c{k}" for k in range(24)]


def test_bench_with_an_empty_shard_is_an_error_not_the_whole_suite(tmp_path, capsys):
    """`--shard ''` was falsy: bench ran every pair of the suite."""
    from concretize.cli import main

    assert main(["bench", "--suite", "quick", "--shard", "", "--results", str(tmp_path / "r.jsonl")]) == 2
    assert capsys.readouterr().err == (
        "concretize: error: --shard must be I/N with whole numbers, e.g. 2/5 (the 2nd of 5 slices), got ''\n"
    )
    assert not (tmp_path / "r.jsonl").exists()


def test_a_record_with_the_pairs_own_settings_is_done_and_another_planners_is_not():
    """The settings a pair runs with are the ones its record is judged by (one function for both)."""
    from dataclasses import replace

    from concretize.evaluation.configs import configuration
    from concretize.evaluation.suites import pair_settings

    record = _record(QUICK, settings=pair_settings(configuration("rovers-soil"), "ss", QUICK).to_json())
    assert ran_under(record, QUICK)
    assert not ran_under(record, replace(QUICK, planner="fd"))


def test_a_fifo_or_device_given_as_results_is_refused_as_what_it_is(tmp_path, capsys):
    """`report` on a FIFO or /dev/zero said 'no such results file or directory' (hostile pass)."""
    import os

    from concretize.cli import main

    fifo = tmp_path / "results.jsonl"
    os.mkfifo(fifo)
    why = r"neither a results file nor a directory \(a FIFO, a device or a socket\)"
    for given in (fifo, "/dev/zero"):
        with pytest.raises(InputError, match=why):
            merge_results(given)
    assert main(["report", str(fifo), "--out", str(tmp_path / "report")]) == 2
    assert "neither a results file nor a directory" in capsys.readouterr().err


def _safe_record(safe_partial: int) -> dict:
    tests = [
        {"test": "t1", "default_success": False, "safe_success": True, "safe_cost": 9, "optimal_cost": 8},
        {"test": "t2", "default_success": False, "safe_success": False, "safe_cost": 5, "optimal_cost": 5},
    ]
    return _record(PAPER, tests=2, plan_success=1, safe_success=1, per_test=tests, certain_failures=0,
                   unnamed_certain_failures=0, safe_certain_failures=0, safe_unnamed_certain_failures=0,
                   partial_plans=0, safe_partial_plans=safe_partial)  # fmt: skip


def test_the_safe_summary_says_how_many_safe_plans_the_plan_time_limit_stopped():
    """A stopped safe search reports the best plan found by then (Foreign's driverlog-driving-in test03 under
    load: P 0.67 with 7 bets instead of 0.89 with 2); the summary says so instead of leaving it to be guessed."""
    from concretize.evaluation.report import safe_summary

    [line] = safe_summary([_safe_record(1)])
    assert "the safe ones on 1 (50%)" in line and "safe average cost increase +0.50" in line
    assert line.endswith("Stopped by the plan time limit (the best plan found by then): paper 0, safe 1.")
    [line] = safe_summary([_safe_record(0)])
    assert "Stopped" not in line
