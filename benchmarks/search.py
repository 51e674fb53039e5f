"""Model-space search speed: BF, SS and OS with the builtin planner and with Fast Downward.

For one configuration per benchmark domain with one predicate removed (see
`concretize.evaluation.configs`; by default Rovers without `calibrated`, Gold-miner without
`holds-bomb`, packing without `box_open`), this makes the teacher traces once and runs
BF, SS, OS and OS with `--recheck` with each planner, printing the models searched (went through the model
test), the C3 calls (optimal searches), the candidates, the time, the time per model
searched, Fast Downward's time per model over the builtin planner's, and for OS how
many final candidates fail an earlier trace (the weakness `--recheck` removes). A search
stopped by its time limit shows its time as a dash (as in the paper's Table 1) and its
model count with a `+`; its time per model is over the models it did search. The
paper reports 20-140 ms per model searched with Fast Downward; the target for the
builtin planner is under 1 ms.

Run from the repository root, in the project's virtualenv:

    python benchmarks/search.py --bf-limit 60

or name configurations: `python benchmarks/search.py rovers-cal miner-gold`.
"""

from __future__ import annotations

import argparse
import sys
import time

from concretize.api import learn
from concretize.evaluation.configs import configuration, instances
from concretize.planning.backends import BuiltinPlanner
from concretize.traces.teacher import teacher_traces

DEFAULT = ("rovers-cal", "miner-bomb", "packing-box")
METHODS = (("BF", "bf", False), ("SS", "ss", False), ("OS", "os", False), ("OS+recheck", "os", True))
PLANNERS = ("builtin", "fd")
HEADER = (
    "configuration",
    "removed",
    "#T",
    "method",
    "planner",
    "searched",
    "C3",
    "cands",
    "time s",
    "ms/model",
    "FD/bi",
    "fail earlier",
)


def measure(name: str, bf_limit: float, limit: float) -> list[tuple[str, ...]]:
    """One table row per (method, planner) for configuration `name`."""
    config = configuration(name)
    problems = instances(config).traces
    incomplete, traces = teacher_traces(config.complete, frozenset(config.removed), problems, BuiltinPlanner())
    rows = []
    for label, method, recheck in METHODS:
        per_model: dict[str, float] = {}
        for planner in PLANNERS:
            budget = bf_limit if method == "bf" else limit
            settings = config.settings(method, planner=planner, time_limit=budget, recheck=recheck)
            start = time.perf_counter()
            result = learn(incomplete, traces, settings)
            seconds = time.perf_counter() - start
            s = result.stats
            searched = s.models_searched
            per_model[planner] = 1000 * seconds / max(searched, 1)
            ratio = f"{per_model['fd'] / per_model['builtin']:.1f}x" if planner == "fd" else ""
            rows.append(
                (
                    name,
                    ",".join(config.removed),
                    str(len(traces)),
                    label,
                    planner,
                    f"{searched}" if result.complete else f"{searched}+",
                    str(s.c3_calls),
                    str(len(result.candidates)) if result.complete else "-",
                    f"{seconds:.2f}" if result.complete else "-",
                    f"{per_model[planner]:.3f}",
                    ratio,
                    str(s.fail_earlier_trace) if method == "os" and result.complete else "",
                )
            )
            print("  " + "  ".join(rows[-1]), file=sys.stderr, flush=True)
    return rows


def table(rows: list[tuple[str, ...]]) -> str:
    """A Markdown table with aligned columns."""
    widths = [max(len(r[i]) for r in (HEADER, *rows)) for i in range(len(HEADER))]
    right = {2, 5, 6, 7, 8, 9, 10, 11}

    def line(cells: tuple[str, ...]) -> str:
        parts = [c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(cells, widths, strict=True))]
        return "| " + " | ".join(parts) + " |"

    rule = "|" + "|".join(("-" * (w + 1) + ":") if i in right else ("-" * (w + 2)) for i, w in enumerate(widths)) + "|"
    return "\n".join([line(HEADER), rule, *(line(r) for r in rows)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "configs", nargs="*", default=list(DEFAULT), help="configuration names (concretize.evaluation.configs)"
    )
    parser.add_argument("--bf-limit", type=float, default=60.0, help="time limit of each BF run in seconds")
    parser.add_argument("--limit", type=float, default=600.0, help="time limit of each SS and OS run in seconds")
    args = parser.parse_args()
    rows = []
    for name in args.configs:
        rows += measure(name, args.bf_limit, args.limit)
    print(table(rows))
    print(
        "\n`+` / `-`: stopped by the time limit. ms/model = wall time / models searched. "
        "FD/bi = FD's ms/model over the builtin planner's. "
        "fail earlier: final OS candidates that fail an earlier trace.\n"
        "Paper (Table 1, Fast Downward): 20-140 ms per model searched; target with the builtin planner: < 1 ms."
    )


if __name__ == "__main__":
    main()
