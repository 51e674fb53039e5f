"""Model-space search on the hard rows of Table 1: BF, SS and the online searches, before and after.

Each (configuration, method) runs in a fresh process, so that its peak resident memory
is its own, and prints the models searched (went through the model test, or for BF were
judged: tested or refuted), the C3 calls (optimal searches), the candidates, the time,
the time per model searched, the peak memory, the phase times (model tests, of which
C3's searches and M~ bounds, or the C3 distance oracle in a reference older than issue
16, and successor generation) and, for BF, the size of the model space within the
bounds. A search stopped by its time limit shows its time as a dash (as in the paper's
Table 1) and its model count with a `+`.

With `--reference SRC` every run is repeated, in the same session, with the package
found in the directory SRC (e.g. an export of an earlier commit: `git archive COMMIT
src | tar -x -C /tmp/ref`), and the table gains the reference's figures and the
ratios. Timings on a shared machine are noisy: compare within one run.

Methods: `bf`, `ss`, `os` (online search, with the restart on a dead end),
`os-paper` (the paper's online search: no restart), `os-recheck` (`--recheck`).
The reference's plain `os` is the paper's (it had no restart), so `os-paper` is not
repeated there.

Run from the repository root, in the project's virtualenv:

    python benchmarks/search.py                          # the hard configurations
    python benchmarks/search.py rovers-cal:bf miner-laser:os,os-paper --limit 120
    python benchmarks/search.py --reference /tmp/ref/src --json results/search.jsonl
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

# (configuration, methods): the rows of Table 1 that time out or end empty in the full
# paper run of docs/results/ (issue 12), with a few that finish, for scale.
HARD = (
    ("rovers-cal", ("bf", "ss", "os")),
    ("rovers-img", ("bf",)),
    ("miner-laser", ("bf", "ss", "os", "os-paper")),
    # the six two-predicate IPC rows: BF timed out on all six before issue 12
    ("rovers-cal-soil", ("bf",)),
    ("rovers-soil-rock", ("bf",)),
    ("rovers-cal-rock", ("bf",)),
    ("miner-laser-bomb", ("bf",)),
    ("miner-laser-gold", ("bf",)),
    ("miner-bomb-gold", ("bf", "ss")),
    ("rovers-cal-soil-rock", ("ss", "os")),
    ("rovers-cal-img-soil", ("ss", "os")),
    ("rovers-img-soil-rock", ("ss", "os")),
    ("miner-all-1", ("ss", "os", "os-paper")),
    ("miner-all-2", ("ss", "os", "os-paper")),
    ("miner-all-3", ("ss", "os", "os-paper")),
)
METHODS = ("bf", "ss", "os", "os-paper", "os-recheck")
HEADER = (
    "configuration",
    "method",
    "code",
    "searched",
    "C3",
    "cands",
    "cand set",
    "time s",
    "ms/model",
    "peak MiB",
    "tests s",
    "C3 s",
    "succ s",
    "restarts",
    "BF space",
)


def _child(config_name: str, method: str, limit: float, planner: str) -> dict:
    """One measurement, in this (fresh) process; works with this package and with earlier versions
    (before the subpackages: the modules sat at the top, and the stats were a dict)."""
    import dataclasses
    import hashlib
    import resource
    import time

    import concretize

    try:
        from concretize.api import learn
        from concretize.evaluation.configs import configuration, instances
        from concretize.learning.settings import LearnSettings
        from concretize.planning.backends import BuiltinPlanner
        from concretize.traces.teacher import teacher_traces
    except ImportError:  # an earlier layout
        from concretize.configs import configuration, instances

        from concretize.learning import LearnSettings, learn
        from concretize.planning import BuiltinPlanner
        from concretize.traces import teacher_traces

    known = {f.name for f in dataclasses.fields(LearnSettings)}
    overrides: dict = {"time_limit": limit, "planner": planner}
    if method == "os-recheck":
        overrides["recheck"] = True
    if method == "os-paper":
        if "pure_os" not in known:
            return {"skipped": "the reference's plain OS is the paper's"}
        overrides["pure_os"] = True
    config = configuration(config_name)
    problems = instances(config).traces
    incomplete, traces = teacher_traces(config.complete, frozenset(config.removed), problems, BuiltinPlanner())
    settings = config.settings(method.split("-")[0], **overrides)
    start = time.perf_counter()
    result = learn(incomplete, traces, settings)
    seconds = time.perf_counter() - start
    keys = result.candidates  # a key in JSON: the same in every version (Part was a plain int once)
    s = result.stats if isinstance(result.stats, dict) else result.stats.to_json(settings)
    return {
        "searched": s["models_searched"],
        "c3": s["c3_calls"],
        "candidates": len(result.candidates),
        "candidate_set": hashlib.md5(json.dumps(sorted(json.dumps(c.model.key) for c in keys)).encode()).hexdigest(),
        "package": str(Path(concretize.__file__).parent),
        "complete": s["complete"],
        "seconds": seconds,
        "phases": s["phases"],
        "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "restarts": s.get("os_restarts"),
        "fail_earlier": s.get("fail_earlier_trace"),
        "space": s.get("model_space"),
    }


def measure(config: str, method: str, limit: float, planner: str, src: str | None) -> dict:
    """Run `_child` in a fresh interpreter, with the package from `src` (None: this checkout's)."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(Path(src).resolve()), env.get("PYTHONPATH", "")])
    cmd = [sys.executable, __file__, "--child", config, method, str(limit), planner]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        return {"error": done.stderr.strip().splitlines()[-1] if done.stderr.strip() else f"exit {done.returncode}"}
    r = json.loads(done.stdout.strip().splitlines()[-1])
    want = Path(src).resolve() if src is not None else Path(__file__).resolve().parent.parent / "src"
    if "package" in r and not Path(r["package"]).resolve().is_relative_to(want):
        raise SystemExit(f"the run imported {r['package']}, not the package under {want}")
    return r


def row(config: str, method: str, code: str, r: dict) -> tuple[str, ...]:
    if "skipped" in r or "error" in r:
        return (config, method, code, r.get("error", "n/a"), *("",) * (len(HEADER) - 4))
    done = r["complete"]
    phases = r["phases"]
    return (
        config,
        method,
        code,
        f"{r['searched']}" if done else f"{r['searched']}+",
        str(r["c3"]),
        str(r["candidates"]) if done else "-",
        r["candidate_set"][:8] if done else "-",
        f"{r['seconds']:.2f}" if done else "-",
        f"{1000 * r['seconds'] / max(r['searched'], 1):.3f}",
        f"{r['peak_mib']:.0f}",
        f"{phases.get('model_tests', 0):.1f}",
        f"{sum(phases.get(p, 0) for p in ('c3_oracle', 'c3_search', 'c3_m_tilde')):.1f}",
        f"{phases.get('successors', 0):.1f}",
        "" if r.get("restarts") is None else str(r["restarts"]),
        "" if r.get("space") is None else str(r["space"]),
    )


def table(rows: list[tuple[str, ...]]) -> str:
    """A Markdown table with aligned columns."""
    widths = [max(len(r[i]) for r in (HEADER, *rows)) for i in range(len(HEADER))]
    right = set(range(3, len(HEADER))) - {HEADER.index("cand set")}

    def line(cells: tuple[str, ...]) -> str:
        parts = [c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(cells, widths, strict=True))]
        return "| " + " | ".join(parts) + " |"

    rule = "|" + "|".join(("-" * (w + 1) + ":") if i in right else ("-" * (w + 2)) for i, w in enumerate(widths)) + "|"
    return "\n".join([line(HEADER), rule, *(line(r) for r in rows)])


