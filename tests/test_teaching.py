"""The teaching curve in the benchmark harness: the record, and its table and figure in the report."""

from __future__ import annotations

import json
from itertools import islice
from pathlib import Path

import pytest

from concretize.errors import InputError
from concretize.evaluation.configs import Configuration, configuration
from concretize.evaluation.generators import problem_stream
from concretize.evaluation.report import teaching, write_report
from concretize.evaluation.results import append_record, record_problem
from concretize.evaluation.teaching import MAX_REPEATS, generated_pool, teaching_curve
from concretize.traces.projection import project_domain

# Rovers without `calibrated`, two traces like rovers-cal's first two: 18 candidates after the first.
TINY = Configuration("tiny-cal", "rovers", ("calibrated",), seed=1, traces=2, tests=1, max_arity=2,
                     max_changes=3, trace_kinds=("image2", "cameras"))  # fmt: skip


@pytest.fixture(scope="module")
def record():
    return teaching_curve(TINY, time_limit=60, pool_size=4)


@pytest.mark.slow
def test_every_field_of_the_teaching_record_is_in_its_schema(record):
    from concretize.evaluation.records import unknown_fields
    from concretize.evaluation.results import record_problem

    assert unknown_fields(record, teaching=True) == [] and record_problem(record) is None
    assert "curve_own" in unknown_fields(record)  # not a field of a pair's record


@pytest.mark.slow
def test_the_teaching_record(record):
    r = record
    assert r["method"] == "teach" and r["status"] == "ok" and r["traces"] == 2 and r["pool"] == 4
    assert r["planner"] == "builtin"
    assert len(r["curve_own"]) == 2 and r["curve_own"][-1] == r["final_candidates"]
    # Both curves start from the configuration's first trace.
    assert r["curve_suggested"][0] == r["curve_own"][0] > r["final_candidates"]
    assert r["traces_to_final_own"] == 2
    # One suggested trace at most (as many traces as the configuration has), picked from the pool.
    [pick] = r["picks"]
    assert pick["candidates_before"] == r["curve_suggested"][0]
    assert pick["candidates_after"] == r["curve_suggested"][1]
    assert pick["verdict"] != "useless"
    # M* is a candidate: learning from its demonstration leaves what the score predicted for it.
    best, worst = pick["predicted_for_m_star"]
    assert best <= pick["candidates_after"] <= worst
    reached = r["traces_to_final_suggested"]
    assert reached is None or reached == len(r["curve_suggested"])
    assert record_problem(r) is None  # a complete results record: bench keeps it, report reads it


@pytest.mark.slow
def test_report_writes_the_teaching_table_and_figure(record, tmp_path):
    results = tmp_path / "r.jsonl"
    fixture = Path(__file__).resolve().parent / "fixtures" / "bench_results.jsonl"
    results.write_text(fixture.read_text())
    append_record(results, {**record, "domain": "rovers"})
    written = write_report(results, tmp_path / "out")
    names = sorted(p.name for p in written)
    assert "teaching.png" in names and "teaching.md" in names
    assert (tmp_path / "out" / "teaching.png").stat().st_size > 10_000
    md = (tmp_path / "out" / "teaching.md").read_text()
    assert "| tiny-cal | 2 |" in md
    # Table 1 is unchanged by the teaching record.
    assert "tiny-cal" not in (tmp_path / "out" / "table1.md").read_text()
    # A results file of teaching curves only gives the teaching files only.
    alone = tmp_path / "teach.jsonl"
    append_record(alone, record)
    assert sorted(p.name for p in write_report(alone, tmp_path / "alone")) == ["teaching.md", "teaching.png"]


@pytest.mark.parametrize(
    ("fields", "verdict"),
    [
        ({"traces": 4, "traces_to_final_own": 3, "traces_to_final_suggested": 2}, "met: 2 of 4 traces"),
        ({"traces": 2, "traces_to_final_own": 1, "traces_to_final_suggested": 1}, "already gives the final set"),
        ({"traces": 3, "traces_to_final_own": 2, "traces_to_final_suggested": 2}, "leaves no suggested trace"),
        (
            {"traces": 3, "traces_to_final_own": 2, "traces_to_final_suggested": None, "picks": [{"verdict": "useless"}]},  # noqa: E501
            "every pool problem was useless",
        ),
        ({"traces": 3, "traces_to_final_own": 2, "traces_to_final_suggested": None}, "split less than the own traces"),
        (
            {"traces": 3, "traces_to_final_own": 2, "traces_to_final_suggested": None,
             "stopped": {"traces": 1, "candidates": 1, "m_star_candidate": False}},
            "after 1 trace every pool problem was useless for the 1 candidate (M* not among them)",
        ),
    ],
)
def test_teaching_verdicts(fields, verdict):
    r = {
        "config": "x", "domain": "rovers", "n_removed": 1, "method": "teach", "status": "ok", "final_candidates": 2,
        "curve_own": [5, 2], "curve_suggested": [5, 3], "picks": [], **fields,
    }  # fmt: skip
    [_, _, row] = teaching([json.loads(json.dumps(r))])
    assert verdict in row


@pytest.mark.slow
def test_the_time_limit_bounds_the_whole_curve_and_keeps_what_was_done(monkeypatch):
    """A ranking that runs out of time ends the curve as a timeout record, with the own curve already learned."""
    import concretize.teaching.suggest as module

    real_suggest = module.suggest
    monkeypatch.setattr(module, "suggest", lambda cs, pool, **kw: real_suggest(cs, pool, **{**kw, "time_limit": 1e-9}))
    r = teaching_curve(TINY, time_limit=60, pool_size=4)
    assert r["status"] == "timeout"
    assert r["reason"] == "the time limit of 60 s ran out ranking the pool for trace 2 (4 of 4 problems unscored)"
    assert r["curve_own"][-1] == r["final_candidates"] and r["curve_suggested"] == r["curve_own"][:1]
    assert r["picks"] == []
    assert record_problem(r) is None  # a valid timeout record
    [_, _, row] = teaching([r])
    assert "no curve (timeout: the time limit of 60 s ran out ranking the pool for trace 2" in row


def test_a_generator_with_fewer_distinct_problems_than_asked_gives_them_all():
    """Packing has a few dozen distinct problems: a pool of 500 stops at all of them (it used to loop forever)."""

    config = configuration("packing-fragile")
    incomplete = project_domain(config.complete, frozenset(config.removed))
    everything = generated_pool("packing", incomplete, 500, 0)
    keys = {(p.objects, p.init, p.goal) for _, p, _ in everything}
    assert len(keys) == len(everything) < 500
    # Every distinct problem the stream makes in many more draws than MAX_REPEATS is in the pool.
    drawn = {(p.objects, p.init, p.goal) for _, p in islice(problem_stream("packing", 0), 20 * MAX_REPEATS)}
    assert drawn == keys
    # Excluding them all leaves nothing to draw: a clear error, not a hang.
    with pytest.raises(InputError, match="drew no problem that is not already a trace or a test problem"):
        generated_pool("packing", incomplete, 5, 0, exclude=keys)
