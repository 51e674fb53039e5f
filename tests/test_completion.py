"""Safe completions (learning/completion.py), the twin worlds of robust planning and the plan's bets."""

from __future__ import annotations

import heapq
import random
from fractions import Fraction

import pytest

from concretize.api import learn, robust_plan
from concretize.errors import SettingError
from concretize.learning.candidates import Edit, read_candidates, write_candidates
from concretize.learning.completion import safe_completion
from concretize.learning.settings import LearnSettings
from concretize.planning.backends import BuiltinPlanner, Instance
from concretize.planning.execution import execute
from concretize.planning.grounding import FALSE_FACT, ground
from concretize.planning.plan_evaluation import evaluate_plan
from concretize.robust.bets import UNDEMONSTRATED, UNOBSERVED
from concretize.robust.planner import evaluate_steps, plan_over_worlds
from concretize.robust.worlds import build_worlds, simulate_in
from concretize.strips.model import Part
from concretize.strips.pddl_io import parse_domain_text, parse_problem_text
from concretize.traces.projection import project_problem
from concretize.traces.teacher import teacher_traces

from random_cases import MAX_DRAWS, draw_case
from robust_cases import TOY, TOY_PROBLEM, TRIP, TRIP_3, candidate_set, grounded_worlds, random_model

# Keys that are used up: unlocking a door uses the key. Each trace uses every key once, so no
# trace shows that a key cannot open a second door: the minimal candidate omits the delete.
KEYS = """(define (domain keys-used)
  (:requirements :strips :typing{neg})
  (:types key door room)
  (:predicates (at ?r - room) (key_at ?k - key ?r - room) (has ?k - key) (unlocked ?d - door)
               (opens ?k - key ?d - door) (connects ?d - door ?r1 - room ?r2 - room))
  (:action pick :parameters (?k - key ?r - room) :precondition (and (at ?r) (key_at ?k ?r))
     :effect (and (has ?k) (not (key_at ?k ?r))))
  (:action unlock :parameters (?k - key ?d - door) :precondition (and (has ?k) (opens ?k ?d))
     :effect (and (unlocked ?d) (not (has ?k))))
  (:action go :parameters (?d - door ?r1 - room ?r2 - room)
     :precondition (and (at ?r1) (connects ?d ?r1 ?r2) (unlocked ?d))
     :effect (and (at ?r2) (not (at ?r1)))))"""
ONE_DOOR = """(define (problem t1) (:domain keys-used) (:objects k1 - key d1 - door r1 r2 - room)
  (:init (at r1) (key_at k1 r1) (opens k1 d1) (connects d1 r1 r2)) (:goal (and (at r2))))"""
TWO_DOORS = """(define (problem t2) (:domain keys-used) (:objects k1 k2 - key d1 d2 - door r1 r2 r3 - room)
  (:init (at r1) (key_at k1 r1) (key_at k2 r1) (opens k1 d1) (opens k2 d2) (connects d1 r1 r2) (connects d2 r2 r3))
  (:goal (and (at r3))))"""
# k1 opens both doors; in M* it is used up by the first one, so k2 is needed as well.
MASTER_KEY = TWO_DOORS.replace("t2)", "test)").replace("(opens k2 d2)", "(opens k1 d2) (opens k2 d2)")
REMOVED = frozenset({"has"})


def keys(negative: bool = False):
    """M*, M~, the two traces and the candidate set learned from them (SS)."""
    complete = parse_domain_text(KEYS.format(neg=" :negative-preconditions" if negative else ""))
    problems = [(n, parse_problem_text(t, complete)) for n, t in (("t1", ONE_DOOR), ("t2", TWO_DOORS))]
    incomplete, traces = teacher_traces(complete, REMOVED, problems, BuiltinPlanner())
    return complete, incomplete, traces, learn(incomplete, traces, LearnSettings())


