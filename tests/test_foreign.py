"""The foreign suite: public domains, their generators and configurations (issue 21)."""

from __future__ import annotations

import hashlib
import re
from collections import Counter

import pytest

from concretize.api import learn
from concretize.data import data_path
from concretize.evaluation.configs import (
    CONFIGS,
    FOREIGN,
    check_configuration,
    configuration,
    instances,
    true_model_key,
)
from concretize.evaluation.domains import FOREIGN_NAMES, benchmark_domain
from concretize.evaluation.generators import complete_domain, generate, kinds
from concretize.evaluation.runner import run_pair
from concretize.evaluation.suites import SUITES
from concretize.learning.modelspace import CandidateModel, ModelSpace
from concretize.planning.backends import BuiltinPlanner, Instance
from concretize.planning.plan_evaluation import evaluate_plan
from concretize.strips.pddl_io import parse_domain, parse_problem_text, problem_to_pddl
from concretize.traces.teacher import teacher_traces

from helpers import learned_configuration, paper_and_safe_plans

PLANNER = BuiltinPlanner()
SOURCES = data_path("foreign", "SOURCES.md")


def git_blob(data: bytes) -> str:
    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


@pytest.mark.consistency
def test_sources_name_every_domain_file_with_its_blob():
    text = SOURCES.read_text()
    folders = sorted(p.name for p in data_path("foreign").iterdir() if p.is_dir())
    pddlgym = sorted(n for n in FOREIGN_NAMES if benchmark_domain(n).origin == "PDDLGym")
    assert folders == pddlgym  # the IPC domains are read from the corpus, the one copy of them
    for name in FOREIGN_NAMES:
        where = "foreign" if name in pddlgym else "ipc"
        if where == "foreign":
            assert [p.name for p in data_path("foreign", name).iterdir()] == ["domain.pddl"], name
        row = next(line for line in text.splitlines() if line.startswith(f"| `{name}/domain.pddl` |"))
        assert git_blob(data_path(where, name, "domain.pddl").read_bytes()) in row
        assert re.search(r"`[0-9a-f]{40}` \|", row), f"{name}: no commit"
    assert "MIT License" in text and "Copyright (c) 2020 Tom Silver and Rohan Chitnis" in text


def test_pddlgym_action_literals_are_dropped():
    for name, literals in (("doors", {"moveto", "pick"}), ("searchandrescue", {"move", "pickup", "dropoff"})):
        raw = parse_domain(data_path("foreign", name, "domain.pddl"))
        ours = complete_domain(name)
        assert {p.name for p in raw.predicates} - {p.name for p in ours.predicates} == literals
        assert [op.name for op in ours.operators] == sorted(op.name for op in raw.operators)
        for op in ours.operators:
            assert list(op.pre) == [a for a in raw.operator(op.name).pre if a.predicate not in literals]
            assert (op.add, op.delete) == (raw.operator(op.name).add, raw.operator(op.name).delete)


def test_negative_preconditions_are_among_the_domains():
    negative = {b for b in FOREIGN_NAMES if ":negative-preconditions" in complete_domain(b).requirements}
    assert negative == {"ferry", "childsnack"}
    assert any(op.pre_neg for op in complete_domain("ferry").operators)


@pytest.mark.parametrize("benchmark", FOREIGN_NAMES)
def test_generators_are_deterministic_and_valid(benchmark):
    domain = complete_domain(benchmark)
    first = generate(benchmark, 3, 8)
    assert first == generate(benchmark, 3, 8)
    assert first != generate(benchmark, 4, 8)
    assert {p.name for p in first} == {f"p{k:02d}" for k in range(1, 9)}
    for problem in first:
        # The domain's validation reads the problem back as it was generated.
        assert parse_problem_text(problem_to_pddl(problem, domain), domain) == problem
        plan = PLANNER.solve(Instance(domain, problem)).answer()
        assert plan is not None and 2 <= plan.cost <= 14, problem.name
        assert evaluate_plan(domain, problem, plan.plan).success_strict
    assert len(kinds(benchmark)) == 2


