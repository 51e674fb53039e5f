"""`compare_models` and `concretize compare`: candidates against the true model, on hand-made models
whose alignments, edits and verdicts are known."""

from __future__ import annotations

import json

import pytest

from concretize.cli import main
from concretize.data import data_path
from concretize.errors import InputError
from concretize.learning.compare import Aligned, Score, compare_models
from concretize.strips.pddl_io import parse_domain_text

HEAD = """(define (domain blocks) (:requirements :strips :typing) (:types block)
  (:predicates (clear ?x - block) (holding ?x - block) {preds})"""
TRUE = HEAD.format(preds="(on ?x - block ?y - block) (handempty)") + """
  (:action stack :parameters (?a - block ?b - block)
    :precondition (and (holding ?a) (clear ?b) (handempty))
    :effect (and (on ?a ?b) (not (holding ?a)) (not (clear ?b))))
  (:action unstack :parameters (?a - block ?b - block)
    :precondition (and (on ?a ?b) (clear ?a))
    :effect (and (holding ?a) (clear ?b) (not (on ?a ?b)) (not (clear ?a)))))"""


def model(preds: str, stack_pre: str = "", stack_eff: str = "", unstack_pre: str = "", unstack_eff: str = ""):
    return parse_domain_text(
        HEAD.format(preds=preds)
        + f"""
  (:action stack :parameters (?a - block ?b - block)
    :precondition (and (holding ?a) (clear ?b) {stack_pre})
    :effect (and (not (holding ?a)) (not (clear ?b)) {stack_eff}))
  (:action unstack :parameters (?a - block ?b - block)
    :precondition (and (clear ?a) {unstack_pre})
    :effect (and (holding ?a) (clear ?b) (not (clear ?a)) {unstack_eff})))"""
    )


M_STAR = parse_domain_text(TRUE)
M_TILDE = model("")


def test_renamed_predicates_with_their_arguments_swapped_are_the_true_model():
    c = compare_models(
        M_STAR,
        M_TILDE,
        model(
            "(pred_1 ?a1 - block ?a2 - block) (pred_2)",
            stack_pre="(pred_2)",
            stack_eff="(pred_1 ?b ?a)",
            unstack_pre="(pred_1 ?b ?a)",
            unstack_eff="(not (pred_1 ?b ?a))",
        ),
    )
    assert c.verdict == "equal"
    assert c.alignment == {"pred_1": Aligned("on", (1, 0)), "pred_2": Aligned("handempty", ())}
    assert c.alignment["pred_1"].describe("pred_1") == "pred_1 = on (arguments 2 1)"
    assert [str(e) for e in c.matched] == [
        "add(stack): (on ?a ?b)",
        "pre(stack): (handempty)",
        "del(unstack): (on ?a ?b)",
        "pre(unstack): (on ?a ?b)",
    ]
    assert c.scores == {"pre": Score(2, 2, 2), "add": Score(1, 1, 1), "del": Score(1, 1, 1)}


def test_fewer_edits_of_the_true_ones_are_a_sub_model_and_more_a_super_model():
    sub = compare_models(M_STAR, M_TILDE, model("(pred_1 ?a1 - block ?a2 - block)", unstack_pre="(pred_1 ?a ?b)"))
    assert sub.verdict == "sub-model"
    assert [str(e) for e in sub.missing] == [
        "add(stack): (on ?a ?b)",
        "pre(stack): (handempty)",
        "del(unstack): (on ?a ?b)",
    ]
    assert sub.scores["pre"].precision == 1.0 and sub.scores["pre"].recall == 0.5
    assert sub.scores["add"].precision is None and sub.scores["add"].recall == 0.0
    extra = dict(
        stack_pre="(pred_2)",
        stack_eff="(pred_1 ?a ?b)",
        unstack_pre="(pred_1 ?a ?b)",
        unstack_eff="(not (pred_1 ?a ?b)) (not (pred_2))",
    )
    sup = compare_models(M_STAR, M_TILDE, model("(pred_1 ?a1 - block ?a2 - block) (pred_2)", **extra))
    assert sup.verdict == "super-model"
    assert [str(e) for e in sup.extra] == ["del(unstack): (pred_2)"]
    assert sup.scores["del"] == Score(1, 2, 1)


