"""The robot packing domain (paper IV.B): embedded models, the generator, the end-to-end scenario."""

from __future__ import annotations

import pytest

from concretize.demos.robot_packing import (
    LEARN_SETTINGS,
    REMOVED,
    complete_domain,
    embedded_problem,
    fragile_items,
    generate_problem,
    incomplete_domain,
    is_true_constraint,
    run_scenario,
)
from concretize.errors import InputError
from concretize.planning.backends import BuiltinPlanner, Instance
from concretize.planning.plan_evaluation import evaluate_plan
from concretize.strips.pddl_io import problem_to_pddl
from concretize.traces.projection import project_domain


@pytest.fixture(scope="module")
def scenario():
    return run_scenario()


def test_incomplete_model_is_the_projection_of_the_complete_one():
    assert incomplete_domain() == project_domain(complete_domain(), REMOVED)
    assert not incomplete_domain().has_predicate("not_fragile")


def test_learning_with_the_readme_settings_recovers_not_fragile(scenario):
    assert LEARN_SETTINGS == {"method": "ss", "init_facts": 2, "max_arity": 1}
    assert scenario.learned.complete
    assert scenario.true_constraint_learned
    assert [is_true_constraint(c, scenario.complete) for c in scenario.learned.candidates] == [True]


def test_fewer_traces_do_not_pin_down_the_constraint(scenario):
    """Without the teaching problems about stacking, no candidate is M*'s constraint."""
    from concretize.api import learn

    some = [t for t in scenario.traces if t.name in ("train1", "train2")]
    result = learn(scenario.incomplete, some, **LEARN_SETTINGS)
    assert result.candidates
    assert not any(is_true_constraint(c, scenario.complete) for c in result.candidates)


def test_default_plan_drops_the_fragile_cup_and_fails_in_the_true_model(scenario):
    assert fragile_items(scenario.problem) == ["cup"]
    d = scenario.default
    # M~ cannot tell the cup from the tin: both optimal orders grasp the cup horizontally
    # and drop it (into the box, or onto the tin); which one the planner picks is a tie.
    assert "(horizontal_grasp cup)" in d.plan.lines()
    assert any(op in ("drop", "drop_on") and args[0] == "cup" for op, args in d.plan.steps)
    assert not d.in_true_model.success_ge
    assert d.in_true_model.unmet == ("(not_fragile cup)",)
    failed = d.plan.steps[d.in_true_model.failed_step - 1]
    assert failed[0] in ("drop", "drop_on") and "cup" in failed[1]


def test_robust_plan_violates_no_constraint(scenario):
    r = scenario.robust
    assert r.plan.lines() == [
        "(open_box box1)",
        "(horizontal_grasp tin)",
        "(drop tin box1)",
        "(vertical_grasp cup)",
        "(place_on cup tin box1)",
    ]
    assert r.in_true_model.success_strict
    assert r.cost == r.in_true_model.optimal_cost == 7
    assert r.probability == pytest.approx(0.5)


def test_generator_is_deterministic_and_follows_its_arguments():
    a = generate_problem(7, items=5, fragile=2, in_containers=2, cluttered=1)
    domain = complete_domain()
    assert problem_to_pddl(a, domain) == problem_to_pddl(generate_problem(7, 5, 2, 2, 1), domain)
    others = {problem_to_pddl(generate_problem(s, 5, 2, 2, 1), domain) for s in range(8)}
    assert len(others) > 1
    items = [o.name for o in a.objects if o.types == ("item",)]
    assert len(items) == 5 and len(fragile_items(a)) == 2
    assert sum(1 for x in a.init if x.predicate == "in_container") == 2
    assert sum(1 for x in a.init if x.predicate == "clear") == 4
    assert sum(1 for o in a.objects if o.types == ("box",)) == 2  # one box per fragile item by default


@pytest.mark.parametrize("seed", range(4))
def test_generated_problems_are_solvable_without_harming_fragile_items(seed):
    domain = complete_domain()
    problem = generate_problem(seed, items=3, fragile=1, in_containers=1, cluttered=1)
    found = BuiltinPlanner().solve(Instance(domain, problem)).answer()
    assert found is not None
    assert evaluate_plan(domain, problem, found.plan).success_strict
    fragile = set(fragile_items(problem))
    for op, args in found.steps:
        if op in ("drop", "drop_on"):
            assert args[0] not in fragile
        if op in ("drop_on", "place_on"):
            assert args[1] not in fragile


def test_generator_rejects_impossible_requests():
    with pytest.raises(InputError, match="one box per fragile item"):
        generate_problem(0, items=3, fragile=2, boxes=1)
    with pytest.raises(InputError, match="fragile must be between"):
        generate_problem(0, items=2, fragile=3)


def test_embedded_teaching_problems_are_solvable_in_the_true_model():
    domain = complete_domain()
    for name in ("train1", "train2", "train3", "train4", "scenario"):
        assert BuiltinPlanner().solve(Instance(domain, embedded_problem(name, domain))).answer() is not None
