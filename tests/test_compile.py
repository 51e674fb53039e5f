"""The compilation to Probabilistic-FF's language: Theorem 5 on the written files, the language facts."""

from __future__ import annotations

import random
import re

import pytest

from concretize.cli import main
from concretize.data import data_path
from concretize.errors import InputError
from concretize.robust.compile_pff import INIT_ACTION, compile_worlds, limit_warnings, write_compiled
from concretize.robust.pff_evaluation import success_probability
from concretize.robust.pff_reader import read_compiled
from concretize.robust.planner import evaluate_steps, plan_over_worlds
from concretize.robust.worlds import build_worlds
from concretize.strips.pddl_io import parse_domain_text, parse_problem, parse_problem_text
from concretize.traces.projection import project_problem

from robust_cases import TOY, TOY_PROBLEM, TRIP, TRIP_3, candidate_set, learned_packing, model, random_model

REMOVED = frozenset({"not_fragile"})


def random_plans(rng: random.Random, ws, count: int, max_len: int = 12):
    acts = ws.actions
    return [[(a.operator, a.args) for a in rng.choices(acts, k=rng.randint(0, max_len))] for _ in range(count)]


def theorem_5(ws, plans, tmp_path, threshold: float = 0.5) -> None:
    """P(goal) of `cz_init` + plan in the written compiled problem = the mass of the worlds the plan solves."""
    compiled = compile_worlds(ws, threshold)
    write_compiled(tmp_path, compiled)
    back = read_compiled(tmp_path)
    assert back == compiled
    for plan in plans:
        expected, _ = evaluate_steps(ws, plan)
        assert success_probability(back, plan) == pytest.approx(float(expected), abs=1e-12)


@pytest.fixture
def packing_candidates():
    return learned_packing()


@pytest.fixture
def demo_problem(packing_candidates):
    complete, _ = packing_candidates
    return project_problem(parse_problem(data_path("packing", "demo.pddl"), complete), REMOVED)


@pytest.mark.slow
@pytest.mark.parametrize("completions", ["learned", "powerset"])
def test_theorem_5_on_packing(packing_candidates, demo_problem, completions, tmp_path):
    _, cs = packing_candidates
    ws = build_worlds(cs, demo_problem, completions)
    result = plan_over_worlds(ws)
    plans = [list(result.plan.steps), list(result.default.plan.steps) if result.default else []]
    plans += random_plans(random.Random(5), ws, 15)
    theorem_5(ws, plans, tmp_path)
    assert success_probability(read_compiled(tmp_path), list(result.plan.steps)) > 0


@pytest.mark.parametrize("completions", ["learned", "powerset"])
@pytest.mark.parametrize(("domain", "problem"), [(TOY, TOY_PROBLEM), (TRIP, TRIP_3)], ids=["toy", "trip"])
def test_theorem_5_on_random_instances(domain, problem, completions, tmp_path):
    incomplete = parse_domain_text(domain)
    problem = parse_problem_text(problem, incomplete)
    rng = random.Random(3)
    for k in range(12):
        models = [(random_model(rng, incomplete), rng.choice([1, 2, 5])) for _ in range(rng.randint(1, 4))]
        total = sum(w for _, w in models)
        cs = candidate_set(incomplete, [(d, w / total) for d, w in models], init_facts=rng.randint(0, 2))
        ws = build_worlds(cs, problem, completions)
        theorem_5(ws, random_plans(rng, ws, 8, 9), tmp_path / str(k))


def test_theorem_5_on_sampled_worlds(packing_candidates, demo_problem, tmp_path):
    _, cs = packing_candidates
    ws = build_worlds(cs, demo_problem, "learned", max_worlds=10, samples=50, seed=1)
    assert not ws.exact
    theorem_5(ws, random_plans(random.Random(2), ws, 10), tmp_path)


def test_written_files_follow_the_pff_language(packing_candidates, demo_problem, tmp_path):
    _, cs = packing_candidates
    ws = build_worlds(cs, demo_problem)
    write_compiled(tmp_path, compile_worlds(ws, 0.75))
    domain = (tmp_path / "domain.pddl").read_text()
    problem = (tmp_path / "problem.pddl").read_text()
    requirements = re.search(r"\(:requirements ([^)]*)\)", domain).group(1).split()
    assert set(requirements) <= {":strips", ":typing", ":equality", ":negation", ":conditional-effects", ":adl"}
    assert "probabilistic-effects" not in domain and "oneof" not in problem
    assert re.search(r"\(:goal [01]\.[0-9]+ \(and ", problem).group(0) == "(:goal 0.75 (and "
    probabilities = [float(p) for p in re.findall(r"\(cpt \([^)]*\) ([^ )]+)", problem)]
    assert len(probabilities) == 2 * len(ws.worlds) - 3  # a chain of n - 1 facts, two rows each but the first
    assert all(re.fullmatch(r"[01]\.[0-9]+", p) for p in re.findall(r"\(cpt \([^)]*\) ([^ )]+)", problem))
    assert all(0 < p < 1 for p in probabilities)
    # generous execution: every action of M~ applies anywhere after cz_init; its model-specific
    # conditions are in (when ...) effects guarded by the model fact
    actions = re.findall(r"\(:action (\S+)\s+:parameters \([^)]*\)\s+:precondition \(and ([^\n]*)\)\n", domain)
    assert actions[0] == (INIT_ACTION, "(cz_fresh)")
    assert {name for name, _ in actions[1:]} == {op.name for op in cs.incomplete.operators}
    assert all(pre == "(cz_ready)" for _, pre in actions[1:])
    assert domain.count("(when (and (cz_model cz_m") == len(ws.models) * len(cs.incomplete.operators)
    assert "(c2_pred_1 ?i2)" in domain  # candidate 2's new predicate, renamed, in stack's condition


