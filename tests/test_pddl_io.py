"""PDDL in and out: round trips on the IPC test corpus (all 23 domains, miconic and storage
included), case-insensitivity, and forms of valid PDDL that the `pddl` grammar alone mishandles."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from concretize.errors import InputError
from concretize.planning.execution import reaches_goal
from concretize.planning.grounding import ground
from concretize.strips.model import PredicateDef, TypedName
from concretize.strips.pddl_io import (
    domain_to_pddl,
    parse_domain,
    parse_domain_text,
    parse_problem,
    parse_problem_text,
    problem_to_pddl,
)
from concretize.strips.plans import parse_plan_text

from conftest import IPC, ipc


def _ipc_domains() -> list[str]:
    """Every domain of the corpus's index.json (all of them are in the STRIPS fragment we read)."""
    return sorted(json.loads((IPC / "index.json").read_text()))


@pytest.mark.slow
@pytest.mark.parametrize("name", _ipc_domains())
def test_ipc_round_trip(name):
    """Every domain and problem is read, and written with `domain_to_pddl`/`problem_to_pddl` reads as the same model."""
    domain = parse_domain(ipc(name))
    text = domain_to_pddl(domain)
    again = parse_domain_text(text, f"{name} (written)")
    assert again == domain
    assert domain_to_pddl(again) == text
    problems = sorted(p for p in (IPC / name).glob("*.pddl") if p.name != "domain.pddl")
    assert problems, f"{name} has no problems"
    for path in problems:
        problem = parse_problem(path, domain)
        written = problem_to_pddl(problem, domain)
        assert parse_problem_text(written, again, f"{path.name} (written)") == problem, path.name


def test_the_index_lists_every_ipc_domain():
    index = json.loads((IPC / "index.json").read_text())
    assert sorted(index) == sorted(d.name for d in IPC.iterdir() if d.is_dir())
    assert len(index) == 23


def test_miconic_declares_types_without_typing_and_is_read_as_typed():
    assert "(:requirements :strips)" in ipc("miconic").read_text()
    domain = parse_domain(ipc("miconic"))
    assert domain.requirements == {":strips", ":typing"}
    assert domain.types.parents == (("floor", "object"), ("passenger", "object"))
    assert domain.predicate("origin").parameters[0].types == ("passenger",)
    problem = parse_problem(ipc("miconic", "p01.pddl"), domain)
    assert {o.types for o in problem.objects} == {("floor",), ("passenger",)}


def test_storage_area_is_a_surface():
    """`area - object` and then `area - surface`: an area is a surface (and so an object)."""
    domain = parse_domain(ipc("storage"))
    assert dict(domain.types.parents)["area"] == "surface"
    assert domain.types.ancestors("storearea") == ("storearea", "area", "surface", "object")
    assert domain.predicate("in").parameters[0].types == ("crate", "storearea")


def test_a_learned_predicate_with_an_object_argument_before_a_typed_one_is_written_as_it_is():
    """The `pddl` formatter alone writes (pred_1 ?a1 ?a2 - box), where ?a1 is a box."""
    domain = parse_domain(ipc("depot"))
    learned = PredicateDef("pred_1", (TypedName("?a1", ("object",)), TypedName("?a2", ("crate",))))
    domain = replace(domain, predicates=tuple(sorted((*domain.predicates, learned), key=lambda p: p.name)))
    text = domain_to_pddl(domain)
    assert "(pred_1 ?a1 - object ?a2 - crate)" in text
    assert parse_domain_text(text) == domain


def test_upper_case_blocksworld_reads_as_lower_case():
    domain = parse_domain(ipc("blocksworld"))
    assert domain.name == "blocks"
    raw = ipc("blocksworld", "p01.pddl").read_text()
    assert "(:INIT (CLEAR B)" in raw  # the file really is upper case
    problem = parse_problem(ipc("blocksworld", "p01.pddl"), domain)
    assert problem.domain_name == "blocks"
    assert sorted(o.name for o in problem.objects) == ["a", "b", "c", "d"]
    assert problem == parse_problem_text(raw.lower(), domain)
    assert problem == parse_problem_text(raw.upper(), parse_domain_text(ipc("blocksworld").read_text().upper()))


def test_upper_case_plan_steps_match_lower_case_objects():
    index = json.loads((IPC / "index.json").read_text())
    steps = index["blocksworld"]["problems"][0]["reference_optimal_plan"]
    domain = parse_domain(ipc("blocksworld"))
    problem = parse_problem(ipc("blocksworld", "p01.pddl"), domain)
    plan = parse_plan_text("\n".join(s.upper() for s in steps) + "\n; COST = 10\n", domain, problem)
    assert plan == parse_plan_text("\n".join(steps), domain, problem)
    assert plan.steps[0] == ("unstack", ("b", "c"))
    task = ground(domain, problem)
    assert reaches_goal(task, [task.action(op, args) for op, args in plan.steps])


