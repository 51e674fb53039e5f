"""A hostile pass over results files, manifests, budgets, huge sizes and big inputs (issue 25, part B).

Each scenario runs one `concretize` command in this process (`concretize.cli.main`, its
standard streams captured, an interval timer for hangs) on an input made hostile on purpose,
and is judged by an oracle written here, apart from the code under test:

- clear error: exit 2 with one line `concretize: error: ...` last (warnings before it allowed),
  or exit 0 with a warning naming the record left out, where the oracle says the input is bad;
- correct: the answer the oracle expects (the records kept, the same plan as the unmodified
  input, a stop within the budget with exit 3 and the result marked partial, ...);
- traceback: any other exception, or an exit code outside the contract (0-3, 5);
- hang: a run past its budget plus GRACE seconds (the timer stops it);
- silently wrong: exit 0 (or 3) where the oracle expected an error, or another answer.

Run from the repository root, in the project's virtualenv (about 5 minutes on 2 cores):

    python benchmarks/hostile_budget.py [--only PREFIX] [-v]

It prints one line per scenario that is not clear or correct, and the counts per kind.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import io
import json
import math
import shutil
import signal
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from concretize.cli import main
from concretize.data import data_path

ROOT = Path(__file__).resolve().parent.parent
FIXTURE = ROOT / "tests" / "fixtures" / "bench_results.jsonl"
GRACE = 1.5  # seconds past a budget before a run counts as a hang (start-up, writing the result)
HANG = 60.0  # the timer of a run without a budget

CHAIN_DOMAIN = """(define (domain chain) (:requirements :strips :typing) (:types room)
  (:predicates (at ?r - room) (connected ?a ?b - room) (visited ?r - room))
  (:action move :parameters (?from ?to - room) :precondition (and (at ?from) (connected ?from ?to))
    :effect (and (at ?to) (visited ?to) (not (at ?from)))))