def test_the_completion_adds_the_delete_no_trace_refutes():
    _, _, _, cs = keys()
    [c] = cs.candidates
    assert c.diff == ["+ predicate (pred_1 ?a1 - key)", "+ add(pick): (pred_1 ?k)", "+ pre(unlock): (pred_1 ?k)"]
    assert [str(e) for e in c.unobserved] == ["del(unlock): (pred_1 ?k)"]
    assert c.safe.operator("unlock").delete[-1].predicate == "pred_1"


def test_completions_stop_at_the_learners_deadline():
    # The time limit covers the completions too: past it, the candidates keep none, and the count says so.
    import time

    from concretize.learning.completion import complete_candidates
    from concretize.learning.stats import LearnStats

    _, incomplete, traces, cs = keys()
    [c] = cs.candidates
    c.safe, c.unobserved = None, ()
    stats = LearnStats()
    complete_candidates(incomplete, cs.candidates, traces, stats, deadline=time.perf_counter() - 1)
    assert c.safe is None and stats.without_completion == 1
    assert stats.to_json(LearnSettings())["without_completion"] == 1
    complete_candidates(incomplete, cs.candidates, traces, stats := LearnStats(), deadline=time.perf_counter() + 60)
    assert c.safe is not None and [str(e) for e in c.unobserved] == ["del(unlock): (pred_1 ?k)"]
    assert stats.without_completion == 0


def test_negative_preconditions_join_where_the_domain_allows_them():
    _, _, _, cs = keys(negative=True)
    [c] = cs.candidates
    # Before every pick the key was not yet held; after the delete, every unlock found it held.
    assert [str(e) for e in c.unobserved] == ["del(unlock): (pred_1 ?k)", "pre(pick): (not (pred_1 ?k))"]


def test_two_parameters_no_trace_bound_to_one_object_stay_apart(tmp_path):
    # No trace went through a door from a room to itself: the completion keeps the rooms distinct.
    complete, _, _, cs = keys()
    [c] = cs.candidates
    assert [str(e) for e in c.contexts] == ["pre(go): (not (= ?r1 ?r2))"]
    assert c.safe.operator("go").equalities == (("?r1", "?r2", False),) and ":equality" in c.safe.requirements
    write_candidates(tmp_path, cs)
    [read] = read_candidates(tmp_path).candidates
    assert read.contexts == c.contexts and read.safe.operator("go").equalities == (("?r1", "?r2", False),)
    loop = ONE_DOOR.replace("(connects d1 r1 r2)", "(connects d1 r1 r2) (connects d1 r1 r1)")
    ws = build_worlds(cs, project_problem(parse_problem_text(loop, complete), REMOVED), caution=0.5)
    k = next(i for i, a in enumerate(ws.actions) if (a.operator, a.args) == ("go", ("d1", "r1", "r1")))
    own, safe = ws.models
    never = 1 << ws.task.fact_id(FALSE_FACT)
    assert not own.pre[k] & never and safe.pre[k] & never
    steps = [("pick", ("k1", "r1")), ("unlock", ("k1", "d1")), ("go", ("d1", "r1", "r1"))]
    assert simulate_in(c.safe, ws.task.problem, [], steps).skipped == ((2, ("(not (= r1 r1))",)),)
    assert simulate_in(c.domain, ws.task.problem, [], steps).skipped == ()


def test_a_start_state_breaking_an_invariant_is_no_world_of_the_completion():
    # The completion holds at most one key at a time: its worlds leave out the start with both keys held.
    complete, _, _, cs = keys()
    problem = project_problem(parse_problem_text(TWO_DOORS, complete), REMOVED)
    ws = build_worlds(cs, problem, completions="powerset", caution=0.5)
    by_model = [[(sorted(map(str, ws.mu_atoms(w))), w.probability) for w in ws.worlds if w.model == m] for m in (0, 1)]
    subsets = [[], ["(pred_1 k1)"], ["(pred_1 k2)"], ["(pred_1 k1)", "(pred_1 k2)"]]
    assert by_model[0] == [(mu, Fraction(1, 8)) for mu in subsets]
    assert by_model[1] == [(mu, Fraction(1, 6)) for mu in subsets[:3]]
    drawn = build_worlds(cs, problem, completions="powerset", caution=0.5, max_worlds=1, samples=500)
    assert not any(ws.models[w.model].breaks(w.mu) for w in drawn.worlds)


