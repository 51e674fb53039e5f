"""Model-space search: exact candidate sets on small domains and the paper's theorems."""

from __future__ import annotations

import pytest

from concretize.api import learn
from concretize.data import data_path
from concretize.learning.enumeration import ModelEnumerator
from concretize.learning.modelspace import CandidateModel, ModelSpace
from concretize.learning.modeltest import ModelTester
from concretize.learning.settings import LearnSettings
from concretize.planning.backends import BuiltinPlanner, FastDownwardPlanner

from helpers import check_candidate, keys, packing_traces, reference_bf, single_edits, traces_for

PACKING = data_path("packing", "domain.pddl")


def diffs(result) -> list[list[str]]:
    return sorted(sorted(c.model.diff()) for c in result.candidates)


@pytest.fixture(scope="module")
def fd():
    planner = FastDownwardPlanner()
    yield planner
    planner.close()


# --- exact candidate sets ---------------------------------------------------


def test_packing_candidates_with_one_unknown_start_fact():
    # The paper's trace tau: i2 is stacked on the sturdy i1 in b1, the fragile i3 gets b2
    # (8 steps). M~ packs all three into one box in 7, so C3 fails for M~; one precondition
    # on `stack` blocks that plan if exactly one start fact makes tau's own stack possible.
    # Each of these is such a precondition, with the fact it needs:
    #   pred_1(?i2), mu = {pred_1(i1)}: i1 may be stacked on (the true not_fragile);
    #   pred_1(?i1), mu = {pred_1(i2)}: only i2 may be stacked;
    #   pred_1(?i1 ?i2), mu = {pred_1(i2 i1)}: only i2 onto i1;
    #   pred_1(?i1 ?b), mu = {pred_1(i2 b1)}: i2 may be stacked in b1 only;
    #   pred_1(?i2 ?b), mu = {pred_1(i1 b1)}: i1 may be stacked on in b1 only.
    # A precondition on a box alone (pred_1(?b)) does not block the one-box plan,
    # and 0-ary or other operators' preconditions either block the trace or nothing.
    incomplete, traces = packing_traces({"not_fragile"})
    result = learn(incomplete, traces, LearnSettings(method="ss", init_facts=1))
    assert diffs(result) == [
        ["+ pre(stack): (pred_1 ?i1 ?b)", "+ predicate (pred_1 ?a1 - item ?a2 - box)"],
        ["+ pre(stack): (pred_1 ?i1 ?i2)", "+ predicate (pred_1 ?a1 - item ?a2 - item)"],
        ["+ pre(stack): (pred_1 ?i1)", "+ predicate (pred_1 ?a1 - item)"],
        ["+ pre(stack): (pred_1 ?i2 ?b)", "+ predicate (pred_1 ?a1 - item ?a2 - box)"],
        ["+ pre(stack): (pred_1 ?i2)", "+ predicate (pred_1 ?a1 - item)"],
    ]
    by_diff = {tuple(sorted(c.model.diff())): c for c in result.candidates}
    true_model = by_diff[("+ pre(stack): (pred_1 ?i2)", "+ predicate (pred_1 ?a1 - item)")]
    assert [[str(a) for a in mu] for mu in true_model.init_facts["paper"]] == [["(pred_1 i1)"]]
    assert all(c.weight == pytest.approx(0.2) for c in result.candidates)  # one minimal mu each


def test_packing_without_start_facts_has_no_one_edit_explanation():
    # With --init-facts 0 a new precondition on stack can never hold, so the cheapest
    # explanations need an add effect as well; not_fragile itself is not learnable.
    incomplete, traces = packing_traces({"not_fragile"})
    result = learn(incomplete, traces, LearnSettings(method="ss", init_facts=0, max_changes=2))
    assert result.candidates
    assert all(c.model.cost == 2 for c in result.candidates)


