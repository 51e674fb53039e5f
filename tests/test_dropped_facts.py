"""Start facts of removed predicates: `traces` reports and records what projection drops from each
start state and which of it the teacher's plan needs; `learn` reads that record, and a complete
search with no candidate says why (learning/diagnosis.py)."""

from __future__ import annotations

import json

import pytest

from concretize.cli import main
from concretize.data import data_path
from concretize.traces.dropped import DroppedFacts, NeededFact, init_facts_needed, read_record

from helpers import DOMAINS

RP = data_path("robot_packing")
TRAINING = [str(RP / f"train{k}.pddl") for k in range(1, 5)]


@pytest.fixture(scope="module")
def rp_traces(tmp_path_factory):
    out = tmp_path_factory.mktemp("rp") / "traces"
    argv = ["traces", "--domain", str(RP / "domain.pddl"), "--remove", "not_fragile", "--plans", str(RP)]
    assert main([*argv, *TRAINING, "--out", str(out)]) == 0
    return out


def test_traces_records_the_dropped_start_facts_and_what_the_plans_need(rp_traces):
    record = read_record(rp_traces)
    assert record["train1"] == DroppedFacts()
    assert record["train2"] == DroppedFacts(
        ("(not_fragile book)",), (NeededFact(3, "(drop book crate)", "(not_fragile book)"),)
    )
    assert record["train4"].facts == ("(not_fragile can)", "(not_fragile drill)")
    assert [n.step for n in record["train4"].needed] == [3, 5]
    assert init_facts_needed(record) == 2
    marker = json.loads((rp_traces / ".concretize.json").read_text())
    assert marker["removed"] == ["not_fragile"]
    assert marker["start_facts_dropped"]["train4"]["needed"][1] == {
        "step": 5,
        "action": "(drop_on can drill crate)",
        "fact": "(not_fragile can)",
    }


def test_traces_prints_the_dropped_facts_and_the_init_facts_that_cover_them(tmp_path, capsys):
    argv = ["traces", "--domain", str(RP / "domain.pddl"), "--remove", "not_fragile", "--plans", str(RP)]
    assert main([*argv, *TRAINING, "--out", str(tmp_path / "t")]) == 0
    out = capsys.readouterr().out
    assert (
        "    dropped 2 start fact(s) of removed predicates: (not_fragile can) (not_fragile drill); the plan needs 2 "
        "(step 3 (drop drill crate) needs (not_fragile drill), step 5 (drop_on can drill crate) needs "
        "(not_fragile can))\n" in out
    )
    assert "--init-facts 2 covers the ones the plans need" in out


@pytest.mark.slow  # a learn on the robot-packing traces: 20 s and more
def test_learn_says_which_trace_needs_more_start_facts(rp_traces, tmp_path, capsys):
    argv = ["learn", "--traces", str(rp_traces), "--init-facts", "1", "--max-arity", "1"]
    assert main([*argv, "--out", str(tmp_path / "c")]) == 1
    why = [line for line in capsys.readouterr().out.splitlines() if line.startswith("why: ")]
    assert why[0] == (
        "why: trace 'train4': M* explains it only with 2 start fact(s) of removed predicates that projection "
        "dropped (step 5, (drop_on can drill crate), needs (not_fragile can); the trace directory's record), and "
        "--init-facts 1 lets a model assume 1 per trace"
    )
    # other models explain each trace alone with one fact, as M* cannot train4
    assert why[1].startswith("why: each trace alone has a model within the bounds")
    assert why[1].endswith("but none explains 'train1', 'train2', 'train3', 'train4' together")
    assert why[-1] == (
        "why: to widen the search: --init-facts 2 (what M* needs), or --max-changes 8, --max-arity 2 or "
        "--max-predicates 3"
    )


def test_learn_names_the_trace_and_step_no_model_within_the_bounds_explains(tmp_path, capsys):
    traces = tmp_path / "coffee"
    argv = ["traces", "--domain", str(DOMAINS / "coffee.pddl"), "--remove", "clean"]
    assert main([*argv, str(DOMAINS / "coffee-1.pddl"), "--out", str(traces)]) == 0
    capsys.readouterr()
    assert main(["learn", "--traces", str(traces), "--max-changes", "1", "--out", str(tmp_path / "c")]) == 1
    why = [line for line in capsys.readouterr().out.splitlines() if line.startswith("why: ")]
    assert why == [
        "why: no model within the bounds (at most 1 edits, 2 new predicate(s) of arity <= 2, 0 unknown start "
        "fact(s) per trace) explains trace 'coffee-1' even alone: in M~ step 1, (wash c1), is not needed to reach "
        "the goal (C2, well-justification): a model must make some later step need it",
        "why: if a teacher did steps out of order: --reorder 1 judges a trace in an order of its steps M~ cannot "
        "tell from it (such orders, one exchange away: trace 'coffee-1' 1)",
        "why: to widen the search: --max-changes 3, --max-arity 3, --max-predicates 3 or --init-facts 1",
    ]


def test_a_trace_directory_without_a_record_reads_as_none(tmp_path):
    assert read_record(tmp_path) is None