def test_the_safe_plan_works_where_the_papers_bets_on_the_missing_delete():
    complete, _, _, cs = keys()
    test = parse_problem_text(MASTER_KEY, complete)
    projected = project_problem(test, REMOVED)
    paper = robust_plan(cs, projected, caution=0)
    safe = robust_plan(cs, projected)
    planner = BuiltinPlanner()
    # The paper's plan uses k1 twice: P = 1 over the minimal candidate, and it fails in M*; it names its bet.
    assert (paper.cost, paper.probability) == (5, 1.0)
    assert not evaluate_plan(complete, test, paper.plan, planner).success_ge
    assert [(b.kind, b.step, b.action, b.edit) for b in paper.bets] == [
        (UNOBSERVED, 3, "(unlock k1 d1)", "del(unlock): (pred_1 ?k)")
    ]
    # The safe plan picks both keys: it works in the candidate and in its completion, and in M*.
    assert (safe.cost, safe.probability, safe.bets) == (6, 1.0, [])
    assert evaluate_plan(complete, test, safe.plan, planner).success_ge
    assert safe.worlds.safe_models == 1


def test_an_action_no_trace_shows_is_named_as_a_bet():
    complete, incomplete, traces, _ = keys()
    only_one = learn(incomplete, traces[:1], LearnSettings())
    assert only_one.demonstrated == ["go", "pick", "unlock"]
    only_one.demonstrated = ["pick", "unlock"]  # as if no trace had gone through a door
    result = robust_plan(only_one, project_problem(parse_problem_text(ONE_DOOR, complete), REMOVED))
    assert [(b.kind, b.step) for b in result.bets] == [(UNDEMONSTRATED, 3)]


def test_caution_outside_zero_to_one_is_refused():
    _, incomplete, _, cs = keys()
    problem = parse_problem_text(ONE_DOOR, incomplete)
    with pytest.raises(SettingError, match="caution"):
        build_worlds(cs, problem, caution=1.5)


def test_the_paper_scenario_is_unchanged_by_caution():
    """Robot packing: the completion's coincidental precondition on horizontal_grasp must not buy a hedge."""
    from concretize.demos.robot_packing import run_scenario

    assert run_scenario().robust.plan.lines() == [
        "(open_box box1)",
        "(horizontal_grasp tin)",
        "(drop tin box1)",
        "(vertical_grasp cup)",
        "(place_on cup tin box1)",
    ]


def _check_completion_passes_the_model_test(incomplete, traces, candidate):
    """Each (trace, mu) run the candidate's weight counts is strictly valid, justified and optimal in the completion."""
    completion = safe_completion(incomplete, candidate, traces).domain
    planner = BuiltinPlanner()
    for trace in traces:
        if trace.name in candidate.failed_traces:
            continue
        for mu in candidate.init_facts[trace.name]:
            problem = trace.problem.with_init(trace.problem.init | frozenset(mu))
            task = ground(completion, problem)
            steps = [task.action(op, args) for op, args in trace.plan.steps]
            assert execute(task, steps).strictly_valid, (trace.name, mu)
            for k in range(len(steps)):
                if steps[k].cost > 0:
                    assert not execute(task, steps[:k] + steps[k + 1 :]).reaches_goal, (trace.name, mu, k)
            best = planner.solve(Instance(completion, problem)).answer()
            assert best is not None and best.cost == trace.cost, (trace.name, mu)


