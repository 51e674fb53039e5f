"""Helpers shared by the tests: traces from complete models, independent checks, the bench fixture records."""

from __future__ import annotations

from itertools import combinations
from pathlib import Path

from concretize.data import data_path, demonstrations
from concretize.learning.modelspace import CandidateModel, ModelKey, ModelSpace, expansions
from concretize.learning.modeltest import ModelTester
from concretize.learning.repairs import with_edit
from concretize.planning.backends import BuiltinPlanner, Instance
from concretize.planning.execution import reaches_goal, unjustified_step
from concretize.planning.grounding import ground
from concretize.strips.pddl_io import domain_to_pddl, parse_domain, parse_domain_text, parse_problem
from concretize.traces.teacher import Trace, demonstrated_traces, teacher_traces

DOMAINS = Path(__file__).resolve().parent / "domains"


def traces_for(domain_file: str | Path, removed: set[str], problem_files: list[str | Path]):
    """(M~, traces): teacher traces of the problems in the complete domain, projected."""
    domain_file = Path(domain_file)
    if not domain_file.is_absolute() and not domain_file.exists():
        domain_file = DOMAINS / domain_file
    complete = parse_domain(domain_file)
    problems = []
    for p in problem_files:
        path = Path(p)
        if not path.is_absolute() and not path.exists():
            path = DOMAINS / path
        problems.append((path.stem, parse_problem(path, complete)))
    return teacher_traces(complete, frozenset(removed), problems, BuiltinPlanner())


def packing_traces(removed: set[str], names: tuple[str, ...] = ("paper",)):
    """(M~, traces) from the packing domain's embedded demonstrations (the paper's tau first)."""
    complete = parse_domain(data_path("packing", "domain.pddl"))
    return demonstrated_traces(
        complete, frozenset(removed), demonstrations("packing", names, complete), BuiltinPlanner()
    )


def check_candidate(model: CandidateModel, init_facts: dict, traces: list[Trace], planners) -> None:
    """Independently of the search's patches: the model, written as PDDL and read back,
    runs every trace to the goal (C1), needs every step (C2), and no planner finds a
    cheaper plan (C3), under each completion the search reported."""
    domain = parse_domain_text(domain_to_pddl(model.domain))
    for t in traces:
        assert init_facts.get(t.name), f"no passing completion recorded for trace {t.name}"
        for mu in init_facts[t.name]:
            problem = t.problem.with_init(t.problem.init | frozenset(mu))
            task = ground(domain, problem)
            plan = [task.action(op, args) for op, args in t.plan.steps]
            assert reaches_goal(task, plan), f"C1 fails on {t.name} with {mu}"
            assert unjustified_step(task, plan) is None, f"C2 fails on {t.name} with {mu}"
            for planner in planners:
                cheaper = planner.solve(Instance(domain, problem), bound=t.cost).answer()
                assert cheaper is None, f"C3 fails on {t.name} with {mu} ({planner.name}: {cheaper})"


def keys(result) -> set:
    return {c.model.key for c in result.candidates}


# --- the brute force of before enumeration.py, as an independent reference -------------


def single_edits(space: ModelSpace, key: ModelKey, max_arity: int, max_predicates: int) -> set[ModelKey]:
    """Every model with one more edit: a new predicate, or an edit on an existing one widened by
    duplicating columns (the successors BF used before it enumerated models in order), on every
    list the space edits (negative preconditions where M~ declares them; no contradiction)."""
    ops = space.domain.operators
    out: set[ModelKey] = set()
    for p, (arity, _) in enumerate(key):
        for widen in expansions(arity, max_arity):
            for op in range(len(ops)):
                for part in space.parts:
                    for b in space.bindings(op, len(widen)):
                        m = with_edit(key, p, widen, (op, part, b))
                        if m is not None:
                            out.add(m)
    if len(key) < max_predicates:
        for op, o in enumerate(ops):
            for w in range(max_arity + 1):
                for b in combinations(range(len(o.parameters)), w):
                    for part in space.parts:
                        out.add(with_edit(key, None, (), (op, part, b)))  # type: ignore[arg-type]
    return out