def test_coffee_is_two_candidates_not_seven():
    # docs/spec.md §3's example: (pred_1 ?c ?c), (pred_1 ?x - object) bound to ?c and
    # (pred_1 ?c - cup) are one model; the 0-ary (pred_1) is the other.
    incomplete, traces = traces_for("coffee.pddl", {"clean"}, ["coffee-1.pddl"])
    result = learn(incomplete, traces, LearnSettings(method="bf"))
    assert diffs(result) == [
        ["+ add(wash): (pred_1 ?c)", "+ pre(pour): (pred_1 ?c)", "+ predicate (pred_1 ?a1 - cup)"],
        ["+ add(wash): (pred_1)", "+ pre(pour): (pred_1)", "+ predicate (pred_1)"],
    ]
    assert sorted(c.weight for c in result.candidates) == [0.5, 0.5]


def test_coffee_recovered_up_to_renaming_with_two_cups():
    # Two cups: a 0-ary flag set by the first wash would make the second wash useless (C2).
    incomplete, traces = traces_for("coffee.pddl", {"clean"}, ["coffee-2.pddl"])
    result = learn(incomplete, traces, LearnSettings(method="ss"))
    assert diffs(result) == [["+ add(wash): (pred_1 ?c)", "+ pre(pour): (pred_1 ?c)", "+ predicate (pred_1 ?a1 - cup)"]]


def test_printer_cooling_recovered_up_to_renaming():
    # The paper's motivating example: deliver needs the part cooled by apply_coolant.
    incomplete, traces = traces_for("printer.pddl", {"cool"}, ["printer-2.pddl"])
    result = learn(incomplete, traces, LearnSettings(method="ss"))
    assert diffs(result) == [
        ["+ add(apply_coolant): (pred_1 ?p)", "+ pre(deliver): (pred_1 ?p)", "+ predicate (pred_1 ?a1 - part)"]
    ]
    assert result.candidates[0].weight == 1.0


def test_keys_two_removed_predicates_one_new_predicate_suffices():
    # `has` and `unlocked` removed; one predicate over objects links pick -> unlock -> go
    # for both keys and doors (4 edits), which is cheaper in predicates than two.
    incomplete, traces = traces_for("keys.pddl", {"has", "unlocked"}, ["keys-2.pddl"])
    result = learn(incomplete, traces, LearnSettings(method="ss", max_arity=1, max_changes=5))
    assert diffs(result) == [
        [
            "+ add(pick): (pred_1 ?k)",
            "+ add(unlock): (pred_1 ?d)",
            "+ pre(go): (pred_1 ?d)",
            "+ pre(unlock): (pred_1 ?k)",
            "+ predicate (pred_1 ?a1 - object)",
        ]
    ]


# --- theorems -----------------------------------------------------------------

CASES = [
    # (domain, removed, problems, settings)
    ("coffee.pddl", {"clean"}, ["coffee-1.pddl"], {}),
    ("coffee.pddl", {"clean"}, ["coffee-2.pddl"], {}),
    ("coffee.pddl", {"clean"}, ["coffee-1.pddl", "coffee-2.pddl"], {"max_arity": 1}),
    ("printer.pddl", {"cool"}, ["printer-1.pddl"], {}),
    ("printer.pddl", {"cool"}, ["printer-1.pddl", "printer-2.pddl"], {}),
    ("printer.pddl", {"cool", "printed"}, ["printer-1.pddl"], {"max_arity": 1, "max_changes": 4}),
    ("keys.pddl", {"unlocked"}, ["keys-1.pddl"], {}),
    ("keys.pddl", {"has"}, ["keys-2.pddl"], {"max_arity": 1}),
    ("keys.pddl", {"has", "unlocked"}, ["keys-1.pddl"], {"max_arity": 1, "max_changes": 4}),
    (str(PACKING), {"not_fragile"}, [str(data_path("packing", "paper.pddl"))], {"init_facts": 1}),
    (str(PACKING), {"box_open"}, [str(data_path("packing", "paper.pddl"))], {"max_arity": 1}),
    (str(PACKING), {"holding"}, [str(data_path("packing", "demo.pddl"))], {"max_arity": 1}),
    # unknown start facts: a key already held, a part already cool
    ("keys.pddl", {"has"}, ["keys-3.pddl"], {"init_facts": 1, "max_arity": 1}),
    ("keys.pddl", {"has"}, ["keys-2.pddl", "keys-3.pddl"], {"init_facts": 1, "max_arity": 1}),
    ("printer.pddl", {"cool"}, ["printer-2.pddl", "printer-3.pddl"], {"init_facts": 2}),
    ("keys.pddl", {"has", "unlocked"}, ["keys-3.pddl"], {"init_facts": 1, "max_arity": 1, "max_changes": 4}),
]