@pytest.mark.parametrize("seed", [s if s < 4 else pytest.param(s, marks=pytest.mark.slow) for s in range(30)])
def test_every_completion_still_passes_c1_c2_c3_on_random_domains(seed):
    rng = random.Random(1000 + seed)
    for _ in range(MAX_DRAWS):
        case = draw_case(rng)
        if case is None:
            continue
        incomplete, traces, settings = case
        cs = learn(incomplete, traces, LearnSettings(**settings))
        if cs.candidates:
            break
    else:
        pytest.fail("no random draw with candidates")
    for c in cs.candidates:
        _check_completion_passes_the_model_test(incomplete, traces, c)


def _twin_brute_force(ws, max_len: int) -> Fraction:
    """The best probability of any plan of at most `max_len` steps, each world run on its own grounding,
    a safe completion's world a success only with the same skipped steps as its twin (independent of the planner)."""
    tasks, labels, acts = grounded_worlds(ws)

    def value(joint) -> Fraction:
        states, same = joint
        return sum(
            (
                w.probability
                for i, (w, t, s) in enumerate(zip(ws.worlds, tasks, states, strict=True))
                if t.is_goal(s) and same[i]
            ),
            Fraction(0),
        )

    start = (tuple(t.init for t in tasks), tuple(True for _ in tasks))
    best, seen, queue = value(start), {start}, [(0, start)]
    while queue:
        depth, (states, same) = heapq.heappop(queue)
        best = max(best, value((states, same)))
        if depth == max_len:
            continue
        for k in range(len(labels)):
            applied = [
                s & acts[i][k].pre == acts[i][k].pre and not s & acts[i][k].pre_neg for i, s in enumerate(states)
            ]
            new = tuple((s & ~acts[i][k].delete) | acts[i][k].add if applied[i] else s for i, s in enumerate(states))
            twins = tuple(
                same[i] and (w.twin is None or applied[i] == applied[w.twin]) for i, w in enumerate(ws.worlds)
            )
            node = (new, twins)
            if node not in seen:
                seen.add(node)
                heapq.heappush(queue, (depth + 1, node))
    return best


@pytest.mark.parametrize(("domain", "problem"), [(TOY, TOY_PROBLEM), (TRIP, TRIP_3)], ids=["toy", "trip"])
def test_twin_worlds_match_enumeration_of_all_plans(domain, problem):
    """Random candidates with hand-set unobserved edits: the robust plan is the best of all short plans."""
    incomplete = parse_domain_text(domain)
    problem = parse_problem_text(problem, incomplete)
    rng = random.Random(11)
    checked = paired = 0
    for _ in range(30):
        models = [(random_model(rng, incomplete), 1.0) for _ in range(rng.randint(1, 3))]
        cs = candidate_set(incomplete, models)
        for c in cs.candidates:  # a stricter twin: one more random edit on the same predicate
            extra = random_model(rng, incomplete)
            stricter = c.domain
            for op in extra.operators:
                for part_atoms, part in ((op.pre, "PRE"), (op.delete, "DEL")):
                    for a in part_atoms:
                        arity = c.new_predicates[0].arity if c.new_predicates else -1
                        if (
                            a.predicate == "pred_1"
                            and len(a.args) == arity
                            and a not in c.domain.operator(op.name).atoms(Part[part])
                        ):
                            edit = Edit(op.name, Part[part], a)
                            stricter = stricter.with_atom(edit.operator, edit.part, edit.atom)
                            c.unobserved = (*c.unobserved, edit)
            c.safe = stricter
        caution = rng.choice([Fraction(1, 4), Fraction(1, 2), Fraction(1)])
        ws = build_worlds(cs, problem, caution=caution)
        try:
            result = plan_over_worlds(ws)
        except Exception:  # no world solvable
            assert _twin_brute_force(ws, 6) == 0
            continue
        probability, _ = evaluate_steps(ws, list(result.plan.steps))
        assert float(probability) == result.probability
        best = _twin_brute_force(ws, 6)
        assert best <= probability
        if len(result.plan) <= 6:
            assert best == probability
            checked += 1
            paired += ws.safe_models > 0
    assert checked >= 10 and paired >= 5


