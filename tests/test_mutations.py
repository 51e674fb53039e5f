"""Property: mutated inputs never make a traceback or a hang, only a result or a one-line error.

Hypothesis mutates valid PDDL domains and problems, plans, trace directories and candidate
manifests (deleting, duplicating and swapping tokens and lines) and runs `check`, `learn`
(tiny budgets) and `plan` on them in this process. Whatever the mutation, the command
returns an exit code of the contract (0-3) and, when it fails, prints one line
`concretize: error: ...`; any other exception, or a run past HANG seconds, fails the test.
The examples are derandomised (the same every run) so that `make test` stays reproducible;
HYPOTHESIS_EXAMPLES=N runs more of them.
"""

from __future__ import annotations

import copy
import json
import os
import re
import shutil
import signal
from contextlib import contextmanager
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # 10-20 s: make test runs it, make test-fast does not
hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from concretize.cli import main  # noqa: E402
from concretize.outputs import sha256  # noqa: E402

BAD = Path(__file__).resolve().parent / "bad_inputs"
OK = BAD / "ok"
TRACES = BAD / "traces" / "ok"
HANG = 60  # seconds: far beyond any single run here (the budgets are 2 s)
EXAMPLES = int(os.environ.get("HYPOTHESIS_EXAMPLES", "60"))
FUZZ = settings(
    max_examples=EXAMPLES,
    derandomize=True,
    database=None,
    deadline=None,  # a loaded machine is slow, not hung: HANG catches hangs
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

SEEDS = {
    "domain": (OK / "domain.pddl").read_text(),
    "problem": (OK / "problem.pddl").read_text(),
    "plan": (OK / "plan.plan").read_text(),
    "costs-domain": (OK / "costs-domain.pddl").read_text(),
    "costs-problem": (OK / "costs-problem.pddl").read_text(),
}
TOKEN = re.compile(r"\(|\)|[^\s()]+")

# --- mutations --------------------------------------------------------------------------------

Mutation = tuple[str, str, int, int]  # (unit, operation, i, j)
mutations = st.lists(
    st.tuples(
        st.sampled_from(["token", "line"]),
        st.sampled_from(["delete", "duplicate", "swap"]),
        st.integers(min_value=0, max_value=10_000),
        st.integers(min_value=0, max_value=10_000),
    ),
    min_size=1,
    max_size=3,
)


def mutate(text: str, changes: list[Mutation]) -> str:
    """`text` with each change applied: a token or a line deleted, duplicated, or swapped with another."""
    for unit, operation, i, j in changes:
        # lines, or tokens with the text between them kept
        parts = text.split("\n") if unit == "line" else re.split(r"(\(|\)|[^\s()]+)", text)
        items = [k for k, p in enumerate(parts) if (p.strip() if unit == "line" else TOKEN.fullmatch(p))]
        if not items:
            continue
        a, b = items[i % len(items)], items[j % len(items)]
        if operation == "delete":
            parts[a] = ""
        elif operation == "duplicate":
            parts[a] = parts[a] + ("\n" if unit == "line" else " ") + parts[a]
        else:
            parts[a], parts[b] = parts[b], parts[a]
        text = ("\n" if unit == "line" else "").join(parts)
    return text


ODD_VALUES = [None, -1, 0, 10**30, 1.5, float("nan"), float("inf"), "", "x", "(p a)", [], [[]], {}, {"x": 1}, True]
json_changes = st.lists(
    st.tuples(st.integers(min_value=0, max_value=10_000), st.sampled_from([*range(len(ODD_VALUES)), "delete"])),
    min_size=1,
    max_size=3,
)


def mutate_json(value, changes: list[tuple[int, int | str]]):
    """`value` with the `i`-th node (in a walk of the tree) replaced by an odd value, or deleted from its parent."""
    for i, change in changes:
        nodes = _nodes(value)  # (parent, key) of every node but the root
        if not nodes:
            continue
        parent, key = nodes[i % len(nodes)]
        if change == "delete":
            del parent[key]
        else:
            parent[key] = copy.deepcopy(ODD_VALUES[change])  # never one shared list or dict in two places
    return value


def _nodes(value) -> list[tuple]:
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    return [node for k, child in items for node in [(value, k), *_nodes(child)]]


def test_the_mutations_do_what_they_say():
    text = "(a b)\n(c d)"
    assert mutate(text, [("token", "delete", 1, 0)]) == "( b)\n(c d)"
    assert mutate(text, [("token", "swap", 0, 2)]) == "ba ()\n(c d)"
    assert mutate(text, [("token", "duplicate", 0, 0)]) == "( (a b)\n(c d)"
    assert mutate(text, [("line", "swap", 0, 1)]) == "(c d)\n(a b)"
    assert mutate(text, [("line", "duplicate", 1, 0)]) == "(a b)\n(c d)\n(c d)"
    assert mutate(text, [("line", "delete", 0, 0)]) == "\n(c d)"
    assert mutate_json({"a": [1, 2], "b": 3}, [(1, 0)]) == {"a": [None, 2], "b": 3}
    assert mutate_json({"a": [1, 2], "b": 3}, [(0, "delete")]) == {"b": 3}


# --- running a command ------------------------------------------------------------------------


@contextmanager
def no_hang(seconds: int = HANG):
    def hung(signum, frame):
        raise TimeoutError(f"no result after {seconds} s: a hang")

    previous = signal.signal(signal.SIGALRM, hung)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def run(argv: list[str], capsys) -> tuple[int, str]:
    """The command's exit code and stderr; any exception but the command line's own fails the test."""
    capsys.readouterr()
    with no_hang():
        code = main(argv)
    err = capsys.readouterr().err
    assert code in (0, 1, 2, 3, 5), (code, err)  # 5: learn, a trace no model explains (a line done twice)
    assert "Traceback" not in err
    if code == 2:
        errors = [line for line in err.splitlines() if line.startswith("concretize: ")]
        assert len(errors) == 1 and errors[0].startswith("concretize: error: "), err
    return code, err


# --- the properties ---------------------------------------------------------------------------


@FUZZ
@given(which=st.sampled_from(["domain", "problem", "plan", "costs-domain", "costs-problem"]), changes=mutations)
def test_check_on_mutated_pddl_and_plans(tmp_path_factory, capsys, which, changes):
    d = tmp_path_factory.mktemp("check")
    costs = which.startswith("costs")
    files = {
        "domain": SEEDS["costs-domain" if costs else "domain"],
        "problem": SEEDS["costs-problem" if costs else "problem"],
        "plan": SEEDS["plan"],
    }
    files[which.removeprefix("costs-")] = mutate(SEEDS[which], changes)
    for name, text in files.items():
        (d / name).write_text(text)
    argv = ["check", str(d / "domain"), str(d / "problem")]
    run(argv if costs else [*argv, "--plan", str(d / "plan")], capsys)


@FUZZ
@given(which=st.sampled_from(["domain.pddl", "p1.pddl", "p1.plan"]), changes=mutations)
def test_learn_on_a_mutated_trace_directory(tmp_path_factory, capsys, which, changes):
    d = tmp_path_factory.mktemp("learn")
    traces = d / "traces"
    shutil.copytree(TRACES, traces)
    (traces / which).write_text(mutate((TRACES / which).read_text(), changes))
    argv = ["learn", "--traces", str(traces), "--out", str(d / "cand"), "--time-limit", "2", "--max-models", "50"]
    code, _ = run(argv, capsys)
    if code in (0, 1, 3):
        run(["plan", "--candidates", str(d / "cand"), "--problem", str(traces / "p1.pddl"), "--out",
             str(d / "x.plan"), "--time-limit", "2"], capsys)  # fmt: skip


@pytest.fixture(scope="module")
def learned(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("learned") / "cand"
    assert main(["learn", "--traces", str(TRACES), "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def packing(tmp_path_factory) -> Path:
    """Five packing candidates: new predicates, edits and start-state completions in the manifest."""
    from helpers import packing_cli_dir

    return packing_cli_dir(tmp_path_factory.mktemp("packing"))


@FUZZ
@given(changes=json_changes)
def test_plan_on_a_manifest_with_odd_values(tmp_path_factory, capsys, packing, changes):
    """Fields of the wrong type, out of range, non-finite or missing, anywhere in manifest.json."""
    d = tmp_path_factory.mktemp("manifest")
    cand = d / "cand"
    shutil.copytree(packing / "cand", cand)
    manifest = mutate_json(json.loads((cand / "manifest.json").read_text()), changes)
    (cand / "manifest.json").write_text(json.dumps(manifest))
    run(["plan", "--candidates", str(cand), "--problem", str(packing / "projected" / "demo.pddl"),
         "--out", str(d / "x.plan"), "--time-limit", "2"], capsys)  # fmt: skip


@FUZZ
@given(
    which=st.sampled_from(["manifest.json", "candidate_01.pddl", "incomplete.pddl", "problem"]),
    changes=mutations,
    digests_updated=st.booleans(),
)
def test_plan_on_a_mutated_candidate_directory(tmp_path_factory, capsys, learned, which, changes, digests_updated):
    """A mutated manifest, a mutated candidate file (with its digest updated or not: read or refused),
    or a mutated problem."""
    d = tmp_path_factory.mktemp("plan")
    cand = d / "cand"
    shutil.copytree(learned, cand)
    problem = d / "p1.pddl"
    shutil.copy(TRACES / "p1.pddl", problem)
    target = problem if which == "problem" else cand / which
    target.write_text(mutate(target.read_text(), changes))
    if digests_updated and which.endswith(".pddl") and which != "problem":
        manifest = json.loads((cand / "manifest.json").read_text())
        manifest["sha256"][which] = sha256(target.read_bytes())
        (cand / "manifest.json").write_text(json.dumps(manifest))
    run(["plan", "--candidates", str(cand), "--problem", str(problem), "--out", str(d / "x.plan"),
         "--time-limit", "2"], capsys)  # fmt: skip


# --- results files and manifests: valid mutations keep the answer, odd values are refused ------------------

RESULTS = BAD.parent / "fixtures" / "bench_results.jsonl"
FEW = settings(FUZZ, max_examples=max(1, EXAMPLES // 10))  # each example runs report or plan twice: seconds


def _table(path: Path) -> tuple[list[str], list[str]]:
    """What `report` would write as Table 1 and its summary, from the records of `path`."""
    from concretize.evaluation.report import summary, table1
    from concretize.evaluation.results import merge_results

    records = merge_results(path).records
    return table1(records)[0], summary(records)


results_edits = st.lists(
    st.sampled_from(["reverse", "duplicate", "blank", "no-final-newline", "spaces", "key-order", "crlf"]),
    min_size=1,
    max_size=4,
)


def edit_results(lines: list[str], edits: list[str]) -> str:
    """The records of `lines` rewritten in ways that keep their meaning (order, copies, blanks, JSON layout)."""
    end = "\n"
    for edit in edits:
        if edit == "reverse":
            lines = lines[::-1]
        elif edit == "duplicate":
            lines = [*lines, lines[0]]
        elif edit == "blank":
            lines = [lines[0], "", *lines[1:]]
        elif edit == "no-final-newline":
            end = ""
        elif edit == "spaces":
            lines = [json.dumps(json.loads(x), separators=(" ,  ", " :  ")) if x.strip() else x for x in lines]
        elif edit == "key-order":
            lines = [json.dumps(dict(reversed(json.loads(x).items()))) if x.strip() else x for x in lines]
        elif edit == "crlf":
            lines = [x + "\r" for x in lines]
    return "\n".join(lines) + end


@FUZZ
@given(edits=results_edits)
def test_a_results_file_rewritten_without_changing_its_records_gives_the_same_table(tmp_path_factory, edits):
    d = tmp_path_factory.mktemp("results")
    edited = d / "r.jsonl"
    edited.write_text(edit_results(RESULTS.read_text().splitlines(), edits))
    assert _table(edited) == _table(RESULTS)


@FEW
@given(changes=json_changes)
def test_report_on_a_results_record_with_odd_values(tmp_path_factory, capsys, changes):
    """An odd value anywhere in a record: the record is rejected with a warning, or read; never a traceback."""
    d = tmp_path_factory.mktemp("odd-results")
    records = [json.loads(x) for x in RESULTS.read_text().splitlines()]
    records = mutate_json(records, changes)
    results = d / "r.jsonl"
    results.write_text("".join(json.dumps(r) + "\n" for r in records))
    capsys.readouterr()
    with no_hang():
        code = main(["report", str(results), "--out", str(d / "out")])
    err = capsys.readouterr().err.splitlines()
    assert code in (0, 2)
    # a warning per record left out, then (when none is left) one error
    assert all(line.startswith("concretize: warning: ") for line in err[: len(err) - (code == 2)]), err
    assert code == 0 or err[-1].startswith("concretize: error: "), err


def _plan_answer(cand: Path, problem: Path, out: Path, capsys) -> tuple[str, float]:
    code, _ = run(["plan", "--candidates", str(cand), "--problem", str(problem), "--out", str(out),
                   "--time-limit", "20"], capsys)  # fmt: skip
    assert code == 0
    return out.read_text(), json.loads(out.with_name(out.name + ".json").read_text())["probability"]


@FEW
@given(
    scale=st.sampled_from([1e-300, 1e-3, 7, 1e300, 10**30]),
    support=st.sampled_from([None, 1, 3, 10**40]),
    pretty=st.booleans(),
)
def test_a_manifest_with_weights_scaled_alike_gives_the_same_plan(tmp_path_factory, capsys, packing, scale, support,
                                                                  pretty):  # fmt: skip
    """The weights (and supports) of every candidate multiplied by one factor, the JSON laid out anew: the
    same plan at the same probability (weights near the float range were summed to infinity)."""
    d = tmp_path_factory.mktemp("scaled")
    cand = d / "cand"
    shutil.copytree(packing / "cand", cand)
    manifest = json.loads((cand / "manifest.json").read_text())
    for c in manifest["candidates"]:
        c["weight"] = c["weight"] * scale
        if support is not None:
            c["support"] = c["support"] * support
    (cand / "manifest.json").write_text(json.dumps(manifest, indent=3 if pretty else None))
    problem = packing / "projected" / "demo.pddl"
    assert _plan_answer(cand, problem, d / "x.plan", capsys) == _plan_answer(
        packing / "cand", problem, d / "y.plan", capsys
    )