def test_a_predicate_of_another_arity_aligns_with_nothing_and_the_verdict_is_other():
    c = compare_models(
        M_STAR, M_TILDE, model("(pred_1 ?a1 - block)", stack_eff="(pred_1 ?a)", unstack_pre="(pred_1 ?a)")
    )
    assert c.alignment == {"pred_1": None}
    assert c.verdict == "other"
    assert len(c.matched) == 0 and len(c.missing) == 4 and len(c.extra) == 2
    assert c.overall == Score(0, 2, 4)


def test_two_invented_predicates_never_align_with_the_same_missing_one():
    c = compare_models(
        M_STAR,
        M_TILDE,
        model(
            "(pred_1 ?a1 - block ?a2 - block) (pred_2 ?a1 - block ?a2 - block)",
            stack_eff="(pred_1 ?a ?b) (pred_2 ?a ?b)",
            unstack_pre="(pred_2 ?a ?b)",
        ),
    )
    assert c.alignment == {"pred_1": None, "pred_2": Aligned("on", (0, 1))}
    assert [str(e) for e in c.extra] == ["add(stack): (pred_1 ?a ?b)"]


def test_a_true_domain_that_is_not_m_tilde_plus_predicates_is_an_error():
    other = parse_domain_text(TRUE.replace("(:action unstack", "(:action unstack2"))
    with pytest.raises(InputError) as info:
        compare_models(other, M_TILDE, M_TILDE)
    assert "actions only in it: unstack2; only in M~: unstack" in info.value.message


@pytest.fixture(scope="module")
def packing_candidates(tmp_path_factory):
    d = tmp_path_factory.mktemp("cmp")
    problems = [str(data_path("packing", f"{n}.pddl")) for n in ("paper", "train2")]
    domain = str(data_path("packing", "domain.pddl"))
    assert main(["traces", "--domain", domain, "--remove", "not_fragile", *problems, "--out", str(d / "t")]) == 0
    assert main(["learn", "--traces", str(d / "t"), "--init-facts", "1", "--out", str(d / "c")]) == 0
    return domain, d / "c"


def test_compare_command_prints_each_candidate_and_the_counts(packing_candidates, capsys):
    domain, cands = packing_candidates
    capsys.readouterr()
    assert main(["compare", "--true-domain", domain, "--candidates", str(cands)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("M* has 1 predicate(s) M~ lacks: not_fragile\n")
    assert (
        "candidate 2 (candidate_02.pddl, weight 0.200): equal\n    pred_1 = not_fragile\n"
        "    edits: 1 matched, 0 missing, 0 extra\n    pre precision 1/1 recall 1/1; add -; del -\n" in out
    )
    assert out.endswith("5 candidate(s): 1 equal, 0 sub-model, 0 super-model, 4 other\n")
    assert main(["compare", "--true-domain", domain, "--candidates", str(cands), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["counts"] == {"equal": 1, "sub-model": 0, "super-model": 0, "other": 4}
    assert report["candidates"][1]["alignment"] == {"pred_1": {"predicate": "not_fragile", "order": [0]}}
    assert report["candidates"][1]["scores"]["pre"] == {
        "matched": 1,
        "candidate": 1,
        "true": 1,
        "precision": 1.0,
        "recall": 1.0,
    }


def test_compare_exits_1_when_no_candidate_is_the_true_model(packing_candidates, tmp_path, capsys):
    _, cands = packing_candidates
    wider = tmp_path / "m.pddl"
    text = data_path("packing", "domain.pddl").read_text()
    pre = "(box_open ?b) (not_fragile ?i2)"
    wider.write_text(text.replace(pre, f"{pre} (not_fragile ?i1)"))
    assert main(["compare", "--true-domain", str(wider), "--candidates", str(cands)]) == 1
    assert capsys.readouterr().out.endswith("5 candidate(s): 0 equal, 2 sub-model, 0 super-model, 3 other\n")