def test_the_suite_is_apart_from_the_paper():
    foreign_suite, paper = SUITES["foreign"], SUITES["paper"]
    assert foreign_suite.configurations == tuple(c.name for c in FOREIGN)
    assert not set(paper.configurations) & set(foreign_suite.configurations)
    assert paper.configurations == tuple(c.name for c in CONFIGS)
    assert not {c.benchmark for c in CONFIGS} & set(FOREIGN_NAMES)
    assert foreign_suite.methods == ("ss", "os") and not foreign_suite.fig2
    assert (foreign_suite.time_limit, foreign_suite.plan_time_limit) == (120.0, 60.0)


def test_configurations_cover_every_domain():
    per_domain = Counter(c.benchmark for c in FOREIGN)
    assert set(per_domain) == set(FOREIGN_NAMES) and len(per_domain) >= 10
    assert set(per_domain.values()) <= {2, 3} and 20 <= len(FOREIGN) <= 30
    assert len({c.name for c in FOREIGN}) == len(FOREIGN)
    assert all(1 <= len(c.removed) <= 2 and 3 <= c.traces <= 6 and 6 <= c.tests <= 10 for c in FOREIGN)


@pytest.mark.parametrize("config", FOREIGN, ids=lambda c: c.name)
def test_every_configuration_checks(config):
    problems = instances(config, PLANNER)
    assert (len(problems.traces), len(problems.tests)) == (config.traces, config.tests)
    check_configuration(config, [p for _, p in problems.traces + problems.tests])


def test_ferry_learned_end_to_end():
    # Ferry's traces show `on` added by board and required by debark; no optimal trace needs
    # its delete by debark, so the one candidate is M* without it (issue 21's first kind).
    config = configuration("ferry-on")
    problems = instances(config, PLANNER)
    incomplete, traces = teacher_traces(config.complete, frozenset(config.removed), problems.traces, PLANNER)
    result = learn(incomplete, traces, config.settings("ss", time_limit=60))
    space = ModelSpace(incomplete, config.max_arity)
    truth = CandidateModel(space, true_model_key(config.complete, config.removed, space)).diff()
    [candidate] = result.candidates
    assert sorted(truth) == sorted([*candidate.model.diff(), "+ del(debark): (pred_1 ?car)"])
    record = run_pair(config, "ss", SUITES["foreign"], version="test")
    assert record["status"] == "ok" and record["candidates"] == 1 and not record["true_model_found"]
    assert record["tests"] == 8 and record["default_success"] == 0 and len(record["per_test"]) == 8


def test_childsnack_contexts_keep_the_sandwich_off_the_tray_until_it_is_made():
    # Without at_kitchen_sandwich, the minimal candidates read the missing fact as "made" and let a
    # plan put a sandwich on the tray before making it: same cost, P = 1, failing in M*. Every trace
    # put a sandwich on the tray only once it existed, and the safe completion keeps that context.
    from concretize.robust.bets import CONTEXT

    config, problems, result = learned_configuration("childsnack-kitchen")
    context = "pre(put_on_tray): (not (notexist ?s))"
    assert all(context in [str(e) for e in c.contexts] for c in result.candidates)
    test, paper, safe = paper_and_safe_plans(config, problems, result, "test03")
    assert paper.probability == 1.0 and paper.plan.steps[0][0] == "put_on_tray"
    assert not evaluate_plan(config.complete, test, paper.plan, PLANNER).success_ge
    assert any(b.kind == CONTEXT and b.step == 1 and b.edit == context for b in paper.bets)
    assert [op for op, _ in safe.plan.steps][:2] == ["make_sandwich", "put_on_tray"]
    assert safe.probability == 1.0 and not safe.bets
    assert evaluate_plan(config.complete, test, safe.plan, PLANNER).success_ge