def test_a_stopped_search_never_writes_a_plan_worse_than_the_default():
    _, incomplete, _, _ = keys()
    only_m_tilde = candidate_set(incomplete, [(incomplete, 1.0)])
    problem = parse_problem_text(ONE_DOOR, incomplete)
    stopped = robust_plan(only_m_tilde, problem, max_expansions=0)
    assert not stopped.complete and stopped.fallback == "default"
    assert (stopped.plan, stopped.probability) == (stopped.default.plan, 1.0)
    assert stopped.to_json()["fallback"] == "default"
    assert not robust_plan(only_m_tilde, problem).fallback


def _learned_foreign(name: str):
    """A foreign-suite configuration learned with SS: (config, planner, its problems, removed, candidates)."""
    from concretize.evaluation.configs import configuration, instances
    from concretize.evaluation.suites import method_settings

    config = configuration(name)
    planner = BuiltinPlanner()
    problems = instances(config, planner)
    removed = frozenset(config.removed)
    incomplete, traces = teacher_traces(config.complete, removed, problems.traces, planner)
    return config, planner, problems, removed, learn(incomplete, traces, method_settings(config, "ss"))


def test_a_state_no_trace_showed_is_avoided_and_named():
    """Blocks without holding and handempty: the candidate has no hand, only 'held' blocks. Every trace
    holds one block at a time; the paper's plan picks a second one up and fails in M*."""
    from concretize.learning.invariants import AtMostOne
    from concretize.robust.bets import UNSEEN

    config, planner, problems, removed, cs = _learned_foreign("blocks-hold-hand")
    [c] = cs.candidates
    assert AtMostOne("pred_1") in c.invariants
    _, test = problems.tests[0]
    projected = project_problem(test, removed)
    paper = robust_plan(cs, projected, caution=0)
    assert paper.probability == 1.0 and not evaluate_plan(config.complete, test, paper.plan, planner).success_ge
    assert any(b.kind == UNSEEN for b in paper.bets)
    safe = robust_plan(cs, projected)
    assert evaluate_plan(config.complete, test, safe.plan, planner).success_ge


def test_a_link_no_trace_showed_is_named_and_the_completion_keeps_it():
    """Satellite without calibrated and power_on: one look-alike predicate carries both, and the paper's
    plan calibrates an instrument on the power another one was switched on with (M* refuses). Every trace
    calibrated the instrument it had switched on: the completion keeps a copy of it (a link context)."""
    from concretize.robust.bets import UNSEEN_LINK

    config, planner, problems, removed, cs = _learned_foreign("satellite-cal-power")
    [c] = cs.candidates
    assert [str(e) for e in c.link_contexts][:2] == ["add(switch_on): (link_1 ?i)", "pre(calibrate): (link_1 ?i)"]
    assert c.safe.predicate("link_1").parameters[0].types == ("instrument",)
    _, test = problems.tests[1]
    projected = project_problem(test, removed)
    paper = robust_plan(cs, projected, caution=0)
    assert paper.probability == 1.0 and not evaluate_plan(config.complete, test, paper.plan, planner).success_ge
    [bet] = [b for b in paper.bets if b.kind == UNSEEN_LINK]
    assert bet.action.startswith("(calibrate") and "from switch_on" in bet.edit
    safe = robust_plan(cs, projected)
    assert safe.probability == 1.0 and evaluate_plan(config.complete, test, safe.plan, planner).success_ge
    assert not [b for b in safe.bets if b.kind == UNSEEN_LINK] and safe.cost == paper.cost
    # The copy starts false in every start state: no world of the completion starts with an instrument "switched on".
    assert not any("link_" in str(a) for w in safe.worlds.worlds for a in safe.worlds.mu_atoms(w))
    _, solved = problems.tests[0]  # where the plan succeeds in M*, no link is new
    assert not [b for b in robust_plan(cs, project_problem(solved, removed)).bets if b.kind == UNSEEN_LINK]