# The cases of a second or more each are left out of make test-fast.
SLOW = {5, 8, 15}


@pytest.mark.parametrize(
    "domain,removed,problems,settings",
    [pytest.param(*c, marks=pytest.mark.slow) if i in SLOW else c for i, c in enumerate(CASES)],
)
def test_ss_finds_exactly_the_models_bf_finds(domain, removed, problems, settings, fd):
    # Theorem 4 (completeness) with Theorem 3 (soundness): same candidates, same weights.
    incomplete, traces = traces_for(domain, removed, problems)
    bf = learn(incomplete, traces, LearnSettings(method="bf", **settings))
    ss = learn(incomplete, traces, LearnSettings(method="ss", **settings))
    assert bf.complete and ss.complete
    assert bf.candidates, "the case should have candidates within its bounds"
    assert keys(bf) == keys(ss)
    weights = {c.model.key: c.weight for c in bf.candidates}
    assert all(c.weight == pytest.approx(weights[c.model.key]) for c in ss.candidates)
    assert ss.stats.models_searched <= bf.stats.models_searched
    for c in ss.candidates:
        check_candidate(c.model, c.init_facts, traces, [BuiltinPlanner(), fd])


@pytest.mark.parametrize(
    "domain,removed,problems,settings",
    [pytest.param(*c, marks=pytest.mark.slow) if i in SLOW else c for i, c in enumerate(CASES)],
)
def test_bf_returns_what_whole_levels_of_single_edits_return(domain, removed, problems, settings):
    # The independent check of BF's enumeration and of its judging children by their
    # parent's repairs: levels of single-edit successors, every model fully tested.
    incomplete, traces = traces_for(domain, removed, problems)
    s = LearnSettings(method="bf", **settings)
    bf = learn(incomplete, traces, s)
    assert (keys(bf), bf.stats.models_searched) == reference_bf(incomplete, traces, s)


@pytest.mark.parametrize("domain,removed,problems,settings", CASES[:6])
def test_no_model_with_fewer_edits_passes(domain, removed, problems, settings):
    # Minimality, checked by enumerating every model below the candidates' cost
    # level by level, independently of the search's queue and its test cache.
    incomplete, traces = traces_for(domain, removed, problems)
    s = LearnSettings(method="ss", **settings)
    result = learn(incomplete, traces, s)
    cost = min(c.model.cost for c in result.candidates)
    space = ModelSpace(incomplete, s.max_arity)
    tester = ModelTester(space, traces, s.init_facts, BuiltinPlanner())
    level = {()}
    for _ in range(cost):
        for key in level:
            outcomes = tester.test(CandidateModel(space, key))
            assert not all(o.passed for o in outcomes) or len(outcomes) < len(traces)
        level = set().union(*(single_edits(space, k, s.max_arity, s.max_predicates) for k in level))


@pytest.mark.parametrize("domain,removed,problems,settings", [c for c in CASES if len(c[2]) == 1])
def test_os_equals_ss_on_a_single_trace(domain, removed, problems, settings):
    incomplete, traces = traces_for(domain, removed, problems)
    ss = learn(incomplete, traces, LearnSettings(method="ss", **settings))
    os_ = learn(incomplete, traces, LearnSettings(method="os", **settings))
    assert keys(ss) == keys(os_)
    assert os_.stats.fail_earlier_trace == 0