DOMAIN = """
(define (domain lamps)
  (:requirements :strips :typing)
  (:types lamp)
  (:predicates (on ?l - lamp) (wired ?l - lamp))
  (:action wire :parameters (?l - lamp) :effect (wired ?l))
  (:action switch :parameters (?l - lamp) :precondition (wired ?l))
  (:action reset :parameters (?l - lamp) :precondition () :effect ()))
"""


def test_actions_without_precondition_or_effect_are_valid():
    """PDDL makes :precondition and :effect optional, and `()` is the empty formula."""
    domain = parse_domain_text(DOMAIN)
    wire, switch, reset = (domain.operator(n) for n in ("wire", "switch", "reset"))
    assert wire.pre == () and [str(a) for a in wire.add] == ["(wired ?l)"]
    assert [str(a) for a in switch.pre] == ["(wired ?l)"] and switch.add == () and switch.delete == ()
    assert reset.pre == () and reset.add == () and reset.delete == ()
    assert parse_domain_text(domain_to_pddl(domain)) == domain


def test_lines_of_errors_after_an_action_without_precondition_are_right():
    """The empty precondition put in for the `pddl` transformer does not move later lines."""
    extra = "(:action reset2 :parameters (?l - lamp)\n  :effect (lit ?l))\n  (:action reset"
    with pytest.raises(InputError) as info:
        parse_domain_text(DOMAIN.replace("(:action reset", extra), "lamps.pddl")
    assert info.value.line == 9
    assert "undeclared predicate 'lit' in the effect of action 'reset2'" in info.value.message


def test_comments_do_not_shift_lines_or_hide_errors():
    text = "; header (\n" + DOMAIN.replace("(:types lamp)", "(:types lamp) ; a comment with ) and (\n (:types bulb)")
    with pytest.raises(InputError) as info:
        parse_domain_text(text, "lamps.pddl")
    assert info.value.line == 6
    assert "a second (:types ...) section" in info.value.message


def test_syntax_errors_from_the_grammar_carry_the_line():
    text = DOMAIN.replace("(:predicates (on ?l - lamp)", "(:predicates (on ?l - lamp ?)")
    with pytest.raises(InputError) as info:
        parse_domain_text(text, "lamps.pddl")
    assert info.value.line == 5
    assert info.value.message.startswith("syntax error in (:predicates ...)")


def test_deep_nesting_is_bad_input_not_a_crash():
    formula = "(and " * 3000 + "(on ?l)" + ")" * 3000
    text = DOMAIN.replace(":precondition (wired ?l)", f":precondition {formula}")
    with pytest.raises(InputError, match="nested too deeply"):
        parse_domain_text(text, "lamps.pddl")


def test_objects_typed_one_by_one_read_as_the_same_grouped_list():
    """Objects typed one by one (the `pddl` package's typed-list reader was quadratic in them) read as grouped."""
    domain = parse_domain_text(
        "(define (domain d) (:requirements :strips :typing) (:types a b - t c - a) (:predicates (p ?x - t))"
        " (:action act :parameters (?x - a) :precondition (p ?x) :effect (not (p ?x))))",
        "d.pddl",
    )
    one_by_one = "o1 - a o2 - b o3 - a o4 - c o5 - b o6 - t"
    grouped = "o1 o3 - a o2 o5 - b o4 - c o6 - t"
    read = [
        parse_problem_text(f"(define (problem x) (:domain d) (:objects {o}) (:init (p o1)) (:goal (p o2)))", domain)
        for o in (one_by_one, grouped)
    ]
    assert read[0].objects == read[1].objects
    assert [(o.name, o.types) for o in read[0].objects] == [
        ("o1", ("a",)), ("o2", ("b",)), ("o3", ("a",)), ("o4", ("c",)), ("o5", ("b",)), ("o6", ("t",))
    ]


CHAIN = (
    "(define (domain chain) (:requirements :strips :typing :action-costs) (:types room)\n"
    " (:predicates (at ?r - room) (connected ?a ?b - room))\n"
    " (:functions (total-cost) - number)\n"
    " (:action move :parameters (?from ?to - room) :precondition (and (at ?from) (connected ?from ?to))\n"
    "  :effect (and (at ?to) (not (at ?from)) (increase (total-cost) 1))))\n"
)


def _chain_problem(init: str) -> str:
    return f"(define (problem c) (:domain chain) (:objects r0 r1 - room)\n (:init {init})\n (:goal (at r1))\n" \
           " (:metric minimize (total-cost)))\n"  # fmt: skip