def test_link_contexts_are_written_and_read_back(tmp_path):
    _, _, _, _, cs = _learned_foreign("satellite-cal-power")
    write_candidates(tmp_path, cs)
    manifest = (tmp_path / "manifest.json").read_text()
    completion = (tmp_path / "safe_candidate_01.pddl").read_text()
    assert '"link_contexts"' in manifest and "(link_1 ?a1 - instrument)" in completion
    [read] = read_candidates(tmp_path).candidates
    assert read.link_contexts == cs.candidates[0].link_contexts
    assert {p.name for p in read.safe.predicates} - {p.name for p in read.domain.predicates} == {
        e.atom.predicate for e in read.link_contexts
    }


def test_a_link_copy_keeps_no_invariant():
    """IPC Miconic without boarded, p01-p04 as traces (one passenger each): depart always took the fact
    from the board of its passenger, a link copy nothing deletes. 'At most one at a time' held on it only
    because no trace boarded twice; p06 has two passengers, and the safe plan boards both in M*."""
    from concretize.strips.pddl_io import parse_domain, parse_problem

    from conftest import ipc

    complete = parse_domain(ipc("miconic"))
    removed = frozenset({"boarded"})
    problems = [(n, parse_problem(ipc("miconic", f"{n}.pddl"), complete)) for n in ("p01", "p02", "p03", "p04")]
    planner = BuiltinPlanner()
    incomplete, traces = teacher_traces(complete, removed, problems, planner)
    cs = learn(incomplete, traces, LearnSettings())
    linked = [c for c in cs.candidates if c.link_contexts]
    assert linked and all(not {e.atom.predicate for e in c.link_contexts} & {i.predicate for i in c.invariants}
                          for c in linked)  # fmt: skip
    test = parse_problem(ipc("miconic", "p06.pddl"), complete)
    result = robust_plan(cs, project_problem(test, removed))
    assert result.probability == 1.0 and not result.bets
    assert evaluate_plan(complete, test, result.plan, planner).success_ge
    assert [op for op, _ in result.plan].count("board") == 2


def test_m_tilde_explaining_every_trace_is_said_plainly():
    """A trace the missing predicate plays no part in: M~ itself is the candidate, learn and plan say so."""
    from pathlib import Path

    from concretize.cli.learn import result_lines
    from concretize.robust.bets import M_TILDE

    complete = parse_domain_text(KEYS.format(neg=""))
    stay = ONE_DOOR.replace("t1)", "stay)").replace("(:goal (and (at r2)))", "(:goal (and (at r1)))")
    incomplete, traces = teacher_traces(complete, REMOVED, [("stay", parse_problem_text(stay, complete))],
                                        BuiltinPlanner())  # fmt: skip
    cs = learn(incomplete, traces, LearnSettings())
    [c] = cs.candidates
    assert not c.edits and not c.unobserved
    lines = result_lines(cs, None, Path("out"))
    assert "    (no edit: M~ itself)" in lines
    assert any(line.startswith("note: M~ itself explains every trace") for line in lines)
    result = robust_plan(cs, project_problem(parse_problem_text(MASTER_KEY, complete), REMOVED))
    assert result.probability == 1.0 and [b.kind for b in result.bets] == [M_TILDE]


def test_suggest_ranks_problems_by_the_bets_they_settle():
    from concretize.robust.bets import settling

    complete, _, _, cs = keys()
    projected = {n: project_problem(parse_problem_text(t, complete), REMOVED)
                 for n, t in (("one", ONE_DOOR), ("two", TWO_DOORS), ("master", MASTER_KEY))}  # fmt: skip
    paper = robust_plan(cs, projected["master"], caution=0)
    ranked = settling(cs, paper.bets, list(projected.items()), BuiltinPlanner())
    # Only where k1 could open a second door does the delete change the optimal cost (5 against 6).
    assert [(r.problem, len(r.settled), r.total) for r in ranked] == [("master", 1, 1), ("one", 0, 1), ("two", 0, 1)]
    assert ranked[0].settled == ("step 3: del(unlock): (pred_1 ?k) (candidate_01.pddl)",)