def test_os_reports_candidates_failing_an_earlier_trace_and_recheck_removes_them():
    # The printer without `printed`, 0-ary predicates: trace printer-3 delivers m1, which is cool
    # from the start, so both "print sets a flag that apply_coolant consumes" and "... that deliver
    # consumes" explain it. OS's second iteration tests printer-2 alone and keeps both, but the
    # second fails printer-3 (deliver m1 finds no flag); --recheck also tests printer-3 and drops
    # it, leaving SS's candidate.
    incomplete, traces = traces_for("printer.pddl", {"printed"}, ["printer-3.pddl", "printer-2.pddl"])
    bounds = {"max_arity": 0, "max_changes": 4}
    plain = learn(incomplete, traces, LearnSettings(method="os", **bounds))
    recheck = learn(incomplete, traces, LearnSettings(method="os", recheck=True, **bounds))
    ss = learn(incomplete, traces, LearnSettings(method="ss", **bounds))
    failing = {c.model.key: c.failed_traces for c in plain.candidates if c.failed_traces}
    assert list(failing.values()) == [["printer-3"]]
    assert plain.stats.fail_earlier_trace == 1
    assert [it.candidates for it in plain.stats.iterations] == [2, 2]
    assert [it.candidates for it in recheck.stats.iterations] == [2, 1]
    assert recheck.stats.fail_earlier_trace == 0 and not any(c.failed_traces for c in recheck.candidates)
    assert keys(recheck) == keys(plain) - set(failing) == keys(ss)


def test_budget_stops_the_search_and_says_so():
    incomplete, traces = traces_for("keys.pddl", {"has", "unlocked"}, ["keys-1.pddl"])
    result = learn(incomplete, traces, LearnSettings(method="bf", max_arity=1, max_changes=4, max_models=50))
    assert not result.complete
    # BF judges whole cost levels: M~ and the 30 models of cost 1 (one predicate of arity <= 1);
    # the 246 of cost 2 do not fit in the budget
    assert result.stats.models_searched == 31
    reason = "model budget of 50 reached: BF judges whole cost levels, and the next one has 246 models"
    assert result.stats.stop_reason == reason
    # what was left: the model space within the bounds (listed here), against the 31 judged
    enum = ModelEnumerator(ModelSpace(incomplete, 1), 1, result.settings.max_predicates)
    assert result.stats.model_space == sum(1 for cost in range(5) for _ in enum.level(cost)) == 88_448


def test_bf_honours_the_memory_limit_while_it_enumerates():
    incomplete, traces = traces_for("keys.pddl", {"has", "unlocked"}, ["keys-1.pddl"])
    result = learn(incomplete, traces, LearnSettings(method="bf", max_arity=1, max_changes=4, memory_limit=1))
    assert not result.complete
    assert "memory limit" in result.stats.stop_reason


def test_bf_stops_at_the_memory_limit_before_its_next_expansion(monkeypatch):
    # The peak memory crosses the limit in the middle of the walk (after the fifth model's
    # children were listed): BF stops before it judges another model, with a
    # partial result that says why (issue 12: the limit was not honoured during expansion).
    from concretize.learning import enumeration
    from concretize.learning.methods import context

    incomplete, traces = traces_for("keys.pddl", {"has", "unlocked"}, ["keys-1.pddl"])
    settings = LearnSettings(method="bf", max_arity=1, max_changes=4, memory_limit=100)
    calls, crossing = [], []  # the expansions so far; after how many the peak is above the limit
    judge = enumeration.ModelEnumerator.extensions

    def counted(self, *args, **kwargs):
        calls.append(1)
        return judge(self, *args, **kwargs)

    monkeypatch.setattr(enumeration.ModelEnumerator, "extensions", counted)
    # this process's real peak (the whole test session's) plays no part
    monkeypatch.setattr(context, "peak_memory_mib", lambda: 500.0 if crossing and len(calls) >= crossing[0] else 50.0)
    full = learn(incomplete, traces, settings)
    assert full.complete and len(calls) > 10  # below the limit, the walk expands many more parents
    calls.clear()
    crossing.append(5)
    result = learn(incomplete, traces, settings)
    assert not result.complete and result.stats.stop_reason == "memory limit of 100 MiB reached"
    assert len(calls) == 5
    assert 0 < result.stats.models_searched < full.stats.models_searched


def test_c3_with_fast_downward_gives_the_same_candidates(fd):
    incomplete, traces = traces_for("printer.pddl", {"cool"}, ["printer-1.pddl", "printer-2.pddl"])
    builtin = learn(incomplete, traces, LearnSettings(method="ss"))
    with_fd = learn(incomplete, traces, LearnSettings(method="ss", planner="fd"))
    assert keys(builtin) == keys(with_fd)
