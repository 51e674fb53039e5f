"""`concretize learn`: search the candidate models explaining a trace directory."""

from __future__ import annotations

import argparse

EXIT_NO_CANDIDATE = 1
EXIT_PARTIAL = 3
EXIT_INTERRUPTED = 130


def add_learn_options(p: argparse.ArgumentParser) -> None:
    """The search options shared by `learn` and `run`."""
    p.add_argument(
        "--method",
        choices=["bf", "ss", "os"],
        default="ss",
        help="brute force, sample-based search (default) or online search",
    )
    p.add_argument("--max-arity", type=int, default=2, metavar="K", help="arity bound of new predicates (default 2)")
    p.add_argument(
        "--max-predicates",
        type=int,
        default=2,
        metavar="S",
        help="at most S new predicates (sigma grows from 1 to S; default 2)",
    )
    p.add_argument("--max-changes", type=int, default=6, metavar="C", help="at most C edits per model (default 6)")
    p.add_argument(
        "--init-facts",
        type=int,
        default=0,
        metavar="N",
        help="unknown start facts per trace, |mu| <= N (default 0, as in the paper's IPC runs)",
    )
    p.add_argument("--time-limit", type=float, default=None, metavar="T", help="stop after T seconds (partial result)")
    p.add_argument(
        "--max-models", type=int, default=None, metavar="N", help="stop after N models searched (partial result)"
    )
    p.add_argument(
        "--memory-limit",
        type=int,
        default=None,
        metavar="MIB",
        help="stop when the peak resident memory exceeds MIB mebibytes (partial result)",
    )
    p.add_argument("--recheck", action="store_true", help="OS: test every trace seen so far, not only the current one")
    p.add_argument(
        "--planner",
        choices=["builtin", "fd"],
        default="builtin",
        help="planner of the optimality test C3 (default: builtin)",
    )


def settings_from(args: argparse.Namespace):
    from concretize.learning.search import LearnSettings

    return LearnSettings(
        method=args.method,
        max_arity=args.max_arity,
        max_predicates=args.max_predicates,
        max_changes=args.max_changes,
        init_facts=args.init_facts,
        time_limit=args.time_limit,
        max_models=args.max_models,
        memory_limit=args.memory_limit,
        planner=args.planner,
        recheck=args.recheck,
    )


def summary_lines(result) -> list[str]:
    """The end-of-run summary table."""
    s = result.stats
    n = s["models_searched"]
    per = 1000 * s["seconds"] / n if n else 0.0
    rows = [
        ("method", s["method"]),
        ("traces", s["traces"]),
        ("models searched", n),
        ("models generated", s["models_generated"]),
        ("C3 searches", f"{s['c3_calls']} (+{s['c3_cache_hits']} refuted by a cached cheaper plan)"),
        ("candidates", len(result.candidates)),
        ("time", f"{s['seconds']:.2f} s ({per:.2f} ms per model searched)"),
        ("complete", "yes" if s["complete"] else f"no: {s['stop_reason']} (candidates not proven minimal)"),
    ]
    if s["method"] == "os":
        rows.append(("fail an earlier trace", s["fail_earlier_trace"]))
    width = max(len(k) for k, _ in rows)
    return [f"  {k:<{width}}  {v}" for k, v in rows]


def learn_from_args(args: argparse.Namespace):
    """Read the trace directory (and --domain) and search, with the progress line: (result, traces)."""
    from concretize.cli.progress import ProgressLine
    from concretize.learning.search import learn
    from concretize.strips.pddl_io import parse_domain
    from concretize.traces.teacher import load_trace_dir

    settings = settings_from(args)
    settings.check()
    domain = parse_domain(args.domain) if args.domain else None
    domain, traces = load_trace_dir(args.traces, domain)
    progress = ProgressLine()
    try:
        result = learn(domain, traces, settings, progress)
    finally:
        progress.done()
    return result, traces


def cmd_learn(args: argparse.Namespace) -> int:
    from concretize.api import candidate_set
    from concretize.learning.candidates import write_candidates

    result, traces = learn_from_args(args)
    manifest = write_candidates(args.out, candidate_set(result, traces))
    for i, c in enumerate(result.candidates, start=1):
        print(f"candidate {i} (weight {c.weight:.3f}, {c.model.cost} edits):")
        for line in c.model.diff():
            print(f"    {line}")
        if c.failed_traces:
            print(f"    fails earlier trace(s): {', '.join(c.failed_traces)}")
    for line in summary_lines(result):
        print(line)
    print(f"wrote {manifest}")
    if result.stats.get("interrupted"):
        return EXIT_INTERRUPTED
    if not result.complete:
        return EXIT_PARTIAL
    return 0 if result.candidates else EXIT_NO_CANDIDATE


def register(sub) -> None:
    p = sub.add_parser(
        "learn",
        help="search candidate models that explain teacher traces",
        description="Model-space search (paper III.D-F): add new predicates to the incomplete domain's "
        "operators, fewest changes first, until every trace is valid (C1), well-justified (C2) and optimal (C3). "
        "Exit codes: 0 candidates found, 1 none within the bounds, 3 a budget stopped the search "
        "(partial result written), 130 interrupted (partial result written).",
    )
    p.add_argument("--domain", metavar="INCOMPLETE.pddl", help="M~ (default: the trace directory's domain.pddl)")
    p.add_argument("--traces", required=True, metavar="DIR", help="trace directory")
    p.add_argument("--out", required=True, metavar="DIR", help="candidate directory to write")
    add_learn_options(p)
    p.set_defaults(func=cmd_learn)
