"""The benchmark runner's executors on one machine: local worker processes against Ray tasks.

Two measurements, each of both executors in the same run (so that the machine's load is
the same for both), alternating when repeated:

1. The quick suite (`concretize bench --suite quick --workers 2`, 12 pairs) with the local
   executor and with `--executor ray` (a local Ray instance with 2 CPUs, started and shut
   down by the command, as a user without a cluster runs it): the wall time of each command,
   the time inside the pairs (the records' `seconds`), and the overhead per pair: the slot
   time not spent inside a pair, (wall x 2 - sum of pair seconds) / pairs. It includes Ray's
   start-up and shut-down and the idle slot at the end of the run (the same for both).
2. Empty calls: N calls of a function that returns at once, through the executor with 2
   slots; the time per call x 2 is the pure cost of a call (a forked worker process, or a
   Ray task in a fresh worker). Ray's start-up (`ray.init`) is timed apart.

Run from the repository root, in the project's virtualenv with the `ray` extra (`make test`
installs it):

    python benchmarks/executors.py [--repeat R] [--calls N]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from concretize.evaluation.executors import LocalExecutor, RayExecutor

SLOTS = 2


def run_quick(executor: str, directory: Path) -> dict:
    """One `concretize bench --suite quick` with the executor; its wall time and its records."""
    results = directory / f"quick-{executor}-{time.monotonic_ns()}.jsonl"
    cmd = [sys.executable, "-m", "concretize.cli", "bench", "--suite", "quick", "--workers", str(SLOTS),
           "--executor", executor, "--results", str(results)]  # fmt: skip
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    start = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"{executor}: exit {done.returncode}\n{done.stderr}")
    records = [json.loads(line) for line in results.read_text().splitlines()]
    inside = sum(r["seconds"] for r in records)
    return {
        "wall": wall,
        "seconds": {(r["config"], r["method"]): r["seconds"] for r in records},
        "pairs": len(records),
        "inside": inside,
        "overhead": (wall * SLOTS - inside) / len(records),
        "statuses": sorted(r["status"] for r in records),
    }


def nothing(i: int) -> int:
    """An empty call."""
    return i


def time_calls(executor, calls: int) -> float:
    """Seconds per call of `nothing`, `SLOTS` at a time, through an entered executor."""
    from concurrent.futures import FIRST_COMPLETED, wait

    start = time.perf_counter()
    pending, left = set(), list(range(calls))
    while left or pending:
        while left and len(pending) < executor.slots():
            pending.add(executor.submit(nothing, left.pop()))
        finished, pending = wait(pending, return_when=FIRST_COMPLETED)
        for future in finished:
            future.result()
    return (time.perf_counter() - start) / calls


def empty_calls(calls: int) -> dict:
    with LocalExecutor(SLOTS) as local:
        local_call = time_calls(local, calls)
    start = time.perf_counter()
    ray_executor = RayExecutor(workers=SLOTS)
    ray_executor.start()
    started = time.perf_counter() - start
    try:
        time_calls(ray_executor, SLOTS)  # the first workers' start is not a call's cost
        ray_call = time_calls(ray_executor, calls)
    finally:
        start = time.perf_counter()
        ray_executor.close()
        stopped = time.perf_counter() - start
    return {"local": local_call * SLOTS, "ray": ray_call * SLOTS, "ray_start": started, "ray_stop": stopped}


def load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=1, help="runs of the quick suite per executor (1)")
    parser.add_argument("--calls", type=int, default=40, help="empty calls per executor (40)")
    args = parser.parse_args()
    print(f"load average at the start: {load()} ({os.cpu_count()} CPUs)")
    runs: dict[str, list[dict]] = {"local": [], "ray": []}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            for executor in ("local", "ray") if i % 2 == 0 else ("ray", "local"):
                run = run_quick(executor, Path(tmp))
                runs[executor].append(run)
                print(f"quick suite, {executor:5}: {run['wall']:6.1f} s wall, {run['pairs']} pairs, "
                      f"{run['inside']:6.1f} s inside the pairs, overhead {run['overhead']:5.2f} s per pair "
                      f"({', '.join(sorted(set(run['statuses'])))})")  # fmt: skip
    print("seconds inside each pair (median over the runs):  local    ray")
    for pair in sorted(runs["local"][0]["seconds"]):
        local, ray = (statistics.median(r["seconds"][pair] for r in runs[k]) for k in ("local", "ray"))
        print(f"  {pair[0]:>16} {pair[1]:3}                            {local:6.1f} {ray:6.1f}")
    wall = {k: statistics.median(r["wall"] for r in v) for k, v in runs.items()}
    overhead = {k: statistics.median(r["overhead"] for r in v) for k, v in runs.items()}
    extra = overhead["ray"] - overhead["local"]
    print(f"quick suite: Ray / local wall time {wall['ray'] / wall['local']:.2f}; overhead per pair "
          f"local {overhead['local']:.2f} s, Ray {overhead['ray']:.2f} s ({extra:+.2f} s)")  # fmt: skip
    calls = empty_calls(args.calls)
    print(f"empty calls ({args.calls} each, {SLOTS} at a time): local {calls['local'] * 1000:.0f} ms per call, "
          f"Ray {calls['ray'] * 1000:.0f} ms per task ({calls['ray'] / calls['local']:.1f} x); "
          f"Ray start {calls['ray_start']:.1f} s, shut-down {calls['ray_stop']:.1f} s")  # fmt: skip
    print(f"load average at the end: {load()}")


if __name__ == "__main__":
    main()