def reference_bf(incomplete, traces: list[Trace], settings) -> tuple[set[ModelKey], int]:
    """BF by whole levels of single-edit successors, every model through the full model test:
    (the candidates' keys, the number of models searched)."""
    space = ModelSpace(incomplete, settings.max_arity, settings.negative_edits)
    tester = ModelTester(space, traces, settings.init_facts, BuiltinPlanner())
    verdicts: dict[ModelKey, bool] = {}
    for sigma in range(1, settings.max_predicates + 1):
        level: set[ModelKey] = {()}
        for cost in range(settings.max_changes + 1):
            for key in level - verdicts.keys():
                outcomes = tester.test(CandidateModel(space, key))
                verdicts[key] = len(outcomes) == len(traces) and all(o.passed for o in outcomes)
            passing = {key for key in level if verdicts[key]}
            if passing:
                return passing, len(verdicts)
            if cost < settings.max_changes:
                level = set().union(*(single_edits(space, k, settings.max_arity, sigma) for k in level))
    return set(), len(verdicts)


def process_state(pid: int) -> str | None:
    """The process's state letter from /proc (R, S, Z, ...); None if it is gone."""
    try:
        return Path(f"/proc/{pid}/status").read_text().split("State:")[1].split()[0]
    except (OSError, IndexError):
        return None


def learned_configuration(name: str, method: str = "ss"):
    """(the configuration, its problems, the candidate set learned from its own traces) of a suite's row."""
    from concretize.api import learn
    from concretize.evaluation.configs import configuration, instances

    config = configuration(name)
    planner = BuiltinPlanner()
    problems = instances(config, planner)
    incomplete, traces = teacher_traces(config.complete, frozenset(config.removed), problems.traces, planner)
    return config, problems, learn(incomplete, traces, config.settings(method, time_limit=60))


def paper_and_safe_plans(config, problems, result, test: str):
    """(the held-out problem, the paper's robust plan (caution 0), the safe robust plan) for one test."""
    from concretize.api import robust_plan
    from concretize.traces.projection import project_problem

    problem = dict(problems.tests)[test]
    projected = project_problem(problem, frozenset(config.removed))
    return problem, robust_plan(result, projected, caution=0), robust_plan(result, projected)


def fixture_records() -> list[dict]:
    """The records of tests/fixtures/bench_results.jsonl (kept readable in this function)."""
    tests = [{"test": f"t{i}", "default_success": False, "robust_success": True} for i in range(8)]
    base = {"config": "rovers-cal", "domain": "rovers", "removed": ["calibrated"], "n_removed": 1, "traces": 3,
            "true_model_found": True, "version": "fixture"}  # fmt: skip
    return [
        {**base, "method": "bf", "status": "timeout", "models_searched": 90000, "model_space": 8993198, "candidates": 0,
         "learn_seconds": 600},
        {**base, "method": "ss", "status": "ok", "models_searched": 412, "candidates": 2, "learn_seconds": 3.1,
         "plan_success": 8, "default_success": 0, "tests": 8, "avg_cost_increase": 0.25, "per_test": tests,
         "candidates_by_traces": [6, 3, 2]},
        {**base, "method": "os", "status": "ok", "models_searched": 388, "candidates": 2, "learn_seconds": 2.5,
         "plan_success": 8, "default_success": 0, "tests": 8, "avg_cost_increase": 0.375, "per_test": tests,
         "candidates_by_traces": [6, 2, 2]},
    ]  # fmt: skip


def packing_cli_dir(d: Path) -> Path:
    """`d` with packing's traces without not_fragile (`t`), their candidates (`cand`) and the projected demo
    problem (`projected/demo.pddl`), each made by its command."""
    from concretize.cli import main

    problems = [str(data_path("packing", f"{n}.pddl")) for n in ("paper", "train2")]
    domain, demo = str(data_path("packing", "domain.pddl")), str(data_path("packing", "demo.pddl"))
    assert main(["traces", "--domain", domain, "--remove", "not_fragile", *problems, "--out", str(d / "t")]) == 0
    assert main(["learn", "--traces", str(d / "t"), "--init-facts", "1", "--out", str(d / "cand")]) == 0
    assert main(["remove", "--predicates", "not_fragile", domain, demo, "--out", str(d / "projected")]) == 0
    return d
