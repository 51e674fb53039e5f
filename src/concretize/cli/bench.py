"""`concretize bench`: the paper's evaluation, resumable."""

from __future__ import annotations

import argparse
import sys
import time

from concretize.cli.options import finite_float, planner_option
from concretize.errors import EXIT_NEGATIVE, EXIT_OK
from concretize.evaluation import EXECUTORS, SUITE_METHODS


class _SuiteProgress:
    """Configurations done / running / left and the elapsed time; one line per finished pair off a terminal."""

    def __init__(self) -> None:
        self.tty = sys.stderr.isatty()
        self.announced = False

    def __call__(self, info: dict) -> None:
        if info.get("executor") and not self.announced:
            self.announced = True
            sys.stderr.write(f"running on {info['executor']}\n")
        elapsed = time.strftime("%H:%M:%S", time.gmtime(info["elapsed"]))
        line = f"done {info['done']}/{info['total']}  running {info['running']}  left {info['left']}  {elapsed}"
        last = info.get("last")
        if last is not None:
            what = last.get("status", "?")
            extra = f" ({last['error']})" if what == "error" else ""
            finished = f"finished {last['config']} {last['method']}: {what}{extra}"
            if self.tty:
                sys.stderr.write("\r\033[K" + finished + "\n")
            else:
                sys.stderr.write(finished + "  [" + line + "]\n")
        if self.tty:
            sys.stderr.write("\r\033[K" + line)
        sys.stderr.flush()

    def done(self) -> None:
        if self.tty:
            sys.stderr.write("\n")


def warn(message: str) -> None:
    """A warning of the bench or the report, on stderr."""
    print(f"concretize: warning: {message}", file=sys.stderr)


def cmd_bench(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from concretize.errors import InputError
    from concretize.evaluation.executors import make_executor
    from concretize.evaluation.runner import run_suite
    from concretize.evaluation.suites import parse_shard, suite

    chosen = suite(args.suite)
    if args.time_limit is not None:
        if args.time_limit <= 0:
            raise InputError(f"--time-limit must be positive, got {args.time_limit:g}")
        chosen = replace(chosen, time_limit=args.time_limit)
    if args.methods:
        absent = [m for m in args.methods if m not in chosen.methods]
        if absent:
            raise InputError(
                f"--methods {' '.join(absent)}: not a method of suite '{chosen.name}' (its methods: "
                f"{' '.join(chosen.methods)}); nothing would run"
            )
        chosen = replace(chosen, methods=tuple(m for m in chosen.methods if m in args.methods))
    if args.only:
        unknown = sorted(set(args.only) - set(chosen.configurations))
        if unknown:
            raise InputError(f"not in suite '{chosen.name}': {', '.join(unknown)}")
        chosen = replace(chosen, configurations=tuple(c for c in chosen.configurations if c in args.only))
    if args.memory_limit is not None:
        if args.memory_limit < 1:
            raise InputError(f"--memory-limit must be at least 1 MiB, got {args.memory_limit}")
        chosen = replace(chosen, memory_limit=args.memory_limit)
    chosen = replace(chosen, planner=args.planner)
    if args.shard is not None:  # an empty --shard is an error, not the whole suite
        shard, pairs = parse_shard(args.shard), len(chosen.pairs())
        if shard.count > pairs:
            raise InputError(
                f"--shard {args.shard}: the suite has {pairs} pair(s) to share out, so {shard.count} slices would "
                f"leave some empty; use at most {pairs}"
            )
        chosen = replace(chosen, shard=shard)
    executor = make_executor(args.executor, args.workers, args.address, chosen.memory_limit)
    from concretize.evaluation.runner import unavailable

    for name in chosen.configurations:
        why = unavailable(name)
        if why:
            print(f"skipping {name}: {why}", file=sys.stderr)
    progress = _SuiteProgress()
    try:
        written = run_suite(chosen, args.results, progress=progress, warn=warn, executor=executor)
    finally:
        progress.done()
    errors = [r for r in written if r.get("status") == "error"]
    print(f"{len(written)} record(s) written to {args.results}; {len(errors)} error(s)")
    for r in errors:
        print(f"  {r['config']} {r['method']}: {r['error']}")
    return EXIT_NEGATIVE if errors else EXIT_OK


def register(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="run the paper's evaluation (Table 1, Fig. 2) as a resumable benchmark",
        description="Run every (configuration, method) pair of a suite in worker processes or as Ray tasks; "
        "this process alone appends one JSON record per finished pair to the results file. Pairs already in the "
        "file are skipped, so an interrupted run continues where it stopped; a pair that failed or was lost "
        "runs again.",
    )
    p.add_argument(
        "--suite",
        choices=["paper", "quick", "teaching", "foreign"],
        default="quick",
        help="which configurations and methods (quick; teaching: the teaching curves of the 1- and 2-predicate rows; "
        "foreign: public domains the paper never used)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="pairs at once: local worker processes (1); with --executor ray, tasks in flight (the cluster's CPUs; "
        "a local Ray instance gets N CPUs)",
    )
    p.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="local",
        help="where pairs run: worker processes on this machine (local) or one Ray task per pair (ray: "
        "pip install 'concretize[ray]')",
    )
    p.add_argument(
        "--address",
        metavar="ADDR",
        help="with --executor ray: the cluster to use (auto, HOST:PORT, ray://HOST:PORT); without it $RAY_ADDRESS, "
        "else a local Ray instance started for the run",
    )
    p.add_argument(
        "--shard",
        metavar="I/N",
        help="run only the I-th of N slices of the suite's pairs (every N-th pair from the I-th on), e.g. one job "
        "of a batch array each; merge the files with `concretize report A.jsonl B.jsonl ...`",
    )
    p.add_argument(
        "--memory-limit",
        type=int,
        default=None,
        metavar="MIB",
        help="per pair: stop learning when its process's peak resident memory exceeds MIB mebibytes (a dash)",
    )
    p.add_argument(
        "--time-limit",
        type=finite_float,
        default=None,
        metavar="T",
        help="seconds per method (paper: 600, quick: 20); a timeout is a dash in Table 1",
    )
    p.add_argument("--only", nargs="+", metavar="CONFIG", help="run only these configurations of the suite")
    p.add_argument(
        "--methods",
        nargs="+",
        choices=SUITE_METHODS,
        metavar="METHOD",
        help=f"run only these methods ({' '.join(SUITE_METHODS[:-1])}: the paper's OS, without the restart; "
        f"{SUITE_METHODS[-1]}: the teaching curve)",
    )
    p.add_argument("--results", required=True, metavar="FILE.jsonl", help="results file (appended to)")
    planner_option(p, "every pair's optimal planner (teacher plans, C3, default plans, optima in M*)")
    p.set_defaults(func=cmd_bench)