def ratios(results: list[tuple[str, str, dict, dict]]) -> list[str]:
    """One line per run that both codes finished: time and models, new over reference."""
    out = []
    for config, method, new, ref in results:
        if new.get("complete") and ref.get("complete"):
            t = new["seconds"] / ref["seconds"] if ref["seconds"] else float("nan")
            m = new["searched"] / ref["searched"] if ref["searched"] else float("nan")
            same = "same candidate set" if new["candidate_set"] == ref["candidate_set"] else "CANDIDATE SETS DIFFER"
            if method == "bf" and new["searched"] != ref["searched"]:
                same += ", BF MODEL COUNTS DIFFER"
            out.append(
                f"- {config} {method}: time x{t:.2f}, models searched x{m:.2f} ({ref['searched']} -> "
                f"{new['searched']}), peak memory {ref['peak_mib']:.0f} -> {new['peak_mib']:.0f} MiB; {same}"
            )
        elif new.get("complete") and "searched" in ref:
            out.append(
                f"- {config} {method}: finishes in {new['seconds']:.1f} s; the reference stopped at its "
                f"limit after {ref['searched']} models ({ref['peak_mib']:.0f} MiB)"
            )
    return out


def _runs(names: list[str]) -> list[tuple[str, tuple[str, ...]]]:
    if not names:
        return list(HARD)
    runs = []
    for name in names:
        config, _, methods = name.partition(":")
        chosen = tuple(methods.split(",")) if methods else ("bf", "ss", "os")
        for m in chosen:
            if m not in METHODS:
                raise SystemExit(f"unknown method '{m}' (choose from {', '.join(METHODS)})")
        runs.append((config, chosen))
    return runs


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        config, method, limit, planner = sys.argv[2:6]
        print(json.dumps(_child(config, method, float(limit), planner)))
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="*", help="CONFIG or CONFIG:METHOD,METHOD (default: the hard configurations)")
    parser.add_argument("--limit", type=float, default=600.0, help="time limit of each run in seconds (default 600)")
    parser.add_argument("--planner", choices=("builtin", "fd"), default="builtin", help="planner of C3")
    parser.add_argument("--reference", metavar="SRC", help="also run with the package in SRC (an earlier version)")
    parser.add_argument("--json", metavar="PATH", help="append every measurement to PATH as a JSON line")
    args = parser.parse_args()
    rows, paired = [], []
    for config, methods in _runs(args.runs):
        for method in methods:
            codes = [("new", None)] + ([("ref", args.reference)] if args.reference else [])
            got = {}
            for code, src in codes:
                r = measure(config, method, args.limit, args.planner, src)
                got[code] = r
                rows.append(row(config, method, code, r))
                print("  " + "  ".join(rows[-1]), file=sys.stderr, flush=True)
                if args.json:
                    with open(args.json, "a", encoding="utf-8") as f:
                        f.write(json.dumps({"config": config, "method": method, "code": code, **r}) + "\n")
            if args.reference:
                paired.append((config, method, got["new"], got["ref"]))
    print(table(rows))
    print(
        "\n`+` / `-`: stopped by the time limit. cand set: the first digits of a hash of the "
        "candidates' keys (equal sets, equal digits). ms/model = wall time / models searched. peak MiB: the "
        "process's peak resident memory. tests s: model tests, of which C3 s answers the optimality test "
        "(its searches and M~ bounds, or the distance oracles in an older reference); succ s: successor "
        "generation. restarts: OS iterations that restarted from M~ on a dead end. BF space: the canonical "
        "models within the bounds (M~ included), which a stopped BF had not all judged."
    )
    if paired:
        print("\nNew against the reference, in this run:")
        print("\n".join(ratios(paired)) or "- no run finished with both")


if __name__ == "__main__":
    main()
