"""README.md as a test: every fenced block runs as written and prints what the README says beside it.

The `sh` and `python` blocks run in README order in one temporary directory, as a reader
following the README from the repository root would: the repository's `src/` is linked
there (the blocks read the embedded data through it), and the installed `concretize`
(the one beside the Python running the tests) is first on PATH. Each block must match
exactly one expectation in `EXPECTATIONS` (by a line it contains); a new block without one
fails `test_every_block_has_an_expectation`, and a block that cannot run here is listed
with its reason (`not_run`). Each check names the README sentences it holds the program to
(`claims`, compared with whitespace collapsed), so changing a figure in the prose without
changing the test fails too. No timing is asserted: timings belong in benchmarks/.
"""

from __future__ import annotations

import ast
import csv
import io
import json
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # it runs every README block: make test runs it, make test-fast does not

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
LINKED = ("src", "tests")  # the repository paths the blocks read, linked into the run directory
D = "src/concretize/data/robot_packing"


@dataclass(frozen=True)
class Block:
    lang: str
    text: str
    line: int  # of the opening fence


@dataclass(frozen=True)
class Expectation:
    name: str
    marker: str  # a string only this block contains
    not_run: str = ""  # why the block is not run here ("" = it runs)


@dataclass
class Ran:
    returncode: int
    stdout: str
    stderr: str


EXPECTATIONS = [
    Expectation(
        "quick-start",
        "make test",
        not_run="`make test` is this test suite (CI's command) and `make demo` may build .venv; "
        "the Makefile recipes are checked instead, and `concretize demo` runs in tests/test_demo.py",
    ),
    Expectation("trace-directory", "DIR/NAME.plan", not_run="a listing of files, not commands"),
    Expectation("learn-packing", "concretize learn --traces traces/"),
    Expectation("learn-python", "concretize.learn(None"),
    Expectation("compare-packing", "concretize compare --true-domain"),
    Expectation("demo-visual", "concretize demo --visual"),
    Expectation("robot-packing-by-hand", "--out rp-traces/"),
    Expectation("robust-planning", "concretize plan --candidates"),
    Expectation("robust-python", "api.robust_plan("),
    Expectation("safe-keys", "--out keys-paper.plan"),
    Expectation("suggest-coffee", "concretize suggest --candidates coffee-candidates/"),
    Expectation("suggest-python", "concretize.suggest("),
    Expectation(
        "reproduce",
        "make bench-quick",
        not_run="`bench-quick` takes minutes and is a CI step of its own (.ci/run), `bench-paper` takes hours; "
        "the Makefile recipes and the suites' settings are checked instead",
    ),
    Expectation(
        "bench-paper-recipe",
        "concretize report results/paper.jsonl",
        not_run="hours (the full paper suite); checked to be `make bench-paper`'s recipe",
    ),
    Expectation(
        "ray-cluster",
        "--executor ray --address auto",
        not_run="needs a Ray cluster (and hours); tests/test_executors.py runs the Ray executor on a local "
        "instance, killed and resumed, and compares its records with the local executor's",
    ),
    Expectation(
        "job-array",
        "#SBATCH --array",
        not_run="needs a SLURM cluster (and hours); the block after it runs --shard and the merging report here, "
        "and tests/test_executors.py checks that three shards make the unsharded report",
    ),
    Expectation("shards", "--shard 1/2 --results shards/1.jsonl"),
    Expectation("foreign", "--suite foreign --only ferry-on satellite-power"),
]


def readme_blocks() -> list[Block]:
    """The fenced blocks of README.md: language, text and line of the opening fence."""
    blocks, lang, start, body = [], None, 0, []
    for number, line in enumerate(README.read_text().splitlines(), start=1):
        if lang is None and line.startswith("```"):
            lang, start, body = line[3:].strip(), number, []
        elif lang is not None and line.strip() == "```":
            blocks.append(Block(lang, "\n".join(body) + "\n", start))
            lang = None
        elif lang is not None:
            body.append(line)
    assert lang is None, f"README.md:{start}: unclosed code block"
    return blocks


def matches(expectation: Expectation, blocks: list[Block]) -> list[Block]:
    return [b for b in blocks if expectation.marker in b.text]


def claims(*sentences: str) -> None:
    """Each sentence is in the README (whitespace collapsed): the figure checked is the one stated."""
    text = " ".join(README.read_text().split())
    for sentence in sentences:
        assert " ".join(sentence.split()) in text, f"README.md no longer says: {sentence}"


def block_of(name: str) -> Block:
    [expectation] = [e for e in EXPECTATIONS if e.name == name]
    [block] = matches(expectation, readme_blocks())
    return block


