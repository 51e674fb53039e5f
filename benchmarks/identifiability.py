"""Can optimal traces tell the learned candidates from M* at all?

For each configuration named (default: the two packing configurations without
`box_open`, `holding` and `on_top`, whose robust plans fail most often), this learns the
SS candidates from the configuration's traces, then solves N fresh generated problems
(every kind of the domain's generator, a seed of their own) optimally in M* and in each
candidate, and counts the problems on which the optimal costs differ. A candidate that
differs from M* on no problem cannot be refuted by any optimal teacher trace (C3 compares
costs): when it also has fewer edits than M*, the minimal-model search prefers it however
many traces it is given, and robust plans made from it fail in M* when they use what it
wrongly allows. Only configurations without unknown start facts (`init_facts` = 0) apply.

Run from the repository root, in the project's virtualenv:

    python benchmarks/identifiability.py --problems 150
"""

from __future__ import annotations

import argparse
import itertools

from concretize.api import learn
from concretize.evaluation.configs import configuration, instances, true_model_key
from concretize.evaluation.generators import problem_stream
from concretize.learning.modelspace import ModelSpace
from concretize.planning.backends import BuiltinPlanner, Instance
from concretize.traces.projection import project_problem
from concretize.traces.teacher import teacher_traces

DEFAULT = ("packing-all-1", "packing-all-2")


def measure(name: str, n_problems: int, time_limit: float) -> None:
    """Print, per SS candidate of `name`, on how many fresh problems its optimal cost differs from M*'s."""
    config = configuration(name)
    if config.init_facts:
        raise SystemExit(f"{name}: has unknown start facts (init_facts = {config.init_facts}); not covered")
    planner = BuiltinPlanner()
    removed = frozenset(config.removed)
    incomplete, traces = teacher_traces(config.complete, removed, instances(config, planner).traces, planner)
    result = learn(incomplete, traces, config.settings("ss", time_limit=time_limit))
    truth = true_model_key(config.complete, removed, ModelSpace(incomplete, config.max_arity))
    true_edits = sum(len(edits) for _, edits in truth)
    stream = problem_stream(config.benchmark, f"{config.seed}/identifiability", prefix="q")
    problems = [p for _, p in itertools.islice(stream, n_problems)]
    optimal = [planner.solve(Instance(config.complete, p)).answer() for p in problems]
    print(f"{name}: without {', '.join(config.removed)}; {len(traces)} traces; M* has {true_edits} edits")
    if not result.complete:
        print("  SS stopped by its time limit: the candidates below are not proven minimal")
    for i, cand in enumerate(result.candidates, 1):
        model = cand.model
        differ = cheaper = 0
        for p, best in zip(problems, optimal, strict=True):
            got = planner.solve(Instance(model.domain, project_problem(p, removed))).answer()
            a = best.cost if best else None
            b = got.cost if got else None
            if a != b:
                differ += 1
                cheaper += a is not None and b is not None and b < a
        label = "M* (up to renaming)" if model.key == truth else f"{model.cost} edits"
        print(f"  candidate {i} ({label}, weight {cand.weight:.3f}): optimal cost differs from M*'s on "
              f"{differ} of {len(problems)} problems ({cheaper} cheaper)")  # fmt: skip
        for line in model.diff():
            print(f"      {line}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "configs", nargs="*", default=list(DEFAULT), help="configuration names (concretize.evaluation.configs)"
    )
    parser.add_argument("--problems", type=int, default=150, help="fresh problems per configuration")
    parser.add_argument("--time-limit", type=float, default=600.0, help="time limit of the SS run in seconds")
    args = parser.parse_args()
    for name in args.configs:
        measure(name, args.problems, args.time_limit)


if __name__ == "__main__":
    main()