def test_repeated_start_facts_are_read_once_and_errors_keep_their_lines():
    """200,000 repeats of one start fact took `check` 24 s in the grammar's parser: repeats of an element of
    (:init ...) are blanked before it (a start state is a set), so the problem is the one without them."""
    from concretize.strips.pddl_io import parse_domain_text, parse_problem_text

    domain = parse_domain_text(CHAIN, "d.pddl")
    once = parse_problem_text(_chain_problem("(at r0) (connected r0 r1) (= (total-cost) 0)"), domain, "p.pddl")
    many = _chain_problem("(at r0) " + "(at r0) ( at  r0 )\n" * 1000 + "(connected r0 r1) (= (total-cost) 0)"
                          " (= (total-cost) 0)")  # fmt: skip
    assert replace(parse_problem_text(many, domain, "p.pddl"), file=None) == replace(once, file=None)
    bad = _chain_problem("(at r0) " + "(at r0)\n" * 1000 + "(at r9)")
    with pytest.raises(InputError) as err:
        parse_problem_text(bad, domain, "p.pddl")
    assert err.value.line == 1002 and "r9" in err.value.message
    two = _chain_problem("(at r0) (connected r0 r1) (= (total-cost) 0) (= (total-cost) 0) (= (total-cost) 1)")
    with pytest.raises(InputError, match="given two values, 0 and 1"):
        parse_problem_text(two, domain, "p.pddl")
    unclosed = "(define (problem c) (:domain chain) (:objects r0 r1 - room) (:init (at r0) (at r0)"
    with pytest.raises(InputError):
        parse_problem_text(unclosed, domain, "p.pddl")


def test_plain_start_facts_and_objects_are_read_without_the_pddl_transformer(monkeypatch):
    """The `pddl` package's reader of (:objects ...) and of start facts cost about 0.3 ms per object and per
    fact (10,000 objects and 20,000 facts: 3.8 s of CPU to validate); both are read beside it now."""
    from pddl.parser.problem import ProblemTransformer

    def refuse(self, args):
        raise AssertionError("read by the pddl transformer")

    monkeypatch.setattr(ProblemTransformer, "objects", refuse)
    monkeypatch.setattr(ProblemTransformer, "atomic_formula_name", refuse)
    domain = parse_domain_text(CHAIN, "d.pddl")
    problem = parse_problem_text(_chain_problem("(at r0) (Connected r0  r1)\n(= (total-cost) 0)"), domain, "p.pddl")
    assert [(o.name, o.types) for o in problem.objects] == [("r0", ("room",)), ("r1", ("room",))]
    assert sorted(map(str, problem.init)) == ["(at r0)", "(connected r0 r1)"]
    with pytest.raises(InputError) as err:
        parse_problem_text(_chain_problem("(at r0)\n(connected r0 r7)"), domain, "p.pddl")
    assert err.value.line == 3 and "unknown object 'r7'" in err.value.message


def _read_by_the_grammar(raw: str):
    """The objects and start facts of a problem as the `pddl` package's transformer reads them, whole."""
    from concretize.strips import pddl_io, validation

    text = pddl_io._strip_comments(raw)
    tree = pddl_io._tree("problem", text, "p.pddl")
    validation.sections_in_order(tree, "problem", "p.pddl")
    parsed = pddl_io._transform("problem", tree, "p.pddl")
    objects = tuple(sorted((TypedName(str(o.name), pddl_io._type_tags(o)) for o in parsed.objects),
                           key=lambda o: o.name))  # fmt: skip
    return objects, pddl_io._convert_problem(parsed, text, "p.pddl", objects).init


@pytest.mark.parametrize("name", _ipc_domains())
def test_objects_and_start_facts_read_beside_the_grammar_are_the_grammars(name):
    domain = parse_domain(ipc(name))
    path = min((p for p in (IPC / name).glob("*.pddl") if p.name != "domain.pddl"), key=lambda p: p.stat().st_size)
    problem = parse_problem(path, domain)
    assert (problem.objects, problem.init) == _read_by_the_grammar(path.read_text())


@pytest.mark.parametrize("init", [
    "(at r0) (at r0)(connected r0 r1)",
    "( at\n  r0 )\n(connected   r0 r1) (= (total-cost) 0) (at r0) (= (total-cost) 0)",
    "(connected r0 r1) (= (total-cost) 3) (connected r0 r1) (at r0)",
    "(at r0) (connected r1 r0)(connected r0 r1)(at r0)",
    "",
])  # fmt: skip
def test_start_facts_read_beside_the_grammar_are_the_grammars(init):
    """Facts across lines, repeats, function values between them, no space between elements."""
    domain = parse_domain_text(CHAIN, "d.pddl")
    text = _chain_problem(init)
    problem = parse_problem_text(text, domain, "p.pddl")
    assert problem.init == _read_by_the_grammar(text)[1]
