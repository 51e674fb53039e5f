"""Negative preconditions on new predicates as edits of the model space (issue 21, kind 3).

The press-once button (tests/domains/button.pddl): M* has `press` require `(not (pressed ?b))`
and add `(pressed ?b)`; the teacher presses the near button for the one light only it lights,
walks and presses the far one for the other. Without `pressed`, pressing the near button
twice is cheaper, so M~ fails C3; with `--init-facts 0` no precondition on `press` can hold
at the first step, so no model of the three lists pre/add/del explains the trace at any
cost, and the minimal models are the neg + add pairs.
"""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from concretize.api import learn
from concretize.cli import main
from concretize.errors import SettingError
from concretize.learning.candidates import read_candidates
from concretize.learning.compare import compare_models
from concretize.learning.counting import level_sizes
from concretize.learning.enumeration import ModelEnumerator
from concretize.learning.modelspace import (
    CandidateModel,
    ModelSpace,
    canonical_model,
    canonical_predicate,
    contradictory,
    model_key,
)
from concretize.learning.modeltest import FailureKind, ModelTester
from concretize.learning.repairs import with_edit
from concretize.learning.settings import LearnSettings
from concretize.planning.backends import BuiltinPlanner
from concretize.strips.model import NEGATIVE, Part
from concretize.strips.pddl_io import parse_domain

from helpers import DOMAINS, check_candidate, traces_for

BOUNDS = {"max_changes": 3, "max_predicates": 1, "max_arity": 2, "init_facts": 0, "negative_edits": True}
# press(?b ?l ?r): the three minimal explanations, each "press requires false what it adds".
EXPECTED = {
    ("+ predicate (pred_1 ?a1 - button)", "+ add(press): (pred_1 ?b)", "+ neg(press): (pred_1 ?b)"),
    ("+ predicate (pred_1 ?a1 - room)", "+ add(press): (pred_1 ?r)", "+ neg(press): (pred_1 ?r)"),
    ("+ predicate (pred_1 ?a1 - button ?a2 - room)", "+ add(press): (pred_1 ?b ?r)", "+ neg(press): (pred_1 ?b ?r)"),
}


@pytest.fixture(scope="module")
def button():
    return traces_for("button.pddl", {"pressed"}, ["button-1.pddl"])


@pytest.mark.parametrize("method", ["bf", "ss", "os"])
def test_the_press_once_button_is_explained_by_a_negative_precondition(button, method):
    incomplete, traces = button
    result = learn(incomplete, traces, LearnSettings(method=method, **BOUNDS))
    assert result.complete
    assert {tuple(c.model.diff()) for c in result.candidates} == EXPECTED
    assert all(c.model.cost == 2 for c in result.candidates)
    space = ModelSpace(incomplete, 2)
    truth = model_key(space, parse_domain(DOMAINS / "button.pddl"), ["pressed"])
    assert truth in {c.model.key for c in result.candidates}
    for c in result.candidates:  # independently: the model's PDDL read back, grounded and searched
        check_candidate(c.model, c.init_facts, traces, [BuiltinPlanner()])


def test_without_the_requirement_the_space_has_no_negative_edit_and_no_candidate(button):
    incomplete, traces = button
    plain = replace(incomplete, requirements=incomplete.requirements - {NEGATIVE})
    assert ModelSpace(plain).parts == (Part.PRE, Part.ADD, Part.DEL)
    assert ModelSpace(incomplete).parts == (Part.PRE, Part.ADD, Part.DEL, Part.NEG)
    three = {**BOUNDS, "negative_edits": False}
    for method in ("bf", "ss"):
        result = learn(plain, traces, LearnSettings(method=method, **three))
        assert result.complete and not result.candidates
    with pytest.raises(SettingError, match="negative_edits needs M~ to declare :negative-preconditions"):
        learn(plain, traces, LearnSettings(**BOUNDS))


def test_negative_edits_are_off_unless_asked_and_the_diagnosis_says_so(button, tmp_path, capsys):
    """The paper's three lists by default, where M~ declares the requirement too (the fourth multiplies the
    space); when nothing is found, `learn` names --negative-edits."""
    incomplete, traces = button
    three = {**BOUNDS, "negative_edits": False}
    assert ModelSpace(incomplete, 2, negative=False).parts == (Part.PRE, Part.ADD, Part.DEL)
    result = learn(incomplete, traces, LearnSettings(method="ss", **three))
    assert result.complete and not result.candidates
    assert "negative_edits" not in LearnSettings(**three).to_json()  # earlier records keep their settings
    assert LearnSettings.from_json(LearnSettings(**BOUNDS).to_json()).negative_edits
    traces_dir, out = tmp_path / "traces", tmp_path / "cand"
    domain, problem = str(DOMAINS / "button.pddl"), str(DOMAINS / "button-1.pddl")
    assert main(["traces", "--domain", domain, "--remove", "pressed", problem, "--out", str(traces_dir)]) == 0
    capsys.readouterr()
    assert main(["learn", "--traces", str(traces_dir), "--max-arity", "2", "--out", str(out)]) == 1
    assert ("why: M~ declares :negative-preconditions: --negative-edits lets a model also require a new fact false"
            in capsys.readouterr().out)  # fmt: skip


