"""Table 1's model and candidate counts (docs/results/table1.csv, the paper suite's committed run) are what the code
finds today on the rows SS and OS learn in under a second and a half: the table is a claim, not a record of the past.

548ea00 (a budget fix) made the model test find its completions' atoms before it needed them; atoms get their bits
as they are found, the bits decide which missing atom a failure names and so SS's order: packing-all-1's SS
searched 277 models instead of Table 1's 281 (the same candidate), and nothing failed.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from concretize.api import learn
from concretize.evaluation.configs import configuration, instances
from concretize.planning.backends import BuiltinPlanner
from concretize.traces.teacher import teacher_traces

TABLE = Path(__file__).resolve().parents[1] / "docs" / "results" / "table1.csv"
FAST = 1.5  # seconds of the committed run, SS and OS


def fast_rows() -> list[dict]:
    with TABLE.open() as f:
        rows = [r for r in csv.DictReader(f) if r["source"] == "ours"]
    timed = [r for r in rows if all(r[f"Time {m}"] not in ("", "-") for m in ("SS", "OS"))]
    return [r for r in timed if max(float(r["Time SS"]), float(r["Time OS"])) < FAST]


@pytest.mark.parametrize("row", fast_rows(), ids=lambda r: r["config"])
def test_table1_counts_are_what_ss_and_os_find(row):
    config = configuration(row["config"])
    planner = BuiltinPlanner()
    incomplete, traces = teacher_traces(config.complete, frozenset(config.removed), instances(config, planner).traces,
                                        planner)  # fmt: skip
    assert len(traces) == int(row["#T"])
    for method in ("ss", "os"):
        result = learn(incomplete, traces, config.settings(method))
        found = (result.stats.models_searched, len(result.candidates))
        assert found == (int(row[f"Models {method.upper()}"]), int(row[f"Cand. {method.upper()}"])), method


def test_the_fast_rows_include_packing_all_1():
    assert "packing-all-1" in {r["config"] for r in fast_rows()} and len(fast_rows()) >= 15