class Session:
    """The run directory, where the README's blocks ran in order, and what each printed."""

    def __init__(self, directory: Path) -> None:
        self.dir = directory
        bin_dir = Path(sys.executable).parent
        assert (bin_dir / "concretize").exists(), f"no concretize beside {sys.executable}: install the package"
        self.env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}", "MPLBACKEND": "Agg"}
        self.ran: dict[str, Ran] = {}

    def sh(self, script: str) -> Ran:
        done = subprocess.run(
            ["bash", "-e", "-o", "pipefail", "-c", script],
            cwd=self.dir,
            env=self.env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        return Ran(done.returncode, done.stdout, done.stderr)

    def python(self, code: str) -> Ran:
        done = subprocess.run(
            [sys.executable, "-c", code], cwd=self.dir, env=self.env, capture_output=True, text=True, timeout=600
        )
        return Ran(done.returncode, done.stdout, done.stderr)

    def result(self, name: str) -> Ran:
        ran = self.ran[name]
        assert ran.returncode == 0, f"the README's {name} block failed:\n{ran.stdout}\n{ran.stderr}"
        return ran


@pytest.fixture(scope="module")
def session(tmp_path_factory) -> Session:
    s = Session(tmp_path_factory.mktemp("readme"))
    for name in LINKED:
        (s.dir / name).symlink_to(ROOT / name, target_is_directory=True)
    blocks = readme_blocks()
    for block in blocks:
        found = [e for e in EXPECTATIONS if e.marker in block.text]
        if len(found) != 1 or found[0].not_run:
            continue  # test_every_block_has_an_expectation reports the unmatched ones
        run = {"sh": s.sh, "python": s.python}[block.lang]
        s.ran[found[0].name] = run(block.text)
    return s


def candidates_printed(stdout: str) -> int:
    return len(re.findall(r"^candidate \d+ \(weight", stdout, re.MULTILINE))


# --- coverage ---------------------------------------------------------------------------------


@pytest.mark.consistency
def test_every_block_has_an_expectation():
    blocks = readme_blocks()
    for block in blocks:
        found = [e.name for e in EXPECTATIONS if e.marker in block.text]
        assert len(found) == 1, (
            f"README.md:{block.line}: a ```{block.lang} block matched by {found or 'no expectation'}; "
            "give every block exactly one expectation in tests/test_readme.py (or list it as not run, with the reason)"
        )
        assert block.lang in ("sh", "python", "text"), f"README.md:{block.line}: unknown block language {block.lang!r}"
        expectation = next(e for e in EXPECTATIONS if e.marker in block.text)
        if block.lang == "text":
            assert expectation.not_run, f"README.md:{block.line}: a text block is not run; say why"
    for e in EXPECTATIONS:
        assert len(matches(e, blocks)) == 1, f"expectation {e.name} matches {len(matches(e, blocks))} README blocks"


# --- Quick start ------------------------------------------------------------------------------


def ci_commands() -> str:
    """The lines of .ci/run that are not comments."""
    lines = (ROOT / ".ci" / "run").read_text().splitlines()
    return "\n".join(line for line in lines if not line.lstrip().startswith("#"))


def make_dry_run(target: str) -> str:
    done = subprocess.run(
        ["make", "-n", "--no-print-directory", "-C", str(ROOT), target], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.mark.consistency
def test_quick_start_commands_are_what_the_readme_says():
    block = block_of("quick-start")
    assert "make demo" in block.text
    claims(
        "make demo    # runs `concretize demo` on the embedded packing example",
        "make test    # runs ruff and the test suite (this is what CI runs)",
        "After `make demo` the tool is at `.venv/bin/concretize`",
    )
    assert ".venv/bin/concretize demo" in make_dry_run("demo")
    test_recipe = make_dry_run("test")
    assert ".venv/bin/ruff check src tests benchmarks" in test_recipe
    [pytest_line] = [line for line in test_recipe.splitlines() if ".venv/bin/pytest" in line]
    assert " -m " not in pytest_line and " -k " not in pytest_line  # every test: parallel, never fewer
    assert " -n 2 " in pytest_line  # pytest-xdist, one worker per core of CI's 2-core machine
    assert re.search(r"\bmake test\b", ci_commands())
    claims("make test-fast    # the same without the tests marked slow, for the edit-test loop")
    fast_recipe = make_dry_run("test-fast")
    assert ".venv/bin/ruff check src tests benchmarks" in fast_recipe
    assert '.venv/bin/pytest -m "not slow"' in fast_recipe


# --- Trace directories and learning -----------------------------------------------------------


def test_learning_candidate_models(session):
    ran = session.result("learn-packing")
    claims(
        "On the demo problem the 5 candidates learned above and their 5 safe completions",
        "It prints the candidates of highest weight (10, or `--show N`; `--show all` prints every one) "
        "as diffs against M~ (`+ pre(stack): (pred_1 ?i2)`)",
        "`traces` prints `the plan needs 1 (step 5 (stack i2 i1 b2) needs (not_fragile i1))` and "
        "`--init-facts 1 covers the ones the plans need`, the value the `learn` command below uses.",
    )
    assert "paper: 8 steps, cost 8 (solved in M*)" in ran.stdout
    assert "the plan needs 1 (step 5 (stack i2 i1 b2) needs (not_fragile i1))" in ran.stdout
    assert "--init-facts 1 covers the ones the plans need" in ran.stdout
    marker = json.loads((session.dir / "traces" / ".concretize.json").read_text())
    assert marker["start_facts_dropped"]["train2"]["facts"] == ["(not_fragile cup)"]
    assert candidates_printed(ran.stdout) == 5
    assert "    + pre(stack): (pred_1 ?i2)\n" in ran.stdout
    assert re.search(r"^  candidates +5$", ran.stdout, re.MULTILINE)
    assert re.search(r"^  complete +yes$", ran.stdout, re.MULTILINE)
    out = session.dir / "candidates"
    assert sorted(p.name for p in out.iterdir()) == [
        ".concretize.json",
        *(f"candidate_{k:02d}.pddl" for k in range(1, 6)),
        "incomplete.pddl",
        "manifest.json",
        *(f"safe_candidate_{k:02d}.pddl" for k in range(1, 6)),
    ]
    claims("`safe_candidate_NN.pddl`, its safe completion, where that adds something")
    assert ran.stdout.count("contexts (1, in safe_candidate_0") == 5
    assert "    contexts (1, in safe_candidate_01.pddl): pre(stack): (not (= ?i1 ?i2))\n" in ran.stdout
    claims(
        "`manifest.json` with `candidates` (`domain`, `weight`, `cost`, `new_predicates`, `edits`, `init_facts`, "
        "`diff`, `failed_traces`) and `stats` (`method`, `models_generated`, `models_searched`, `c3_calls`, "
        "`seconds`, time per phase, budgets, `complete`)"
    )
    manifest = json.loads((out / "manifest.json").read_text())
    fields = {"domain", "weight", "cost", "new_predicates", "edits", "init_facts", "diff", "failed_traces"}
    assert all(fields <= set(c) for c in manifest["candidates"])
    stats = {"method", "models_generated", "models_searched", "c3_calls", "seconds", "phases", "budgets", "complete"}
    assert stats <= set(manifest["stats"])


def test_the_trace_directory_listing(session):
    session.result("learn-packing")
    listed = [line.split()[0] for line in block_of("trace-directory").text.splitlines()]
    assert listed == ["DIR/domain.pddl", "DIR/NAME.pddl", "DIR/NAME.plan"]
    traces = session.dir / "traces"
    names = [".concretize.json", "domain.pddl", "paper.pddl", "paper.plan", "train2.pddl", "train2.plan"]
    assert sorted(p.name for p in traces.iterdir()) == names
    claims("`concretize` writes a final `; cost = N (unit cost)` line")
    assert (traces / "paper.plan").read_text().splitlines()[-1] == "; cost = 8 (unit cost)"


def test_learning_from_python_gives_the_same_candidates(session):
    cli = session.result("learn-packing").stdout
    ran = session.result("learn-python")
    claims("The same from Python:")
    lines = ran.stdout.splitlines()
    diffs = [line for line in cli.splitlines() if line.startswith("    + ")]
    assert len(lines) == 6
    assert all(line.startswith("0.2 ['+ predicate ") for line in lines[:5])
    assert [d.strip() for d in diffs] == [d for line in lines[:5] for d in ast.literal_eval(line.split(" ", 1)[1])]
    searched = re.search(r"^  models searched +([\d,]+)$", cli, re.MULTILINE).group(1).replace(",", "")
    assert lines[5] == f"{searched} True"


def test_comparing_with_the_true_model(session):
    ran = session.result("compare-packing")
    claims(
        "Of the 5 candidates above, 1 is equal to M* (`+ pre(stack): (pred_1 ?i2)`) and 4 are other "
        "(`5 candidate(s): 1 equal, 0 sub-model, 0 super-model, 4 other`).",
        "`concretize.learning.compare.compare_models(true_domain, incomplete, candidate)`",
    )
    assert ran.stdout.endswith("5 candidate(s): 1 equal, 0 sub-model, 0 super-model, 4 other\n")
    learned = session.result("learn-packing").stdout
    equal = re.search(r"^candidate (\d+) \(candidate_\d+\.pddl, weight [0-9.]+\): equal$", ran.stdout, re.MULTILINE)
    block = learned.split(f"candidate {equal.group(1)} (weight", 1)[1].split("\ncandidate ", 1)[0]
    assert "+ pre(stack): (pred_1 ?i2)" in block


# --- The robot packing scenario ---------------------------------------------------------------


def test_robot_packing_demo(session):
    ran = session.result("demo-visual")
    lines = ran.stdout.splitlines()
    claims(
        "concretize demo --visual --out docs/     # prints the two plans and the paths it wrote",
        "The builtin planner drops the tin into the box, grasps the cup horizontally and drops it onto the tin: "
        "in M* that drop is not applicable (`(not_fragile cup)`) and the cup stays in the gripper.",
        "The robust plan drops the tin and places the cup on it (cost 7, the optimum of M*).",
        "over the candidate worlds the robust plan succeeds where the tin is sturdy (P = 0.50), "
        "the default only where both are (P = 0.25).",
    )
    assert "4 teacher traces, 1 candidate model(s)" in lines[1]
    assert lines[2] == (
        "Default plan (optimal in M~, P = 0.25 over the candidate worlds), cost 5: (open_box box1) "
        "(horizontal_grasp tin) (drop tin box1) (horizontal_grasp cup) (drop_on cup tin box1)"
    )
    assert lines[3] == "  in M*: goal NOT reached; step 5 (drop_on cup tin box1) violates (not_fragile cup)"
    assert lines[4] == (
        "Robust plan (P = 0.50 over the candidate worlds), cost 7: (open_box box1) (horizontal_grasp tin) "
        "(drop tin box1) (vertical_grasp cup) (place_on cup tin box1)"
    )
    assert lines[5] == "  in M*: goal reached"
    assert lines[6:] == ["wrote docs/robot_packing.png", "wrote docs/robot_packing.gif"]
    assert (session.dir / "docs" / "robot_packing.png").stat().st_size > 0
    optimum = session.sh(f"concretize solve {D}/domain.pddl {D}/scenario.pddl")
    assert optimum.stdout.splitlines()[-1] == "; cost = 7 (general cost)"
    claims("![default plan above, robust plan below, both executed in M*](docs/robot_packing.png)")


def test_robot_packing_default_plans_of_both_planners():
    """Both orders of dropping cost 5 in M~ and fail in M*; the builtin drops the tin first, FD the cup."""
    from concretize.demos.robot_packing import REMOVED, complete_domain, embedded_problem, incomplete_domain
    from concretize.planning.backends import Instance, make_planner
    from concretize.planning.plan_evaluation import evaluate_plan
    from concretize.traces.projection import project_problem

    claims(
        "In M~ the plans that drop both items, the cup first or the tin first, cost 5 and are optimal; both fail "
        "in M*, and which one is printed is the planner's tie-break.",
        "(`--planner fd` drops the cup first, as the paper's robot does; in M* that drop fails and, under "
        "generous execution, the rest of the plan is stuck with the cup in the gripper.)",
    )
    complete = complete_domain()
    problem = embedded_problem("scenario", complete)
    first_dropped = {}
    for name in ("builtin", "fd"):
        found = make_planner(name).solve(Instance(incomplete_domain(), project_problem(problem, REMOVED))).answer()
        assert found.cost == 5
        first_dropped[name] = next(args[0] for op, args in found.steps if op in ("drop", "drop_on"))
        judged = evaluate_plan(complete, problem, found.plan)
        assert not judged.success_ge and judged.unmet == ("(not_fragile cup)",)
        assert found.plan.steps[judged.failed_step - 1][1][0] == "cup"
    assert first_dropped == {"builtin": "tin", "fd": "cup"}


def robot_packing_candidates(session: Session) -> Path:
    ran = session.result("robot-packing-by-hand")
    claims(
        "with `--method ss --init-facts 2 --max-arity 1`; the one candidate is M*'s constraint up to renaming.",
        "`--plans $D` takes the teacher's plan of each problem from `$D/NAME.plan`.",
    )
    for line in (
        "train1: 3 steps, cost 5 (given, optimal in M*)",
        "train2: 5 steps, cost 7 (given, optimal in M*)",
        "train3: 8 steps, cost 12 (given, optimal in M*)",
        "train4: 7 steps, cost 10 (given, optimal in M*)",
    ):
        assert line in ran.stdout
    assert candidates_printed(ran.stdout) == 1
    return session.dir / "rp-candidates"


def test_robot_packing_by_hand_finds_the_true_constraint(session):
    from concretize.strips.pddl_io import parse_domain

    out = robot_packing_candidates(session)
    complete = parse_domain(ROOT / D / "domain.pddl")
    [learned] = [parse_domain(p) for p in sorted(out.glob("candidate_*.pddl"))]
    [new] = [p for p in learned.predicates if not complete.has_predicate(p.name)]
    assert [p.types for p in new.parameters] == [("item",)]

    def uses(domain, predicate):
        parts = {"pre": lambda op: op.pre, "add": lambda op: op.add, "del": lambda op: op.delete}
        return {
            (op.name, part, a.args)
            for op in domain.operators
            for part, atoms in parts.items()
            for a in atoms(op)
            if a.predicate == predicate
        }

    assert uses(learned, new.name) == uses(complete, "not_fragile")
    assert {("drop", "pre", ("?i",)), ("place_on", "pre", ("?j",))} <= uses(complete, "not_fragile")


@pytest.mark.slow
def test_robot_packing_needs_two_start_facts_and_unary_predicates(session):
    """`learn` with --init-facts 1 (a complete search with no candidate) and with the default --max-arity 2:
    the slowest README check, about 20 s of CPU time."""
    robot_packing_candidates(session)
    claims(
        "with `--init-facts 1` no model explains all four traces (`learn` exits 1).",
        "With the default `--max-arity 2` the search also finds 40 binary look-alikes (41 candidates).",
    )
    one = session.sh("concretize learn --traces rp-traces/ --init-facts 1 --max-arity 1 --out rp-one/")
    assert one.returncode == 1, one.stderr
    assert re.search(r"^  candidates +0$", one.stdout, re.MULTILINE)
    assert re.search(r"^  complete +yes$", one.stdout, re.MULTILINE)
    assert "why: trace 'train4': M* explains it only with 2 start fact(s) of removed predicates" in one.stdout
    binary = session.sh("concretize learn --traces rp-traces/ --init-facts 2 --show all --out rp-binary/")
    assert binary.returncode == 0, binary.stderr
    assert candidates_printed(binary.stdout) == 41
    manifest = json.loads((session.dir / "rp-binary" / "manifest.json").read_text())
    assert sorted(len(p["types"]) for c in manifest["candidates"] for p in c["new_predicates"]) == [1] + [2] * 40


def test_robot_packing_resolved_traces_are_other_optimal_plans(session):
    robot_packing_candidates(session)
    claims(
        "the builtin planner's optimal plans for `train3` and `train4` are other optimal plans than the teacher's: "
        "from those, the same `learn` finds 3 candidates, and the robust plan over them for `scenario.pddl` "
        "fails in M*.",
        "(`--planner fd` returns yet another optimal plan for `train3`, and 1 candidate.)",
    )
    problems = " ".join(f"{D}/train{k}.pddl" for k in range(1, 5))
    for planner, differ, count in (("builtin", ["train3", "train4"], 3), ("fd", ["train3"], 1)):
        ran = session.sh(
            f"concretize traces --planner {planner} --domain {D}/domain.pddl --remove not_fragile {problems} "
            f"--out rp-{planner}/\n"
            f"concretize learn --traces rp-{planner}/ --init-facts 2 --max-arity 1 --out rp-{planner}-candidates/\n"
        )
        assert ran.returncode == 0, ran.stderr
        costs = re.findall(r"^(train\d): \d+ steps, cost (\d+) \(solved in M\*\)$", ran.stdout, re.MULTILINE)
        assert costs == [("train1", "5"), ("train2", "7"), ("train3", "12"), ("train4", "10")]
        given = session.dir / "rp-traces"
        solved = session.dir / f"rp-{planner}"
        assert [n for n in ("train1", "train2", "train3", "train4") if _steps(given, n) != _steps(solved, n)] == differ
        assert candidates_printed(ran.stdout) == count, planner
    judged = session.sh(
        f"concretize remove --predicates not_fragile {D}/domain.pddl {D}/scenario.pddl --out rp-projected/\n"
        "concretize plan --candidates rp-builtin-candidates/ --problem rp-projected/scenario.pddl --out rp.plan\n"
        f"concretize evaluate --true-domain {D}/domain.pddl --problem {D}/scenario.pddl --plan rp.plan --json "
        "|| test $? = 1\n"
    )
    assert judged.returncode == 0, judged.stderr
    assert json.loads(judged.stdout.splitlines()[-1])["success_ge"] is False


def _steps(directory: Path, name: str) -> list[str]:
    return [line for line in (directory / f"{name}.plan").read_text().splitlines() if not line.startswith(";")]


# --- Robust planning --------------------------------------------------------------------------


def test_robust_planning(session):
    ran = session.result("robust-planning")
    claims(
        "On the demo problem the 5 candidates learned above and their 5 safe completions (each keeps an item from "
        "being stacked on itself, which no trace did) give 64 worlds at the default caution 0.5; the robust plan "
        "(11 steps) reaches the goal in worlds of total probability 0.403, the default plan (optimal in M~, 7 "
        "steps) in none, and in M* the robust plan reaches the goal and the default does not.",
        "packing: no trace stacked an item on itself, `(not (= ?i1 ?i2))`",
        "The robust plan hedges: under generous execution a `stack` that a world forbids is skipped, and a later "
        "`place` catches the item.",
    )
    out = ran.stdout
    assert (
        "worlds: 64 (5 candidate models; 5 safe completions, caution 0.5; learned start-state completions, |mu| <= 1)"
        in out
    )
    found = re.search(r"^robust plan: 11 steps, cost 11, success probability (0\.\d+) over the worlds", out, re.M)
    assert found and round(float(found.group(1)), 3) == 0.403
    assert "default plan (optimal in M~): 7 steps, cost 7, success probability 0.0000" in out
    evaluation = json.loads(out.splitlines()[-1])
    assert evaluation["success_ge"] is True
    plan = [line for line in (session.dir / "robust.plan").read_text().splitlines() if not line.startswith(";")]
    steps = [line.strip("()").split() for line in plan]
    assert any(
        a[0] == "stack" and b[0] == "place" and a[1] == b[1] for i, a in enumerate(steps) for b in steps[i + 1 :]
    )
    claims(
        "writes the plan (IPC format) and a JSON report (`--report`, default `PLAN.json`): `plan`, `cost`, "
        "`probability`, `upper_bound`, `complete`, `stop_reason`, `fallback`, `estimate`",
        "`default` (plan, cost, probability), `bets` (what the plan relies on that no demonstration tested), "
        "`worlds` (count,",
        "`failing_worlds` (per world its model, mu, probability, `why`,",
        "and `search` (expansions, time)",
    )
    report = json.loads((session.dir / "robust.plan.json").read_text())
    assert list(report) == [
        "plan", "cost", "probability", "upper_bound", "complete", "stop_reason", "fallback", "estimate", "default",
        "bets", "worlds", "failing_worlds", "search",
    ]  # fmt: skip
    (session.dir / "default.plan").write_text("\n".join(report["default"]["plan"]) + "\n")
    default = session.sh(
        "concretize evaluate --true-domain src/concretize/data/packing/domain.pddl "
        "--problem src/concretize/data/packing/demo.pddl --plan default.plan --json"
    )
    assert default.returncode == 1
    assert json.loads(default.stdout)["success_ge"] is False


def test_the_safe_plan_does_not_bet_on_the_unobserved_delete(session):
    ran = session.result("safe-keys")
    assert ran.returncode == 0, ran.stderr
    claims(
        "The one candidate adds `(pred_1 ?k)` at `pick` and requires it at `unlock`; its unobserved edit is "
        "`del(unlock): (pred_1 ?k)`.",
        "the paper's plan (`--caution 0`, 5 steps) unlocks both with `k1` at P = 1.0 and names its bet: `step 3 "
        "(unlock k1 d1): fails if del(unlock): (pred_1 ?k)`; in M* it fails there. The safe plan (6 steps) picks "
        "up `k2` as well, has no bet, and reaches the goal in M*.",
    )
    out = ran.stdout
    assert "    + add(pick): (pred_1 ?k)\n    + pre(unlock): (pred_1 ?k)\n" in out
    assert "unobserved (1, in safe_candidate_01.pddl): del(unlock): (pred_1 ?k)" in out
    assert "robust plan: 6 steps, cost 6, success probability 1.0000" in out
    assert "bets: none" in out
    assert "robust plan: 5 steps, cost 5, success probability 1.0000" in out
    assert "  - step 3 (unlock k1 d1): fails if del(unlock): (pred_1 ?k)" in out
    assert "  generous execution: goal reached" in out
    assert re.search(r"^ +1  keys-projected/keys-used-master.pddl  settles 1 of 1$", out, re.MULTILINE)
    claims("the master-key problem itself settles the paper's one bet.")
    paper = session.sh("concretize evaluate --true-domain tests/domains/keys-used.pddl "
                       "--problem tests/domains/keys-used-master.pddl --plan keys-paper.plan")  # fmt: skip
    assert paper.returncode == 1 and "step 3 (unlock k1 d1) fails, unmet (has k1)" in paper.stdout


def test_robust_planning_from_python(session):
    cli = session.result("robust-planning").stdout
    ran = session.result("robust-python")
    lines = ran.stdout.splitlines()
    robust = [line for line in (session.dir / "robust.plan").read_text().splitlines() if not line.startswith(";")]
    assert lines[0].startswith("0.4028") and lines[0].endswith(f" 11 True {robust}")
    assert lines[1] == "0.0"
    failing = re.search(r"^the robust plan fails in (\d+) of 64 worlds", cli, re.MULTILINE).group(1)
    assert len(lines) - 2 == int(failing) == 40


@pytest.mark.consistency
def test_stated_option_defaults_are_the_parsers():
    from concretize.cli import build_parser

    parser = build_parser()
    learn = vars(parser.parse_args(["learn", "--traces", "t", "--out", "o"]))
    rows = re.findall(r"^\| `--([a-z-]+)[^`]*` \| .*\((`?)([^()`]+)\2\) \|$", README.read_text(), re.MULTILINE)
    stated = {name.replace("-", "_"): value for name, _, value in rows}
    assert stated == {"method": "ss", "max_arity": "2", "max_predicates": "2", "max_changes": "6", "init_facts": "0"}
    assert {k: str(learn[k]) for k in stated} == stated
    plan = vars(parser.parse_args(["plan", "--candidates", "c", "--problem", "p", "--out", "o"]))
    claims(
        "`--init-completions learned` (default)",
        "Up to `--max-worlds` (4096) worlds are enumerated; beyond, `--samples` (2000) are drawn",
    )
    from concretize.robust.worlds import DEFAULT_MAX_WORLDS, DEFAULT_SAMPLES

    assert plan["init_completions"] == "learned"
    # None stands for the default (`run` passes its own); the command resolves it to these
    assert plan["max_worlds"] in (None, DEFAULT_MAX_WORLDS) and plan["samples"] in (None, DEFAULT_SAMPLES)
    assert (DEFAULT_MAX_WORLDS, DEFAULT_SAMPLES) == (4096, 2000)


@pytest.mark.consistency
def test_stated_constants_are_the_programs():
    """Figures of the prose that are constants of the program, not output of a block."""
    from concretize.cli.progress import ProgressLine, Ticker
    from concretize.demos.robot_packing import complete_domain
    from concretize.robust.compile_pff import PFF_LIMITS

    claims(
        "Vertical grasps and placing cost 2, the rest 1.",
        "rewritten in place on a terminal, otherwise one line every 5 seconds.",
        "`compile` warns when PFF's limits (50 operators, 50 predicates, arity 5, plan length 100) are exceeded.",
    )
    costs = {op.name: op.cost for op in complete_domain().operators}
    assert costs == {
        **dict.fromkeys(("open_box", "press_button", "horizontal_grasp", "drop", "drop_on"), 1),
        **dict.fromkeys(("vertical_grasp", "place", "place_on"), 2),
    }
    assert ProgressLine(io.StringIO()).interval == 5.0
    claims(
        "on a terminal it is rewritten in place, otherwise it is one line every 5 seconds (`solve`, `traces` and "
        "`suggest` write none in their first 5 seconds).",
        "OS judges iteration k's models on trace k only, so it can keep candidates that fail an earlier trace: "
        "`learn` prints them with `fails earlier trace(s): NAME`, their weight counts only the traces they pass "
        "(so they weigh less), and the summary counts them (`fail an earlier trace`).",  # tests/test_learn_cli.py
    )
    assert Ticker(lambda: "", io.StringIO()).interval == 5.0
    assert PFF_LIMITS == {"operators": 50, "predicates": 50, "arity": 5, "plan length": 100}


# --- Asking for the right demonstration -------------------------------------------------------


def test_suggest_ranks_the_coffee_problems(session):
    out = session.result("suggest-coffee").stdout
    claims(
        "one demonstration (`coffee-1`: wash c1, pour c1) leaves 2 candidates of weight 0.5",
        "`suggest` ranks `coffee-2` (fill two cups) first, score 0.50",
        "`coffee-3` (fill c1 of two cups) splits on ties only, score 1.00 and best 0.75",
        "`coffee-1` is the demonstration already given, and useless.",
        "After a demonstration of `coffee-2` (the last two commands) 1 candidate is left, M*'s.",
    )
    first, second = out.split("wrote coffee-candidates/manifest.json")
    assert candidates_printed(first) == 2 and first.count("(weight 0.500,") == 2
    rows = [line.split() for line in out.splitlines() if re.match(r"^ +\d+  coffee-pool/", line)]
    assert [r[:7] for r in rows] == [
        ["1", "coffee-pool/coffee-2.pddl", "0.50", "0.50", "1.00", "1", "3.5"],
        ["2", "coffee-pool/coffee-3.pddl", "1.00", "0.75", "2.00", "2", "2.0"],
        ["3", "coffee-pool/coffee-1.pddl", "1.00", "1.00", "2.00", "2", "2.0"],
    ]
    assert [" ".join(r[7:]) for r in rows] == [
        "splits",
        "splits on ties",
        "useless: every candidate behaves the same on it",
    ]
    after = second.split("coffee-2: 4 steps")[1]
    assert candidates_printed(after) == 1
    assert "    + pre(pour): (pred_1 ?c)\n" in after and "    + add(wash): (pred_1 ?c)\n" in after


def test_suggest_from_python(session):
    session.result("suggest-coffee")
    ran = session.result("suggest-python")
    assert ran.stdout.splitlines() == [
        "coffee-pool/coffee-2.pddl 1/2 1/2 splits",
        "coffee-pool/coffee-3.pddl 1 3/4 splits on ties",
    ]


def test_suggest_cannot_see_beyond_the_candidates(session):
    claims(
        "In robot packing after `train1` and `train2` (`--init-facts 2 --max-arity 1`) `suggest` ranks "
        "`train3` first, expecting 3.36 of the 4 candidates to be left; the teacher's `train3` refutes all four, "
        "and learning finds 2 candidates with one edit more."
    )
    options = "--init-facts 2 --max-arity 1"
    ran = session.sh(
        f"concretize traces --domain {D}/domain.pddl --remove not_fragile --plans {D} {D}/train1.pddl "
        f"{D}/train2.pddl --out sg-traces/\n"
        f"concretize learn --traces sg-traces/ {options} --out sg-candidates/\n"
        f"concretize remove --predicates not_fragile {D}/domain.pddl {D}/train3.pddl {D}/train4.pddl "
        f"{D}/scenario.pddl --out sg-pool/\n"
        "concretize suggest --candidates sg-candidates/ --json --top 1 --problems sg-pool/train3.pddl "
        "sg-pool/train4.pddl sg-pool/scenario.pddl > sg.json\n"
        f"concretize traces --domain {D}/domain.pddl --remove not_fragile --plans {D} {D}/train1.pddl "
        f"{D}/train2.pddl {D}/train3.pddl --out sg-traces3/\n"
        f"concretize learn --traces sg-traces3/ {options} --out sg-candidates3/\n"
    )
    assert ran.returncode == 0, ran.stderr
    [top] = json.loads((session.dir / "sg.json").read_text())["ranking"]
    assert top["problem"] == "sg-pool/train3.pddl" and round(top["expected_survivors"], 2) == 3.36
    before = json.loads((session.dir / "sg-candidates" / "manifest.json").read_text())["candidates"]
    after = json.loads((session.dir / "sg-candidates3" / "manifest.json").read_text())["candidates"]
    assert len(before) == 4 and {c["cost"] for c in before} == {2}
    assert len(after) == 2 and {c["cost"] for c in after} == {3}
    assert not {tuple(c["diff"]) for c in after} & {tuple(c["diff"]) for c in before}


@pytest.mark.consistency
def test_the_teaching_curve_is_what_the_readme_says():
    from concretize.evaluation.configs import CONFIGS
    from concretize.evaluation.suites import SUITES, TEACH
    from concretize.evaluation.teaching import POOL

    claims(
        "`concretize bench --suite teaching` runs, for each 1- and 2-predicate configuration,",
        "picked one at a time by `suggest` from 50 generated problems",
        "The paper suite includes it (`--methods teach`); `report` writes `teaching.png` beside Fig. 2, and its "
        "table as teaching.md.",
    )
    teaching = SUITES["teaching"]
    assert teaching.methods == (TEACH,) and POOL == 50
    assert set(teaching.configurations) == {c.name for c in CONFIGS if len(c.removed) <= 2}
    assert TEACH in SUITES["paper"].methods


# --- Reproducing the paper --------------------------------------------------------------------


@pytest.mark.consistency
def test_reproducing_the_paper_commands():
    from concretize.evaluation.configs import CONFIGS
    from concretize.evaluation.suites import SUITES

    claims(
        "make bench-quick    # 4 one-predicate configurations, small budgets (CI runs it)",
        "make bench-paper    # every configuration, 10 minutes per method: hours; resumable",
        "robust plan of every test problem (60 s each)",
        "how many teacher traces (2-6) and held-out test problems (8-10) it has",
    )
    configs = {c.name: c for c in CONFIGS}
    quick, paper = SUITES["quick"], SUITES["paper"]
    assert len(quick.configurations) == 4
    assert all(len(configs[c].removed) == 1 for c in quick.configurations)
    assert paper.configurations == tuple(configs) and paper.time_limit == 600 and paper.plan_time_limit == 60
    assert {c.traces for c in CONFIGS} <= set(range(2, 7)) and {2, 6} <= {c.traces for c in CONFIGS}
    assert {c.tests for c in CONFIGS} <= set(range(8, 11)) and {8, 10} <= {c.tests for c in CONFIGS}
    assert "concretize bench --suite quick" in make_dry_run("bench-quick")
    assert re.search(r"\bmake bench-quick\b|concretize\"? bench --suite quick\b", ci_commands())
    recipe = [line.replace(".venv/bin/", "") for line in make_dry_run("bench-paper").splitlines()]
    assert block_of("bench-paper-recipe").text.splitlines() == recipe[-2:]
    claims("`make bench-paper` is")


def test_shards_on_one_machine(session):
    ran = session.result("shards")
    claims(
        "The first prints `2 record(s) written to shards/1.jsonl; 0 error(s)`, the second `1 record(s) written to "
        "shards/2.jsonl; 0 error(s)`, and the `table1.md` that `report` writes counts `3 records from 2 files`.",
        "--shard 1/2 --results shards/1.jsonl    # ss and bf",
        "--shard 2/2 --results shards/2.jsonl    # os",
        "The paper suite is 140 pairs (28 configurations, 5 methods)",
        "With SLURM, one job per slice (7 pairs each)",
    )
    assert ran.stdout.splitlines()[:2] == [
        "2 record(s) written to shards/1.jsonl; 0 error(s)",
        "1 record(s) written to shards/2.jsonl; 0 error(s)",
    ]
    methods = [[json.loads(line)["method"] for line in (session.dir / "shards" / f"{i}.jsonl").open()] for i in (1, 2)]
    assert sorted(methods[0]) == ["bf", "ss"] and methods[1] == ["os"]
    table = (session.dir / "shards-report" / "table1.md").read_text()
    assert "3 records from 2 files (`1.jsonl`, `2.jsonl`)" in table
    from concretize.evaluation.suites import Shard, suite

    paper = suite("paper")
    assert (len(paper.configurations), len(paper.methods), len(paper.pairs())) == (28, 5, 140)
    array = block_of("job-array").text
    assert "#SBATCH --array=1-20 " in array and '--shard "$SLURM_ARRAY_TASK_ID/20"' in array
    from dataclasses import replace

    assert {len(replace(paper, shard=Shard(i, 20)).pairs()) for i in range(1, 21)} == {7}


def test_the_foreign_suite_is_what_the_readme_says(session):
    from collections import Counter

    from concretize.evaluation.configs import FOREIGN
    from concretize.evaluation.domains import FOREIGN_NAMES, benchmark_domain
    from concretize.evaluation.suites import SUITES

    ran = session.result("foreign")
    claims(
        "12 domains, 10 from the IPC (Blocks, Gripper, Ferry, Logistics, Miconic, Driverlog, Satellite, Spanner, "
        "Childsnack, Grid) and 2 robot-style domains of PDDLGym (Doors, Search and rescue), in 30 configurations, "
        "2-3 per domain, each with 1-2 removed predicates",
        "3-4 teacher traces and 8-10 held-out test problems",
        "The suite runs SS and OS with 2 minutes per method and 60 s per robust plan, without Fig. 2's prefix runs",
        "The first prints `2 record(s) written to foreign.jsonl; 0 error(s)`; in both, learning finds candidates "
        "and the default plan fails in M* on every test problem.",
    )
    assert ran.returncode == 0, ran.stderr
    assert ran.stdout.splitlines()[0] == "2 record(s) written to foreign.jsonl; 0 error(s)"
    records = [json.loads(line) for line in (session.dir / "foreign.jsonl").open()]
    assert [r["config"] for r in records] == ["ferry-on", "satellite-power"]
    assert all(r["status"] == "ok" and r["candidates"] >= 1 and r["default_success"] == 0 for r in records)
    assert (session.dir / "foreign-report" / "table1.md").exists()
    sources = Counter(benchmark_domain(b).origin for b in FOREIGN_NAMES)
    assert (len(FOREIGN_NAMES), sources) == (12, {"IPC": 10, "PDDLGym": 2}) and len(FOREIGN) == 30
    assert set(Counter(c.benchmark for c in FOREIGN).values()) == {2, 3}
    assert {len(c.removed) for c in FOREIGN} == {1, 2}
    assert {c.traces for c in FOREIGN} == {3, 4} and {c.tests for c in FOREIGN} == {8, 10}
    suite = SUITES["foreign"]
    assert (suite.methods, suite.time_limit, suite.plan_time_limit, suite.fig2) == (("ss", "os"), 120, 60, False)


@pytest.mark.consistency
def test_results_summary_is_the_table_in_docs_results():
    """The README's summary of the full run agrees with docs/results/table1.csv, which that run wrote."""
    claims(
        "every configuration finishes for SS and OS within the 10-minute limit, every 1- and "
        "2-predicate one in under 20 s (the slowest, OS, in 18 s), all 9 three-predicate ones "
        "included (the slowest, SS, in 282 s)",
        "SS robust plans succeed in M* on 93% of the test problems where the default plan fails "
        "(Rovers 80/80, Gold-miner 89/90), OS on 95%",
    )
    with (ROOT / "docs" / "results" / "table1.csv").open() as f:
        rows = [r for r in csv.DictReader(f) if r["source"] == "ours"]
    small = [r for r in rows if len(r["removed"].split()) <= 2]
    large = [r for r in rows if len(r["removed"].split()) == 3]
    assert len(large) == 9
    times = {m: [float(r[f"Time {m}"]) for r in small] for m in ("SS", "OS")}  # a dash (timeout) fails here
    assert max(times["OS"]) > max(times["SS"]) and round(max(times["OS"])) == 18
    three = {m: [float(r[f"Time {m}"]) for r in large] for m in ("SS", "OS")}
    assert max(three["SS"]) > max(three["OS"]) and round(max(three["SS"])) == 282

    def success(method, domain=None):
        picked = [r for r in rows if domain is None or r["config"].startswith(domain)]
        pairs = [tuple(map(int, r[f"Success {method}"].split("/"))) for r in picked if r[f"Success {method}"] != "-"]
        return sum(p[0] for p in pairs), sum(p[1] for p in pairs)

    assert success("SS", "rovers") == (80, 80) and success("SS", "miner") == (89, 90)
    for method, percent in (("SS", 93), ("OS", 95)):
        won, total = success(method)
        assert round(100 * won / total) == percent, method


@pytest.mark.consistency
def test_robust_benchmark_summary_is_the_run_in_docs():
    """The README's words on benchmarks/robust.py agree with the measured run in docs/benchmarks.md."""
    claims(
        "In that run Rovers and the demo were solved exactly at every size; on the 4-item problem the search "
        "reached its 60 s limit from 32 worlds on"
    )
    text = (ROOT / "docs" / "benchmarks.md").read_text()
    assert "python benchmarks/robust.py --time-limit 60" in text and re.search(r"Run on \d{4}-\d\d-\d\d", text)
    rows = re.findall(r"^ *(rovers|packing-demo|packing-4x3) +(\d+) +[\d.]+ +\d+(\+?) ", text, re.MULTILINE)
    stopped = {(name, int(worlds)) for name, worlds, plus in rows if plus}
    assert len(rows) == 21 and stopped == {("packing-4x3", 32), ("packing-4x3", 64)}


@pytest.mark.consistency
def test_every_file_the_readme_names_exists():
    """Modules, scripts and documents named in backquotes or links are in the repository."""
    text = README.read_text()
    named = set(re.findall(r"`([\w/.-]+\.(?:py|md))`", text)) | set(re.findall(r"\]\(([\w/.-]+)\)", text))
    files = [p.as_posix() for top in ("src", "benchmarks", "tests", "docs") for p in (ROOT / top).rglob("*")]
    missing = [n for n in sorted(named) if not (ROOT / n).exists() and not any(f.endswith("/" + n) for f in files)]
    assert missing == []


@pytest.mark.consistency
def test_the_guarantees_are_the_programs():
    """The Guarantees section's figures are the program's constants (the behaviour is in test_outputs.py,
    test_output_errors.py, test_interrupts.py and test_numbers.py)."""
    import signal

    from concretize import errors
    from concretize.demos.visual import MAX_STEPS
    from concretize.outputs import MARKER, MIN_FREE_BYTES

    claims(
        "its parent can be created and written, and its file system has 1 MiB free",
        "An output directory carries `.concretize.json`",
        "130 Ctrl-C, 143 SIGTERM, 129 SIGHUP",
        "a value written with a decimal point must be below 2^53",
        "and so is a plan of more than 200 steps (one frame each)",
    )
    assert MIN_FREE_BYTES == 1 << 20 and MARKER == ".concretize.json" and MAX_STEPS == 200
    for sig, code in ((signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129)):
        assert errors.Interrupted(sig).exit_code == code
    table = re.findall(r"^\| (\d) \| ", README.read_text().split("## Guarantees")[1], re.MULTILINE)
    assert [int(c) for c in table] == [errors.EXIT_OK, errors.EXIT_NEGATIVE, errors.EXIT_BAD_INPUT,
                                       errors.EXIT_PARTIAL, errors.EXIT_PLANNER, errors.EXIT_UNEXPLAINED]  # fmt: skip