def test_one_world_needs_no_uncertainty(tmp_path):
    incomplete = parse_domain_text(TRIP)
    problem = parse_problem_text(TRIP_3, incomplete)
    charge_first = model(incomplete, [("charge", "add", ()), ("move", "pre", ())])
    ws = build_worlds(candidate_set(incomplete, [(charge_first, 1.0)]), problem)
    compiled = compile_worlds(ws, 1.0)
    assert compiled.cpts == ()
    theorem_5(ws, [[("move", ("s", "g"))], [("charge", ()), ("move", ("s", "g"))]], tmp_path, 1.0)
    assert success_probability(compiled, [("charge", ()), ("move", ("s", "g"))]) == 1.0
    assert "(:goal 1.0 (and (at g)))" in (tmp_path / "problem.pddl").read_text()


def test_limits_and_threshold_are_checked():
    incomplete = parse_domain_text(TOY)
    problem = parse_problem_text(TOY_PROBLEM, incomplete)
    models = [(model(incomplete, [("work", "pre", ("?o",))], ("obj",), f"pred_{i}"), 1 / 50) for i in range(50)]
    compiled = compile_worlds(build_worlds(candidate_set(incomplete, models), problem), 0.5)
    assert limit_warnings(compiled) == ["57 predicates exceed Probabilistic-FF's limit of 50"]
    assert limit_warnings(compile_worlds(build_worlds(candidate_set(incomplete, models[:2]), problem), 0.5)) == []
    with pytest.raises(InputError, match="threshold"):
        compile_worlds(build_worlds(candidate_set(incomplete, models[:2]), problem), 1.5)


def test_compile_command_writes_the_problem_and_evaluates_a_plan(packing_candidates, tmp_path, capsys):
    _, cs = packing_candidates
    from concretize.learning.candidates import write_candidates

    cand = tmp_path / "cand"
    write_candidates(cand, cs)
    problem = tmp_path / "projected" / "demo.pddl"
    main(
        [
            "remove",
            "--predicates",
            "not_fragile",
            str(data_path("packing", "domain.pddl")),
            str(data_path("packing", "demo.pddl")),
            "--out",
            str(problem.parent),
        ]
    )
    plan = tmp_path / "robust.plan"
    assert main(["plan", "--candidates", str(cand), "--problem", str(problem), "--out", str(plan)]) == 0
    capsys.readouterr()
    out = tmp_path / "pff"
    code = main(
        [
            *("compile", "--candidates", str(cand), "--problem", str(problem)),
            *("--threshold", "0.4", "--out", str(out), "--plan", str(plan)),
        ]
    )
    text = capsys.readouterr().out
    assert code == 0
    assert (out / "domain.pddl").exists() and (out / "problem.pddl").exists()
    found = re.search(r"P\(goal\) = ([0-9.]+) in the compiled problem.*\n\s+([0-9.]+) over the worlds", text)
    assert found and found.group(1) == found.group(2) == "0.402857"


def test_compile_reads_the_plan_before_it_writes_anything(packing_candidates, tmp_path, capsys):
    """The issue's case: `compile --plan BAD` wrote the compiled files and then failed on the plan."""
    from concretize.learning.candidates import write_candidates

    _, cs = packing_candidates
    write_candidates(tmp_path / "cand", cs)
    projected = tmp_path / "projected"
    domain, demo = str(data_path("packing", "domain.pddl")), str(data_path("packing", "demo.pddl"))
    assert main(["remove", "--predicates", "not_fragile", domain, demo, "--out", str(projected)]) == 0
    bad = tmp_path / "bad.plan"
    bad.write_text("(open_box box1)\n(juggle vase)\n")
    capsys.readouterr()
    out = tmp_path / "pff"
    argv = ["compile", "--candidates", str(tmp_path / "cand"), "--problem", str(projected / "demo.pddl")]
    assert main([*argv, "--threshold", "0.4", "--out", str(out), "--plan", str(bad)]) == 2
    assert capsys.readouterr().err.startswith(f"concretize: error: {bad}:2: unknown action 'juggle'")
    assert not out.exists()