def test_an_atom_and_its_negation_in_one_operator_is_no_model(button):
    incomplete, _ = button
    space = ModelSpace(incomplete, 1)
    one = canonical_model([canonical_predicate(1, [(0, Part.PRE, (0,))])])
    assert with_edit(one, 0, (0,), (0, Part.NEG, (0,))) is None
    assert with_edit(one, 0, (0,), (0, Part.NEG, (2,))) is not None  # another binding: a model
    enum = ModelEnumerator(space, 1, 2)
    sizes = level_sizes(enum, 3)
    for cost in (1, 2, 3):
        got = list(enum.level(cost))
        assert len(got) == len(set(got))
        assert not any(contradictory(edits) for m in got for _, edits in m)
        assert len(got) == sum(sizes[n][cost] for n in range(3))
    assert any(part == Part.NEG for m in got for _, edits in m for _, part, _ in edits)


def test_the_safe_completion_keeps_the_negative_edit_once_and_no_delete_of_its_predicate(button):
    incomplete, traces = button
    result = learn(incomplete, traces, LearnSettings(method="ss", **BOUNDS))
    for c in result.candidates:
        assert not [e for e in c.unobserved if e.part == Part.NEG and e.atom.predicate == "pred_1"]
        assert not [e for e in c.unobserved if e.part == Part.DEL and e.atom.predicate == "pred_1"]
        press = c.safe.operator("press")
        required_false = [a for a in press.pre_neg if a.predicate == "pred_1"]
        assert required_false == [a for a in press.add if a.predicate == "pred_1"]


def test_learn_prints_writes_and_reads_back_negative_edits(button, tmp_path, capsys):
    traces_dir, out = tmp_path / "traces", tmp_path / "cand"
    domain, problem = str(DOMAINS / "button.pddl"), str(DOMAINS / "button-1.pddl")
    assert main(["traces", "--domain", domain, "--remove", "pressed", problem, "--out", str(traces_dir)]) == 0
    assert main(["learn", "--traces", str(traces_dir), "--max-arity", "2", "--negative-edits", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "+ neg(press): (pred_1 ?b)" in printed
    manifest = json.loads((out / "manifest.json").read_text())
    assert {"operator": "press", "list": "neg", "predicate": "pred_1", "args": ["?b"]} in [
        e for c in manifest["candidates"] for e in c["edits"]
    ]
    incomplete, traces = button
    space = ModelSpace(incomplete, 2)
    back = read_candidates(out)  # each domain re-parsed, its edits read back as a model of the space
    keys = {model_key(space, c.domain, [p.name for p in c.new_predicates]) for c in back.candidates}
    result = learn(incomplete, traces, LearnSettings(method="ss", **BOUNDS))
    assert len(keys) == 3 and keys == {c.model.key for c in result.candidates}
    truth = parse_domain(DOMAINS / "button.pddl")
    verdicts = {compare_models(truth, incomplete, c.domain).verdict for c in back.candidates}
    assert "equal" in verdicts


def test_c3_of_a_model_with_a_negative_edit_is_searched_each_time_and_no_proof_is_kept(button):
    """A task with a negative precondition on a new atom is neither covered by a proven task nor stored as one
    (fewer new atoms can allow more); its search finding no plan is not a refutation."""
    incomplete, traces = button
    space = ModelSpace(incomplete, 2)
    tester = ModelTester(space, traces)
    truth = CandidateModel(space, model_key(space, parse_domain(DOMAINS / "button.pddl"), ["pressed"]))
    assert truth.key == ((1, ((0, Part.ADD, (0,)), (0, Part.NEG, (0,)))),)  # press: add and neg (pred_1 ?b)
    for searches in (1, 2):
        assert all(o.passed for o in tester.test(truth))
        s = tester.c3_stats
        assert (s.searches, s.refuted, s.proven_tasks, s.split_bound) == (searches, 0, 0, 0)
        assert not any(ctx.c3.proven.tasks for ctx in tester.contexts)
    # Without the neg edit: pressing b1 twice is cheaper (C3), found by the search and counted as a refutation.
    add_only = CandidateModel(space, canonical_model([canonical_predicate(1, [(0, Part.ADD, (0,))])]))
    (outcome,) = tester.test(add_only)
    assert not outcome.passed
    assert [(f.kind, [space.domain.operators[op].name for op, _ in f.plan]) for f in outcome.failures] == [
        (FailureKind.CHEAPER, ["press", "press"])
    ]
    assert (tester.c3_stats.searches, tester.c3_stats.refuted) == (3, 1)