"""


class Hung(Exception):
    pass


@dataclass
class Run:
    code: int | None
    out: str
    err: str
    seconds: float
    exception: str | None = None
    hung: bool = False
    cpu: float = 0.0  # this process's CPU seconds (the machine is shared: wall time is not the program's)


def run(argv: list[str], timer: float = HANG) -> Run:
    """`concretize ARGV` in this process, stopped by a timer after `timer` seconds."""

    def alarm(signum, frame):
        raise Hung

    out, err = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, timer)
    start, cpu = time.perf_counter(), time.process_time()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
        return Run(code, out.getvalue(), err.getvalue(), time.perf_counter() - start, cpu=time.process_time() - cpu)
    except Hung:
        return Run(None, out.getvalue(), err.getvalue(), time.perf_counter() - start, hung=True)
    except SystemExit as exc:  # argparse's usage error: `concretize CMD: error: ...`, exit 2
        code = exc.code if isinstance(exc.code, int) else 2
        return Run(code, out.getvalue(), err.getvalue(), time.perf_counter() - start)
    except BaseException as exc:  # every escape is a finding
        return Run(None, out.getvalue(), err.getvalue(), time.perf_counter() - start, f"{type(exc).__name__}: {exc}")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def clear_error(r: Run) -> bool:
    lines = r.err.strip().splitlines()
    last = lines[-1] if lines else ""
    usage = last.startswith("concretize ") and ": error: " in last  # argparse: `concretize bench: error: ...`
    return r.code == 2 and (last.startswith("concretize: error: ") or usage) and "Traceback" not in r.err


def judge(
    r: Run, expect_error: bool, correct: Callable[[Run], bool] | None = None, budget: float | None = None,
    cpu: bool = False,
) -> str:
    """The kind of the outcome (see the module docstring); `budget` bounds the wall clock, or with `cpu` the
    CPU time (for work that has no time limit of its own: parsing, grounding)."""
    if r.hung or (budget is not None and (r.cpu if cpu else r.seconds) > budget + GRACE):
        return "hang"
    if r.exception is not None or r.code not in (0, 1, 2, 3, 5) or "Traceback" in r.err:
        return "traceback"
    if r.code == 2:
        return "clear error" if clear_error(r) and expect_error else "silently wrong"
    if expect_error:
        warned = "concretize: warning: " in r.err
        return "clear error" if warned and (correct is None or correct(r)) else "silently wrong"
    return "correct" if correct is None or correct(r) else "silently wrong"


# --- inputs --------------------------------------------------------------------------------------------


def fixture_records() -> list[dict]:
    return [json.loads(line) for line in FIXTURE.read_text().splitlines()]


def write_records(path: Path, records: list, end: str = "\n") -> Path:
    path.write_text("\n".join(r if isinstance(r, str) else json.dumps(r) for r in records) + end)
    return path


def packing(work: Path) -> Path:
    """Packing traces without not_fragile, their candidates (init-facts 1) and the projected demo problem."""
    d = work / "packing"
    problems = [str(data_path("packing", f"{n}.pddl")) for n in ("paper", "train2")]
    domain, demo = str(data_path("packing", "domain.pddl")), str(data_path("packing", "demo.pddl"))
    for argv in (
        ["traces", "--domain", domain, "--remove", "not_fragile", *problems, "--out", str(d / "t")],
        ["learn", "--traces", str(d / "t"), "--init-facts", "1", "--out", str(d / "cand")],
        ["remove", "--predicates", "not_fragile", domain, demo, "--out", str(d / "projected")],
    ):
        r = run(argv)
        assert r.code == 0, (argv, r.err, r.exception)
    return d


def chain_problem(n: int, duplicates: int = 0, typed_one_by_one: bool = False) -> str:
    rooms = " ".join(f"r{i} - room" for i in range(n)) if typed_one_by_one else " ".join(f"r{i}" for i in range(n))
    links = " ".join(f"(connected r{i} r{i + 1}) (connected r{i + 1} r{i})" for i in range(n - 1))
    starts = " ".join(["(at r0)"] * (1 + duplicates))
    return (
        f"(define (problem chain-{n}) (:domain chain) (:objects {rooms}{'' if typed_one_by_one else ' - room'})"
        f" (:init {starts} {links}) (:goal (visited r{n - 1})))\n"
    )


# --- the scenarios -------------------------------------------------------------------------------------

ODD = [None, -1, 0, 3, 10**400, 1e308, 1.5, float("nan"), float("inf"), "", "x", [], [7], {}, True]
# The oracle: what a field of a bench record may hold (independent of evaluation/results.py).
DOMAINS = {"rovers", "gold-miner", "packing", "blocksworld", "childsnack", "doors", "driverlog", "ferry", "grid",
           "gripper", "logistics", "miconic", "satellite", "searchandrescue", "spanner"}  # fmt: skip


def _count(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def valid_record(r: dict) -> bool:
    """Whether a (non-teaching) record is one the report may use as it is."""
    if not (isinstance(r.get("config"), str) and r["config"] and r.get("method") in ("bf", "ss", "os", "os-paper")):
        return False
    if r.get("status") == "error":
        return isinstance(r.get("error"), str)
    if r.get("status") not in ("ok", "timeout"):
        return False
    removed = r.get("removed")
    if not (isinstance(removed, list) and removed and all(isinstance(x, str) and x for x in removed)):
        return False
    if r.get("n_removed") != len(removed) or not _count(r.get("n_removed")) or not (
        isinstance(r.get("domain"), str) and r["domain"] in DOMAINS
    ):
        return False
    for k in ("traces", "models_searched", "candidates"):
        if not _count(r.get(k)):
            return False
    ls = r.get("learn_seconds")
    if isinstance(ls, bool) or not isinstance(ls, int | float) or not -1 < ls < 1e300:
        return False
    if not isinstance(r.get("true_model_found"), bool):
        return False
    for k in ("tests", "plan_success", "default_success", "model_space"):
        if k in r and not (_count(r[k]) or (k == "model_space" and r[k] is None)):
            return False
    for k in ("plan_success", "default_success"):
        if k in r and ("tests" not in r or r[k] > r["tests"]):
            return False
    aci = r.get("avg_cost_increase", 0.0)
    if aci is not None and (isinstance(aci, bool) or not isinstance(aci, int | float) or abs(aci) > 1e300):
        return False
    if "version" in r and not isinstance(r["version"], str):
        return False
    pt = r.get("per_test", [])
    if not (isinstance(pt, list) and all(isinstance(t, dict) for t in pt)):
        return False
    if not all(all(isinstance(t.get(k, False), bool) for k in ("default_success", "robust_success")) for t in pt):
        return False
    cbt = r.get("candidates_by_traces", [])
    return isinstance(cbt, list) and all(v is None or _count(v) for v in cbt)


def results_scenarios(work: Path) -> list[tuple[str, Callable[[], str]]]:
    out = []
    base = fixture_records()

    def report_of(name: str, records: list, end: str = "\n", kept: int | None = None, expect_error=None):
        def scenario() -> str:
            d = work / "results" / name.replace("/", "_")
            d.mkdir(parents=True, exist_ok=True)
            path = write_records(d / "r.jsonl", records, end)
            r = run(["report", str(path), "--out", str(d / "out")], timer=60)
            bad = expect_error if expect_error is not None else not all(
                isinstance(x, dict) and valid_record(x) for x in records)  # fmt: skip

            def right(r: Run) -> bool:
                if kept is None:
                    return True
                md = (d / "out" / "table1.md").read_text() if (d / "out" / "table1.md").exists() else ""
                return f"{kept} records from" in md

            return judge(r, bad, right)

        out.append((f"results/{name}", scenario))

    # one odd value in one field of the SS record
    fields = ["config", "method", "status", "domain", "n_removed", "removed", "traces", "models_searched",
              "candidates", "learn_seconds", "true_model_found", "tests", "plan_success", "default_success",
              "avg_cost_increase", "per_test", "candidates_by_traces", "version"]  # fmt: skip
    for f in fields:
        for k, value in enumerate(ODD):
            if (fields.index(f) + k) % 3:  # a third of the grid: 90 scenarios
                continue
            records = copy.deepcopy(base)
            records[1][f] = copy.deepcopy(value)
            if isinstance(value, float) and not math.isfinite(value):
                text = [json.dumps(r) for r in records]  # NaN / Infinity as Python's json writes them
                report_of(f"odd/{f}={value!r}", text, expect_error=True)
            else:
                report_of(f"odd/{f}={json.dumps(value)[:12]}", records)
    report_of("unended-last-record", base, end="", kept=3, expect_error=False)
    report_of("crlf", [json.dumps(r) + "\r" for r in base], kept=3, expect_error=False)
    report_of("blank-lines", [json.dumps(base[0]), "", "  ", *map(json.dumps, base[1:])], kept=3, expect_error=False)
    report_of("exact-duplicate", [*base, base[1]], kept=3, expect_error=False)
    report_of("torn-last-line", [*map(json.dumps, base), '{"config": "x", "meth'], end="", kept=3, expect_error=True)
    report_of("garbage-first-line", ["\x00\x01garbage", *map(json.dumps, base)], kept=3, expect_error=True)
    report_of("n_removed-4", [dict(r, removed=["a", "b", "c", "d"], n_removed=4) for r in base], kept=3,
              expect_error=False)  # fmt: skip
    report_of("3/0", [base[0], dict(base[1], plan_success=3, tests=0), base[2]], kept=2, expect_error=True)
    report_of("unknown-domain", [base[0], dict(base[1], domain="atlantis"), base[2]], kept=2, expect_error=True)
    report_of("int-version", [base[0], dict(base[1], version=7), base[2]], kept=2, expect_error=True)
    teach = {"config": "rovers-cal", "method": "teach", "status": "ok", "domain": "rovers", "removed": ["calibrated"],
             "n_removed": 1, "traces": 3}  # fmt: skip
    report_of("teach-without-fields", [*base, teach], expect_error=True)
    report_of("teach-error-record", [*base, {"config": "rovers-cal", "method": "teach", "status": "error",
              "error": "lost"}], expect_error=False)  # fmt: skip
    big = [dict(base[1], config=f"c{i}") for i in range(20000)]
    report_of("20000-records", big, kept=20000, expect_error=False)

    def conflict() -> str:
        d = work / "results" / "conflict"
        d.mkdir(parents=True, exist_ok=True)
        path = write_records(d / "r.jsonl", [*base, dict(base[1], candidates=99)])
        return judge(run(["report", str(path), "--out", str(d / "out")]), True)

    out.append(("results/conflicting-records", conflict))

    def empty() -> str:
        d = work / "results" / "empty"
        d.mkdir(parents=True, exist_ok=True)
        (d / "r.jsonl").write_text("")
        return judge(run(["report", str(d / "r.jsonl"), "--out", str(d / "out")]), True)

    out.append(("results/empty-file", empty))

    # bench: which pairs a results file counts as done
    from concretize.evaluation.runner import pairs_to_run
    from concretize.evaluation.suites import SUITES

    quick, paper = SUITES["quick"], SUITES["paper"]

    def done(record: dict, suite) -> bool:
        one = replace(suite, configurations=(record["config"],), methods=(record["method"],))
        return pairs_to_run(one, [record]) == []

    ss = dict(base[1], config="rovers-soil", tests=3, plan_success=3)
    cases = [
        ("quick-record-for-paper", dict(ss, suite="quick", conditions=quick.conditions()), paper, False),
        ("quick-record-for-quick", dict(ss, suite="quick", conditions=quick.conditions()), quick, True),
        ("timeout-0.01-for-20", dict(ss, status="timeout", conditions=replace(quick, time_limit=0.01).conditions()),
         quick, False),
        ("old-quick-record-for-paper", dict(ss, suite="quick"), paper, False),
        ("old-record-limit-0.01", dict(ss, suite="quick", settings={"time_limit": 0.01}), quick, False),
        ("old-record-limit-20", dict(ss, suite="quick", settings={"time_limit": 20.0, "memory_limit": None}), quick,
         True),
        ("error-record", {"config": "rovers-soil", "method": "ss", "status": "error", "error": "x"}, quick, False),
        ("other-memory-limit", dict(ss, conditions=replace(quick, memory_limit=100).conditions()), quick, False),
    ]  # fmt: skip
    for name, record, suite, expected in cases:
        out.append((f"bench-keys/{name}", lambda r=record, s=suite, e=expected: "correct" if done(r, s) == e
                    else "silently wrong"))  # fmt: skip

    for text in ["²/3", "2/³", "٢/3", "0/3", "4/3", "1/0", "a/b", "1/3/4", "", "/", "-1/3", "1.0/3", "1e1/20"]:
        def shard(text=text) -> str:
            return judge(run(["bench", "--suite", "quick", "--shard", text, "--results", str(work / "s.jsonl")]),
                         True)  # fmt: skip

        out.append((f"bench-shard/{text!r}", shard))
    return out


def manifest_scenarios(work: Path, pk: Path) -> list[tuple[str, Callable[[], str]]]:
    out = []
    problem = pk / "projected" / "demo.pddl"
    reference: dict = {}

    def answer(cand: Path, name: str, command: str) -> tuple[Run, object]:
        target = work / "manifests" / f"{name}.{command}"
        if command == "plan":
            r = run(["plan", "--candidates", str(cand), "--problem", str(problem), "--out", str(target),
                     "--time-limit", "10"], timer=60)  # fmt: skip
            got = (target.read_text(), json.loads(Path(str(target) + ".json").read_text())["probability"]) \
                if r.code in (0, 3) else None
        elif command == "compile":
            r = run(["compile", "--candidates", str(cand), "--problem", str(problem), "--threshold", "0.5",
                     "--out", str(target)], timer=60)  # fmt: skip
            got = [x for x in (target / "problem.pddl").read_text().splitlines() if not x.startswith(";")] \
                if r.code == 0 else None  # the header names the directory
        else:
            r = run(["suggest", "--candidates", str(cand), "--problems", str(problem), "--time-limit", "10"],
                    timer=60)  # fmt: skip
            got = r.out.splitlines()[1:] if r.code in (0, 3) else None
        return r, got

    def edited(name: str, edit: Callable[[dict], object], command: str, valid: bool) -> Callable[[], str]:
        def scenario() -> str:
            cand = work / "manifests" / name
            shutil.rmtree(cand, ignore_errors=True)
            shutil.copytree(pk / "cand", cand)
            m = json.loads((cand / "manifest.json").read_text())
            text = edit(m)
            (cand / "manifest.json").write_text(text if isinstance(text, str) else json.dumps(m))
            if command not in reference:
                reference[command] = answer(pk / "cand", "reference", command)[1]
            r, got = answer(cand, name, command)
            return judge(r, not valid, lambda r: got == reference[command])

        return scenario

    def scale(c: float | int, support: int | None = None):
        def edit(m):
            for e in m["candidates"]:
                e["weight"] = e["weight"] * c
                if support is not None:
                    e["support"] = e["support"] * support

        return edit

    def first(key, value):
        def edit(m):
            m["candidates"][0][key] = value

        return edit

    def raw(old: str, new: str, count: int = 1):
        return lambda m: json.dumps(m).replace(old, new, count)

    valid = {
        "scale-1e-300": scale(1e-300), "scale-1e300": scale(1e300), "scale-7": scale(7),
        "scale-1e30-int": scale(10**30), "support-x1000": scale(1, 1000), "support-x10^40": scale(1, 10**40),
        "weight-1e308-all": lambda m: [e.update(weight=1e308) for e in m["candidates"]],
        "weight-subnormal-all": lambda m: [e.update(weight=5e-324) for e in m["candidates"]],
    }  # fmt: skip
    invalid = {
        "weight-10^400": raw('"weight": 0.2', '"weight": 1' + "0" * 400),
        "weight-zero": first("weight", 0), "weight-negative": first("weight", -0.2), "weight-nan": first("weight",
        float("nan")), "weight-inf": first("weight", float("inf")), "weight-string": first("weight", "0.2"),
        "weight-true": first("weight", True), "weight-null": first("weight", None),
        "support-negative": first("support", -2), "support-float": first("support", 2.5),
        "support-string": first("support", "2"),
        "two-entries-one-file": lambda m: m.update(candidates=[m["candidates"][0], m["candidates"][0]]),
        "new-predicate-of-m-tilde": lambda m: m["candidates"][0]["new_predicates"].append({"name": "item_packed",
                                                                                         "arity": 1}),
        "new-predicate-undeclared": lambda m: m["candidates"][0]["new_predicates"].append({"name": "zz"}),
        "candidates-not-a-list": lambda m: m.update(candidates={}), "no-candidates-key": lambda m: m.pop("candidates"),
        "domain-outside": first("domain", "../x.pddl"), "domain-int": first("domain", 3),
    }  # fmt: skip
    for command in ("plan", "compile", "suggest"):
        for name, edit in valid.items():
            if command != "plan" and name.startswith("support"):
                continue
            out.append((f"manifest/{command}/{name}", edited(f"{command}-{name}", edit, command, True)))
        for name, edit in invalid.items():
            if command != "plan" and not name.startswith(("weight", "two", "new")):
                continue
            out.append((f"manifest/{command}/{name}", edited(f"{command}-{name}", edit, command, False)))
    return out


def budget_scenarios(work: Path, pk: Path) -> list[tuple[str, Callable[[], str]]]:
    out = []
    problem = pk / "projected" / "demo.pddl"

    def learn(name: str, limit: float, options: list[str]) -> Callable[[], str]:
        def scenario() -> str:
            cand = work / "budgets" / name
            r = run(["learn", "--traces", str(pk / "t"), "--out", str(cand), "--force", "--time-limit", str(limit),
                     *options], timer=limit + 30)  # fmt: skip
            manifest = json.loads((cand / "manifest.json").read_text()) if (cand / "manifest.json").exists() else {}
            stats = manifest.get("stats", {})

            def right(r: Run) -> bool:
                complete = stats.get("complete")
                marked = (r.code == 3) == (complete is False) and ("complete          no" in r.out) == (r.code == 3)
                return marked and stats.get("seconds", 1e9) <= limit + 1.0

            return judge(r, False, right, budget=limit + 3.0)

        return scenario

    for k in (3, 4, 5, 6, 9):
        out.append((f"budget/learn/init-facts-10^{k}", learn(f"if{k}", 1.0, ["--init-facts", str(10**k)])))
    for preds in (10, 100, 1000):
        for changes in (10, 1000, 10**6):
            out.append((f"budget/learn/bf-p{preds}-c{changes}", learn(
                f"bf{preds}-{changes}", 1.0, ["--method", "bf", "--max-predicates", str(preds),
                                              "--max-changes", str(changes)])))  # fmt: skip
    for method in ("ss", "os"):
        for changes in (1000, 10**6):
            out.append((f"budget/learn/{method}-c{changes}", learn(
                f"{method}{changes}", 1.0, ["--method", method, "--max-changes", str(changes), "--init-facts", "3"])))
    out.append(("budget/learn/bf-arity-4", learn("bfa4", 1.0, ["--method", "bf", "--max-arity", "4",
                                                              "--max-predicates", "5"])))  # fmt: skip

    def plan(name: str, options: list[str], limit: float = 2.0, error: bool = False) -> Callable[[], str]:
        def scenario() -> str:
            r = run(["plan", "--candidates", str(pk / "cand"), "--problem", str(problem), "--out",
                     str(work / "budgets" / f"{name}.plan"), "--time-limit", str(limit), *options],
                    timer=limit + 30)  # fmt: skip
            return judge(r, error, None, budget=limit + 3.0)

        return scenario

    for samples, error in ((10**5, False), (2 * 10**5, False), (10**6, True), (10**8, True), (10**18, True)):
        out.append((f"budget/plan/samples-{samples}", plan(f"s{samples}", ["--samples", str(samples),
                                                                            "--max-worlds", "1"], error=error)))
    for completions in ("learned", "powerset"):
        for mw in (10**4, 10**9, 10**18):
            out.append((f"budget/plan/{completions}-max-worlds-{mw}", plan(
                f"{completions}{mw}", ["--init-completions", completions, "--max-worlds", str(mw)])))

    def compile_(name: str, options: list[str]) -> Callable[[], str]:
        def scenario() -> str:
            r = run(["compile", "--candidates", str(pk / "cand"), "--problem", str(problem), "--threshold", "0.5",
                     "--out", str(work / "budgets" / name), *options], timer=60)  # fmt: skip
            return judge(r, "--samples" in options and int(options[options.index("--samples") + 1]) > 200_000)

        return scenario

    for options in (["--max-worlds", "1000000000", "--init-completions", "powerset"], ["--samples", "100000000",
                    "--max-worlds", "1"], ["--samples", "150000", "--max-worlds", "1"]):  # fmt: skip
        out.append((f"budget/compile/{' '.join(options)}", compile_("c" + str(len(out)), options)))

    def suggest(name: str, count: int, limit: float) -> Callable[[], str]:
        def scenario() -> str:
            r = run(["suggest", "--candidates", str(pk / "cand"), "--generate", "packing", "--count", str(count),
                     "--time-limit", str(limit)], timer=limit + 30)  # fmt: skip
            return judge(r, False, lambda r: r.code in (0, 3) and (r.code == 3) == ("partial:" in r.out),
                         budget=limit + 3.0)  # fmt: skip

        return scenario

    for count in (10, 1000, 100000):
        for limit in (0.5, 2.0):
            out.append((f"budget/suggest/generate-{count}-limit-{limit}", suggest(f"g{count}", count, limit)))
    out += more_budget_scenarios(work, pk)
    return out


def more_budget_scenarios(work: Path, pk: Path) -> list[tuple[str, Callable[[], str]]]:
    """Every long command's --time-limit and --memory-limit (traces and compile had neither, plan and suggest
    no memory limit): a stop within the limit plus GRACE, exit 3, the partial result marked or nothing written."""
    out = []
    problem = pk / "projected" / "demo.pddl"
    d = work / "more-budgets"
    d.mkdir(parents=True, exist_ok=True)
    (d / "chain.pddl").write_text(CHAIN_DOMAIN.replace("(visited ?r - room))", "(visited ?r - room) (open ?r - room))")
                                  .replace("(connected ?from ?to))", "(connected ?from ?to) (open ?to))"))
    for n in (3, 4, 600):
        text = chain_problem(n).replace("(:init ", "(:init " + " ".join(f"(open r{i})" for i in range(n)) + " ")
        (d / f"c{n}.pddl").write_text(text)

    def traces(name: str, problems: list[int], limit: list[str], made: int) -> Callable[[], str]:
        def scenario() -> str:
            t = d / f"t-{name}"
            budget = float(limit[1]) if limit[0] == "--time-limit" else None
            r = run(["traces", "--domain", str(d / "chain.pddl"), "--remove", "open",
                     *(str(d / f"c{n}.pddl") for n in problems), "--out", str(t), *limit], timer=90)  # fmt: skip

            def right(r: Run) -> bool:
                if r.code != 3 or not r.out.startswith("partial: traces stopped at its "):
                    return False
                if made == 0:
                    return not t.exists()
                marker = json.loads((t / ".concretize.json").read_text())
                listed = sorted(p.name for p in t.iterdir() if not p.name.startswith("."))
                return marker.get("partial", {}).get("not_made") == [f"c{n}" for n in problems[made:]] and \
                    len(listed) == 1 + 2 * made  # fmt: skip

            return judge(r, False, right, budget=None if budget is None else budget + 1.0)

        return scenario

    for limit, problems, made in ((["--time-limit", "0.5"], [3, 600], 1), (["--time-limit", "1"], [3, 4, 600], 2),
                                  (["--time-limit", "0.5"], [600], 0), (["--memory-limit", "1"], [3, 600], 0)):
        name = f"{limit[0][2:]}-{limit[1]}-{'-'.join(map(str, problems))}"
        out.append((f"budget/traces/{name}", traces(name, problems, limit, made)))

    def partial_plan(name: str, options: list[str], budget: float | None) -> Callable[[], str]:
        def scenario() -> str:
            plan = d / f"{name}.plan"
            r = run(["plan", "--candidates", str(pk / "cand"), "--problem", str(problem), "--out", str(plan),
                     *options], timer=90)  # fmt: skip

            def right(r: Run) -> bool:
                if r.code == 0:
                    return json.loads((d / f"{name}.plan.json").read_text())["complete"] is True
                report = json.loads((d / f"{name}.plan.json").read_text())
                return r.code == 3 and report["complete"] is False and "limit" in report["stop_reason"]

            return judge(r, False, right, budget=budget)

        return scenario

    for options, budget in ((["--memory-limit", "1"], None), (["--memory-limit", "1", "--samples", "150000",
                            "--max-worlds", "1"], None), (["--time-limit", "0.5", "--samples", "150000",
                            "--max-worlds", "1"], 0.5 + 3.0)):  # fmt: skip
        out.append((f"budget/plan/{' '.join(options)}", partial_plan(f"p{len(out)}", options, budget)))

    def compile_(name: str, options: list[str], budget: float | None) -> Callable[[], str]:
        def scenario() -> str:
            c = d / name
            r = run(["compile", "--candidates", str(pk / "cand"), "--problem", str(problem), "--threshold", "0.5",
                     "--out", str(c), *options], timer=90)  # fmt: skip
            stopped = r.code == 3 and r.out.startswith("partial: compile stopped at its ") and not c.exists()
            done = r.code == 0 and (c / "problem.pddl").exists()  # within the limit: the whole compilation
            return judge(r, False, lambda r: stopped or done, budget=budget)

        return scenario

    for options, budget in ((["--memory-limit", "1"], None), (["--time-limit", "0.5", "--samples", "150000",
                            "--max-worlds", "1"], 0.5 + 1.0), (["--time-limit", "1", "--max-worlds", "4096",
                            "--init-completions", "powerset"], None)):  # fmt: skip
        out.append((f"budget/compile/{' '.join(options)}", compile_(f"c{len(out)}", options, budget)))

    def suggest(name: str, argv: list[str]) -> Callable[[], str]:
        def scenario() -> str:
            r = run(["suggest", "--candidates", str(pk / "cand"), *argv], timer=90)
            return judge(r, False, lambda r: r.code == 3 and "partial: the " in r.out)

        return scenario

    for name, argv in (("rank-memory-1", ["--problems", str(problem), "--memory-limit", "1"]),
                       ("generate-memory-1", ["--generate", "packing", "--count", "1000", "--memory-limit", "1"]),
                       ("settle-memory-1", ["--problems", str(problem), "--settle", str(problem), "--memory-limit",
                                            "1"]),
                       ("settle-time-tiny", ["--problems", str(problem), "--settle", str(problem), "--time-limit",
                                             "0.001"])):  # fmt: skip
        out.append((f"budget/suggest/{name}", suggest(name, argv)))

    def solve(n: int, limit: list[str]) -> Callable[[], str]:
        def scenario() -> str:
            r = run(["solve", str(d / "chain.pddl"), str(d / f"c{n}.pddl"), *limit], timer=90)
            budget = float(limit[1]) + 1.0 if limit[0] == "--time-limit" else None
            return judge(r, False, lambda r: r.code == 3 and r.out.startswith("partial: "), budget=budget)

        return scenario

    out.append(("budget/solve/chain-600-time-0.5", solve(600, ["--time-limit", "0.5"])))
    out.append(("budget/solve/chain-600-memory-1", solve(600, ["--memory-limit", "1"])))
    return out


def size_scenarios(work: Path) -> list[tuple[str, Callable[[], str]]]:
    out = []
    d = work / "sizes"
    d.mkdir(parents=True, exist_ok=True)
    (d / "chain.pddl").write_text(CHAIN_DOMAIN)

    def check(name: str, text: str, budget: float, with_plan: int | None = None) -> Callable[[], str]:
        def scenario() -> str:
            (d / f"{name}.pddl").write_text(text)
            argv = ["check", str(d / "chain.pddl"), str(d / f"{name}.pddl")]
            if with_plan is not None:
                (d / f"{name}.plan").write_text("".join(f"(move r{i} r{i + 1})\n" for i in range(with_plan - 1)))
                argv += ["--plan", str(d / f"{name}.plan")]
            r = run(argv, timer=budget + 120)
            return judge(r, False, lambda r: r.code == 0, budget=budget, cpu=True)

        return scenario

    for n in (100, 300, 500, 1000, 2000):
        out.append((f"size/check-chain-{n}-with-plan", check(f"c{n}", chain_problem(n), 3.0, with_plan=n)))
    for n in (1000, 10000):
        out.append((f"size/check-objects-{n}-typed-one-by-one", check(f"o{n}", chain_problem(n, typed_one_by_one=True),
                                                                      4.0)))  # fmt: skip
    for k in (10**4, 5 * 10**4):
        out.append((f"size/check-{k}-duplicate-start-facts", check(f"d{k}", chain_problem(20, duplicates=k),
                                                                   k / 2000)))  # fmt: skip
    for k in (2 * 10**5, 10**6):  # repeats are read once: seconds of CPU, not ~0.1 ms each in the grammar
        out.append((f"size/check-{k}-duplicate-start-facts-in-3-s", check(f"d{k}", chain_problem(20, duplicates=k),
                                                                          3.0)))  # fmt: skip

    def solve(n: int) -> Callable[[], str]:
        def scenario() -> str:
            (d / f"s{n}.pddl").write_text(chain_problem(n))
            r = run(["solve", str(d / "chain.pddl"), str(d / f"s{n}.pddl")], timer=120)
            return judge(r, False, lambda r: r.code == 0 and r.out.count("(move ") == n - 1)

        return scenario

    for n in (50, 100):
        out.append((f"size/solve-chain-{n}", solve(n)))
    return out


def main_() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", default="", help="run only the scenarios whose name starts with this")
    parser.add_argument("-v", action="store_true", help="print every scenario")
    args = parser.parse_args()
    counts: Counter = Counter()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        pk = packing(work)
        scenarios = [*results_scenarios(work), *manifest_scenarios(work, pk), *budget_scenarios(work, pk),
                     *size_scenarios(work)]  # fmt: skip
        scenarios = [(n, s) for n, s in scenarios if n.startswith(args.only)]
        start = time.perf_counter()
        for name, scenario in scenarios:
            t = time.perf_counter()
            try:
                kind = scenario()
            except Exception as exc:  # the harness failing is a finding too
                kind = f"harness error ({type(exc).__name__}: {exc})"
            counts[kind] += 1
            if args.v or kind not in ("clear error", "correct"):
                print(f"{kind:>16}  {name}  ({time.perf_counter() - t:.1f} s)", flush=True)
        print(f"{len(scenarios)} scenarios in {time.perf_counter() - start:.0f} s:")
        for kind in ("clear error", "correct", "traceback", "hang", "silently wrong"):
            print(f"  {kind:>16}  {counts.pop(kind, 0)}")
        for kind, n in counts.items():
            print(f"  {kind:>16}  {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main_())
