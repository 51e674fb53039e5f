"""`concretize learn` end to end: outputs, budgets, exit codes, the Python API."""

from __future__ import annotations

import json
import re

import pytest

import concretize
from concretize.cli import main
from concretize.data import data_path
from concretize.learning.candidates import read_candidates

PACKING = str(data_path("packing", "domain.pddl"))
PROBLEMS = [str(data_path("packing", "paper.pddl")), str(data_path("packing", "train2.pddl"))]


@pytest.fixture(scope="module")
def trace_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("traces")
    assert main(["traces", "--domain", PACKING, "--remove", "not_fragile", *PROBLEMS, "--out", str(out)]) == 0
    return out


def test_learn_writes_the_candidate_directory(trace_dir, tmp_path, capsys):
    out = tmp_path / "cand"
    assert main(["learn", "--traces", str(trace_dir), "--init-facts", "1", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "+ pre(stack): (pred_1 ?i2)" in printed
    manifest = json.loads((out / "manifest.json").read_text())
    assert len(manifest["candidates"]) == 5
    first = manifest["candidates"][0]
    assert {"domain", "weight", "edits", "init_facts", "diff"} <= set(first)
    assert set(first["init_facts"]) == {"paper", "train2"}
    stats = manifest["stats"]
    for key in ("method", "models_generated", "models_searched", "c3_calls", "seconds", "phases", "budgets"):
        assert key in stats
    assert stats["complete"] is True
    cs = read_candidates(out)  # the directory reads back, every domain re-parsed and validated
    assert len(cs.candidates) == 5
    assert sum(c.weight for c in cs.candidates) == pytest.approx(1.0)
    assert all(c.domain.has_predicate("pred_1") for c in cs.candidates)


def test_a_budget_gives_a_partial_result_and_exit_code_3(trace_dir, tmp_path):
    out = tmp_path / "cand"
    code = main(
        [
            "learn",
            "--traces",
            str(trace_dir),
            "--method",
            "bf",
            "--init-facts",
            "1",
            "--max-models",
            "3",
            "--out",
            str(out),
        ]
    )
    assert code == 3
    stats = json.loads((out / "manifest.json").read_text())["stats"]
    assert stats["complete"] is False and "budget" in stats["stop_reason"]
    # BF judges whole cost levels: M~ fits in the budget, the first level does not
    assert stats["models_searched"] == 1 < 3 < stats["model_space"]


def test_no_candidate_within_the_bounds_exits_1(trace_dir, tmp_path):
    # Without unknown start facts the packing traces need two edits; one is not enough.
    code = main(["learn", "--traces", str(trace_dir), "--max-changes", "1", "--out", str(tmp_path / "c")])
    assert code == 1


@pytest.mark.parametrize(
    "option,value,message",
    [
        ("--max-arity", "-1", "--max-arity must be at least 0"),
        ("--max-predicates", "0", "--max-predicates must be at least 1"),
        ("--max-changes", "0", "--max-changes must be at least 1"),
        ("--init-facts", "-2", "--init-facts must be at least 0"),
        ("--time-limit", "0", "--time-limit must be positive"),
        ("--max-models", "0", "--max-models must be at least 1"),
    ],
)
def test_settings_out_of_range_are_clear_errors(trace_dir, tmp_path, capsys, option, value, message):
    code = main(["learn", "--traces", str(trace_dir), option, value, "--out", str(tmp_path / "c")])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and "Traceback" not in err


def test_empty_trace_directory_is_a_clear_error(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["learn", "--traces", str(tmp_path / "empty"), "--out", str(tmp_path / "c")]) == 2
    assert "error" in capsys.readouterr().err


def test_python_api_mirrors_the_cli(trace_dir, tmp_path):
    result = concretize.learn(None, trace_dir, method="os", init_facts=1, out=tmp_path / "c")
    assert result.complete
    assert len(result.candidates) == 5
    assert (tmp_path / "c" / "manifest.json").exists()
    assert result.stats.fail_earlier_trace == 0


def test_memory_limit_is_a_budget(trace_dir, tmp_path):
    # Any Python process is above 1 MiB: the first check stops the search, partially.
    code = main(["learn", "--traces", str(trace_dir), "--memory-limit", "1", "--out", str(tmp_path / "c")])
    assert code == 3
    stats = json.loads((tmp_path / "c" / "manifest.json").read_text())["stats"]
    assert "memory limit" in stats["stop_reason"]


def test_learn_prints_the_candidates_of_highest_weight_and_where_the_rest_are(trace_dir, tmp_path, capsys):
    out = tmp_path / "cand"
    argv = ["learn", "--traces", str(trace_dir), "--init-facts", "1", "--out", str(out)]
    assert main([*argv, "--show", "2"]) == 0
    printed = capsys.readouterr().out
    assert printed.count("\ncandidate ") + printed.startswith("candidate ") == 2
    assert printed.startswith("candidate 1 (weight 0.200, 1 edits, candidate_01.pddl):\n")
    assert "candidate 2 (weight 0.200, 1 edits, candidate_02.pddl):\n" in printed
    assert (
        f"... 3 more candidate(s), each of weight <= 0.200: {out}/candidate_*.pddl and {out}/manifest.json "
        "(--show all prints every one)\n" in printed
    )
    assert main([*argv, "--show", "all", "--force"]) == 0
    printed = capsys.readouterr().out
    assert [line.split(" (")[0] for line in printed.splitlines() if line.startswith("candidate ")] == [
        f"candidate {k}" for k in range(1, 6)
    ]
    assert "more candidate(s)" not in printed


def test_show_takes_a_number_or_all(trace_dir, tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        main(["learn", "--traces", str(trace_dir), "--show", "some", "--out", str(tmp_path / "c")])
    assert info.value.code == 2
    assert "expected a number or 'all', got 'some'" in capsys.readouterr().err


def test_os_shows_the_candidates_that_fail_an_earlier_trace_with_less_weight(tmp_path, capsys):
    """What the README says beside the options table: OS can keep candidates that fail an earlier trace
    (the printer without `printed`, tests/test_learning.py), shows them, weighs them less, counts them."""
    from helpers import DOMAINS

    traces = tmp_path / "printer"
    problems = []
    for k, n in ((1, 3), (2, 2)):  # traces are read in the order of their names: printer-3 first, as t1
        problems.append(tmp_path / f"t{k}.pddl")
        problems[-1].write_text((DOMAINS / f"printer-{n}.pddl").read_text())
    argv = ["traces", "--domain", str(DOMAINS / "printer.pddl"), "--remove", "printed", *map(str, problems)]
    assert main([*argv, "--out", str(traces)]) == 0
    capsys.readouterr()
    argv = ["learn", "--traces", str(traces), "--method", "os", "--max-arity", "0", "--max-changes", "4"]
    assert main([*argv, "--out", str(tmp_path / "c")]) == 0
    out = capsys.readouterr().out
    blocks = out.split("candidate ")[1:]
    failing = [b for b in blocks if "    fails earlier trace(s): t1\n" in b]
    passing = [b for b in blocks if "fails earlier" not in b]
    assert len(failing) == 1 and len(passing) == 1
    weight = {b: float(b.split("weight ")[1].split(",")[0]) for b in blocks}
    assert weight[failing[0]] < weight[passing[0]]
    assert re.search(r"^  fail an earlier trace +1$", out, re.MULTILINE)
