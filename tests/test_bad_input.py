"""The bad-input corpus (tests/bad_inputs/): every case fails with one clear located error.

Each case of `bad_inputs/expected.json` runs twice: through the Python API (the same
calls the CLI makes, expecting an `InputError` with the case's file, line and message)
and through the command line (exit code 2, `concretize: error: FILE:LINE: message` on
stderr, never a traceback).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from concretize import cli
from concretize.errors import InputError
from concretize.learning.candidates import read_candidates
from concretize.planning.grounding import ground
from concretize.strips.pddl_io import parse_domain, parse_problem
from concretize.strips.plans import read_plan
from concretize.traces.teacher import load_trace_dir

BAD = Path(__file__).resolve().parent / "bad_inputs"
TABLE = json.loads((BAD / "expected.json").read_text())
CASES = TABLE["cases"]


def _argv(case: dict, out: Path) -> list[str]:
    return [str(out) if a == "{out}" else a for a in case["argv"]]


def _run_api(argv: list[str]) -> None:
    """What the CLI does for `argv`, called directly (so that the error itself can be inspected)."""
    args = cli.build_parser().parse_args(argv)
    if args.command == "check":
        domain = parse_domain(args.domain)
        if args.problem:
            problem = parse_problem(args.problem, domain)
            if domain.has_action_costs and problem.metric:
                ground(domain, problem)  # the costs of the reachable actions
            if args.plan:
                read_plan(args.plan, domain, problem)
    elif args.command == "plan":
        read_candidates(args.candidates)
    elif args.command in ("remove", "traces"):
        args.func(args)  # the command checks its inputs itself, before it writes anything
    elif args.command == "learn":
        load_trace_dir(args.traces, parse_domain(args.domain) if args.domain else None)
    else:
        raise AssertionError(f"no API runner for {args.command}")


@pytest.fixture
def in_corpus(monkeypatch):
    """Run inside bad_inputs/ (the table's paths are relative to it)."""
    monkeypatch.chdir(BAD)


def _expected_prefix(case: dict) -> str:
    if case["file"] is None:
        return "concretize: error: "
    where = f"{case['file']}:{case['line']}" if case["line"] else case["file"]
    return f"concretize: error: {where}: "


def test_the_table_is_well_formed():
    assert TABLE["exit_code"] == 2
    assert len(CASES) >= 20
    ids = [c["id"] for c in CASES]
    assert len(ids) == len(set(ids))
    for c in CASES:
        assert set(c) == {"id", "argv", "file", "line", "message"}, c["id"]
        assert c["message"], c["id"]


def test_every_corpus_file_is_used():
    """Each malformed file and trace directory is the subject of some case."""
    used = {a for c in CASES for a in c["argv"]}
    inputs = [p for sub in ("domain", "problem", "plan", "remove") for p in (BAD / sub).iterdir()]
    inputs += [d for d in (BAD / "traces").iterdir() if d.name != "ok"]
    inputs += list((BAD / "demonstrations").iterdir())
    inputs += list((BAD / "candidates").iterdir())
    unused = sorted(str(p.relative_to(BAD)) for p in inputs if str(p.relative_to(BAD)) not in used)
    assert unused == []


def test_the_valid_bases_pass(in_corpus, tmp_path):
    """The corpus files are small edits of valid inputs, which themselves pass."""
    assert cli.main(["check", "ok/domain.pddl", "ok/problem.pddl", "--plan", "ok/plan.plan"]) == 0
    assert len(load_trace_dir("traces/ok")[1]) == 1
    assert cli.main(["learn", "--traces", "traces/ok", "--out", str(tmp_path / "learned")]) == 0
    out = tmp_path / "removed"
    assert cli.main(["remove", "--predicates", "free", "ok/domain.pddl", "ok/problem.pddl", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [".concretize.json", "domain.pddl", "problem.pddl"]


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_api_raises_a_located_input_error(case, in_corpus, tmp_path):
    out = tmp_path / "out"
    with pytest.raises(InputError) as info:
        _run_api(_argv(case, out))
    err = info.value
    assert case["message"] in err.message
    assert err.file == case["file"]
    assert err.line == case["line"]
    assert not out.exists()


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_cli_reports_one_line_and_exits_2(case, in_corpus, tmp_path, capsys):
    out = tmp_path / "out"
    code = cli.main(_argv(case, out))
    captured = capsys.readouterr()
    assert code == TABLE["exit_code"]
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(_expected_prefix(case)), lines[0]
    assert case["message"] in lines[0]
    assert "Traceback" not in captured.err + captured.out
    assert not out.exists()


def _one_per_kind() -> list[dict]:
    """The first case of each kind (domain, problem, plan, traces, remove, ...)."""
    seen: dict[str, dict] = {}
    for c in CASES:
        seen.setdefault(c["id"].split("/")[0], c)
    return list(seen.values())


@pytest.mark.slow
@pytest.mark.parametrize("case", _one_per_kind(), ids=lambda c: c["id"])
def test_the_installed_entry_point_in_a_subprocess(case, tmp_path):
    """The real process: `python -m concretize.cli`."""
    command = [sys.executable, "-m", "concretize.cli", *_argv(case, tmp_path / "out")]
    run = subprocess.run(command, cwd=BAD, capture_output=True, text=True, timeout=120)
    assert run.returncode == TABLE["exit_code"], run.stderr
    assert run.stderr.startswith(_expected_prefix(case)), run.stderr
    assert case["message"] in run.stderr
    assert "Traceback" not in run.stderr + run.stdout
