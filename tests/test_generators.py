"""Problem generators and benchmark configurations: determinism, validity, the paper's removal property."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from collections import Counter
from dataclasses import replace

import pytest

from concretize.api import learn
from concretize.evaluation.configs import (
    CONFIGS,
    check_configuration,
    configuration,
    instances,
    paper_removable,
    true_model_key,
)
from concretize.evaluation.generators import BENCHMARKS, complete_domain, generate, kinds
from concretize.learning.modelspace import CandidateModel, ModelSpace
from concretize.planning.backends import BuiltinPlanner, Instance
from concretize.planning.plan_evaluation import evaluate_plan
from concretize.strips.pddl_io import parse_domain, parse_problem, parse_problem_text, problem_to_pddl
from concretize.traces.projection import project_problem
from concretize.traces.teacher import load_trace_dir, teacher_traces, write_trace_dir

from conftest import ipc

PLANNER = BuiltinPlanner()


def two_of_each_kind(benchmark: str, seed: int = 7):
    return generate(benchmark, seed, 2 * len(kinds(benchmark)))


@pytest.mark.parametrize("benchmark", BENCHMARKS)
def test_same_seed_same_problems(benchmark):
    domain = complete_domain(benchmark)
    first, again = generate(benchmark, 3, 8), generate(benchmark, 3, 8)
    assert first == again
    assert [problem_to_pddl(p, domain) for p in first] == [problem_to_pddl(p, domain) for p in again]
    assert generate(benchmark, 4, 8) != first
    assert len({(p.objects, p.init, p.goal) for p in first}) > 1


DIGEST = """
import hashlib
from concretize.evaluation.generators import BENCHMARKS, complete_domain, generate
from concretize.strips.pddl_io import problem_to_pddl
text = "".join(problem_to_pddl(p, complete_domain(b)) for b in BENCHMARKS for p in generate(b, 5, 12))
print(hashlib.sha256(text.encode()).hexdigest())
"""


@pytest.mark.slow
def test_same_seed_same_problems_in_every_process():
    # Set iteration order changes with the string hash seed; the problems must not.
    text = "".join(problem_to_pddl(p, complete_domain(b)) for b in BENCHMARKS for p in generate(b, 5, 12))
    digests = {hashlib.sha256(text.encode()).hexdigest()}
    for hash_seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        run = subprocess.run([sys.executable, "-c", DIGEST], env=env, capture_output=True, text=True, check=True)
        digests.add(run.stdout.strip())
    assert len(digests) == 1


@pytest.mark.parametrize("benchmark", BENCHMARKS)
def test_problems_read_back_and_are_solvable(benchmark):
    domain = complete_domain(benchmark)
    for problem in two_of_each_kind(benchmark):
        assert parse_problem_text(problem_to_pddl(problem, domain), domain) == problem
        plan = PLANNER.solve(Instance(domain, problem)).answer()
        assert plan is not None, f"{problem.name} has no plan in M*"
        assert evaluate_plan(domain, problem, plan.plan).success_strict


def test_gold_miner_is_the_ipc_domain_plus_deposit():
    ipc_domain = parse_domain(ipc("gold-miner"))
    ours = complete_domain("gold-miner")
    assert [op.name for op in ours.operators] == sorted([*(op.name for op in ipc_domain.operators), "deposit-gold"])
    assert all(ours.operator(op.name) == op for op in ipc_domain.operators)
    # In the IPC original holds-gold is the goal and no action requires it.
    problems = [parse_problem(ipc("gold-miner", f"p0{i}.pddl"), ipc_domain) for i in range(1, 4)]
    assert paper_removable(ipc_domain, problems) == ("holds-bomb", "holds-laser")


def test_removable_predicates_of_each_domain():
    # Rovers' `full` qualifies too (added by sampling, required by drop) but rarely matters.
    expected = {
        "rovers": ("calibrated", "full", "have_image", "have_rock_analysis", "have_soil_analysis"),
        "gold-miner": ("holds-bomb", "holds-gold", "holds-laser"),
        "packing": ("box_open", "holding", "on_top"),
    }
    for benchmark, names in expected.items():
        assert paper_removable(complete_domain(benchmark), two_of_each_kind(benchmark)) == names
    rovers = complete_domain("rovers")
    ipc_problems = [parse_problem(ipc("rovers", f"p0{i}.pddl"), rovers) for i in range(1, 5)]
    assert paper_removable(rovers, ipc_problems) == expected["rovers"]


def test_configurations_cover_the_paper_rows():
    counts = Counter((c.benchmark, len(c.removed)) for c in CONFIGS)
    assert set(counts) == {(b, n) for b in BENCHMARKS for n in (1, 2, 3)}
    assert min(counts.values()) >= 3
    assert len({c.name for c in CONFIGS}) == len(CONFIGS)
    for c in CONFIGS:
        assert 2 <= c.traces <= 6 and 8 <= c.tests <= 12, c.name
        assert c.max_predicates == len(c.removed)


@pytest.mark.parametrize("config", CONFIGS, ids=lambda c: c.name)
def test_configuration_has_the_paper_property(config):
    check_configuration(config, two_of_each_kind(config.benchmark, config.seed))
    if config.waiver:  # only the paper's motivating not_fragile is exempt
        assert "not_fragile" in config.removed and config.init_facts >= 1


def test_configuration_check_can_fail():
    cal = configuration("rovers-cal")
    problems = two_of_each_kind("rovers")
    with pytest.raises(ValueError, match="never initial"):
        check_configuration(replace(cal, removed=("at",)), problems)  # in every initial state
    with pytest.raises(ValueError, match="never initial"):
        check_configuration(replace(cal, removed=("communicated_soil_data",)), problems)  # required by no action
    with pytest.raises(ValueError, match="max_changes"):
        check_configuration(replace(cal, max_changes=2), problems)  # calibrated has three edits
    with pytest.raises(ValueError, match="max_arity"):
        check_configuration(replace(configuration("rovers-img"), max_arity=2), problems)
    with pytest.raises(ValueError, match="init_facts"):
        check_configuration(replace(configuration("packing-fragile"), init_facts=0), two_of_each_kind("packing"))


def test_true_model_key_is_the_complete_model():
    config = configuration("packing-fragile")
    space = ModelSpace(config.incomplete, config.max_arity)
    model = CandidateModel(space, true_model_key(config.complete, config.removed, space))
    assert model.diff() == ["+ predicate (pred_1 ?a1 - item)", "+ pre(stack): (pred_1 ?i2)"]
    config = configuration("rovers-cal")
    space = ModelSpace(config.incomplete, config.max_arity)
    model = CandidateModel(space, true_model_key(config.complete, config.removed, space))
    # calibrated(?i - camera, ?r - rover), its arguments in canonical order: added by calibrate,
    # required and deleted by take_image.
    assert model.diff() == [
        "+ predicate (pred_1 ?a1 - rover ?a2 - camera)",
        "+ add(calibrate): (pred_1 ?r ?i)",
        "+ pre(take_image): (pred_1 ?r ?i)",
        "+ del(take_image): (pred_1 ?r ?i)",
    ]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rovers-cal", "miner-bomb"])
def test_configuration_learns_the_removed_predicate(name, tmp_path):
    config = configuration(name)
    chosen = instances(config)
    assert instances(config) == chosen  # deterministic, planner calls included
    assert len(chosen.traces) == config.traces and len(chosen.tests) == config.tests
    assert not {n for n, _ in chosen.traces} & {n for n, _ in chosen.tests}
    removed = frozenset(config.removed)
    incomplete, traces = teacher_traces(config.complete, removed, chosen.traces, PLANNER)
    write_trace_dir(tmp_path, incomplete, traces)
    loaded_domain, loaded = load_trace_dir(tmp_path)
    assert [t.plan for t in loaded] == [t.plan for t in traces]
    # Every test problem defeats the default plan: optimal in M~, it fails in M*.
    for _, problem in chosen.tests:
        default = PLANNER.solve(Instance(incomplete, project_problem(problem, removed))).answer()
        assert not evaluate_plan(config.complete, problem, default.plan).success_ge
    result = learn(loaded_domain, loaded, config.settings("ss", time_limit=30))
    assert result.complete and 1 <= len(result.candidates) <= 3
    truth = true_model_key(config.complete, config.removed, ModelSpace(loaded_domain, config.max_arity))
    assert truth in {c.model.key for c in result.candidates}
