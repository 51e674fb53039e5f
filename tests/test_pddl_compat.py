"""The rewrite of valid domains that the `pddl` package refuses (`pddl_compat`), and the package under it.

The rewrite keeps every line, so the package's lines are the file's; `shown` keeps every
offset of the rewritten text. The `pddl` package (pinned) must still refuse each form as
written and read it as rewritten: when a new version reads a form by itself, the test
below says which rewrite can go; when it stops reading a rewritten form, it says which
broke. `validation` reads the package's grammar rules by name: the last test lists them.
"""

from __future__ import annotations

import re
from collections import Counter
from pathlib import Path

import pytest

from concretize.errors import InputError
from concretize.strips.pddl_compat import readable_domain
from concretize.strips.pddl_io import _grammar, _strip_comments, parse_domain_text

from conftest import IPC

TESTS = Path(__file__).resolve().parent
VALID = TESTS / "valid_inputs" / "domain"

LAMPS = """(define (domain lamps)
  (:requirements :strips :typing)
  (:types lamp)
  (:predicates (on ?l - lamp) (wired ?l - lamp))
  (:action wire :parameters (?l - lamp) :effect (wired ?l))
  (:action switch :parameters (?l - lamp) :precondition (wired ?l))
  (:action reset :parameters (?l - lamp)))
"""
ROADS = """(define (domain roads)
  (:requirements :strips :typing :action-costs)
  (:types place)
  (:predicates (at ?p - place))
  (:functions (total-cost) - number (length ?from ?to - place) - number)
  (:action go :parameters (?from ?to - place) :precondition (at ?from)
    :effect (and (at ?to) (not (at ?from)) (increase (total-cost) (length ?from ?to)))))
"""


def _corpus() -> list[Path]:
    files = sorted(TESTS.glob("*_inputs/**/*.pddl")) + sorted((TESTS / "domains").glob("*.pddl"))
    return files + sorted(IPC.glob("*/domain.pddl"))


_WORD = re.compile(r"[^\s()]+")
INSERTED = {":requirements", ":typing", ":numeric-fluents", ":types", "object", ":precondition", ":effect"}


def test_every_line_stays_where_it_was():
    """Line by line, the rewrite only inserts words or blanks out a type declared again elsewhere."""
    checked = 0
    for path in _corpus():
        text = _strip_comments(path.read_text(encoding="utf-8"))
        readable = readable_domain(text)
        assert readable.text.count("\n") == text.count("\n"), path
        assert len(readable.shown) == len(readable.text), path
        if readable.placeholder:
            assert readable.placeholder not in text and readable.placeholder not in readable.shown, path
        types = re.search(r"\(:types[^)]*\)", readable.shown)
        declared = set(_WORD.findall(types.group())) if types else set()
        for before, after in zip(text.split("\n"), readable.shown.split("\n"), strict=True):
            before_words, after_words = Counter(_WORD.findall(before)), Counter(_WORD.findall(after))
            assert set(after_words - before_words) <= INSERTED, (path, before, after)
            assert set(before_words - after_words) <= declared | {"-"}, (path, before, after)
        checked += 1
    assert checked >= 60


def test_the_rewrite_of_each_form():
    g = readable_domain(_strip_comments((VALID / "gripper-object.pddl").read_text()))
    assert g.placeholder == "obj000" and g.added == {":typing"}
    assert "(define (domain gripper-strips) (:requirements :typing) (:types obj000)" in g.text
    assert "(at ?b - obj000 ?r - obj000)" in g.text and "(at ?b - object ?r - object)" in g.shown

    lamps = readable_domain(LAMPS).text
    assert ":parameters (?l - lamp) :precondition () :effect (wired ?l))" in lamps
    assert ":parameters (?l - lamp) :precondition (wired ?l) :effect ())" in lamps
    assert ":parameters (?l - lamp) :precondition () :effect ()))" in lamps

    roads = readable_domain(ROADS)
    assert roads.added == {":numeric-fluents"} and "(:requirements :numeric-fluents :strips" in roads.text

    storage = _strip_comments((VALID / "type-also-under-object.pddl").read_text())
    assert "(:types      box robot - object\n          room - box)" in readable_domain(storage).text

    either = readable_domain(_strip_comments((VALID / "either-object.pddl").read_text()))
    assert "(either box obj000)" in either.text and "(:types room box robot - object obj000)" in either.text


def test_a_placeholder_never_clashes_with_a_name_of_the_file():
    text = LAMPS.replace("lamp", "obj000").replace("(:types obj000)", "(:types obj000 obj001)")
    text = text.replace("(on ?l - obj000)", "(on ?l - object)")
    readable = readable_domain(text)
    assert readable.placeholder == "obj002"
    domain = parse_domain_text(text)
    assert domain.predicate("on").parameters[0].types == ("object",)
    assert domain.types.names == {"object", "obj000", "obj001"}


def test_messages_quote_object_not_the_placeholder():
    text = LAMPS.replace("(wired ?l - lamp))", "(wired ?l - lamp))\n  (:functions (weight ?x - object ?l - lamp))")
    with pytest.raises(InputError) as info:
        parse_domain_text(text, "lamps.pddl")
    assert info.value.line == 5
    assert "the function (weight ?x - object ?l - lamp) is not supported" in info.value.message


@pytest.mark.parametrize(
    "old,new,line,message",
    [
        ("(:types lamp)", "(:types (lamp))", 3, "syntax error in (:types ...): unexpected '('"),
        ("(:requirements :strips :typing)", "(:requirements)", 2, "syntax error in (:requirements ...): unexpected"),
        ("(:types lamp)", "(:types lamp - object lamp)", 3, "type 'lamp' is declared twice in (:types ...) (first"),
    ],
)
def test_what_the_parser_refuses_is_not_rewritten(old, new, line, message):
    """A malformed (:types ...) or (:requirements ...), or a type twice under object, is the file's error."""
    text = LAMPS.replace("(on ?l - lamp)", "(on ?x - object ?l - lamp)").replace(old, new)
    with pytest.raises(InputError) as info:
        parse_domain_text(text, "lamps.pddl")
    assert (info.value.line, info.value.message[: len(message)]) == (line, message)


FORMS = {
    "object before other names in a predicate": (VALID / "object-in-predicate.pddl", "not in available types"),
    "object before other names in parameters": (VALID / "object-in-parameters.pddl", "not in available types"),
    "object before other names in constants": (VALID / "object-constant.pddl", "not in available types"),
    "(either ... object)": (VALID / "either-object.pddl", "not in available types"),
    "untyped, object on every argument": (VALID / "gripper-object.pddl", "typing requirement is not specified"),
    "types without :typing": (VALID / "types-without-typing.pddl", ":typing not found"),
    "a type also under object": (VALID / "type-also-under-object.pddl", "duplicate name 'room'"),
    "no :precondition or :effect": (LAMPS, "'NoneType' object is not subscriptable"),
    "a cost function without :numeric-fluents": (ROADS, "numeric-fluents requirement is not specified"),
}


@pytest.mark.slow
@pytest.mark.parametrize("form", sorted(FORMS))
def test_the_pddl_package_needs_the_rewrite_and_reads_it(form):
    from pddl.parser.domain import DomainParser

    source, refusal = FORMS[form]
    text = _strip_comments(source.read_text() if isinstance(source, Path) else source)
    with pytest.raises(Exception) as info:  # the package raises several kinds
        DomainParser()(text)
    assert refusal in str(info.value), f"the `pddl` package now reads {form}: drop its rewrite in pddl_compat"
    DomainParser()(readable_domain(text).text)  # the rewritten form is read


# What `validation` reads of the package's grammar: rules and terminals by name, and the
# children of an action by position ((:action NAME :parameters (...) :precondition ... :effect ...)).
RULES = {
    *("requirements", "types", "constants", "predicates", "functions", "action_def", "derived_predicates"),
    *("objects", "init", "goal", "metric_spec"),
    *("typed_list_variable", "atomic_formula_term", "num_effect", "f_head"),
    *("atomic_function_skeleton", "basic_function_term"),
}
TERMINALS = {"LPAR", "RPAR", "NAME", "TYPE_SEP", "OBJECT", "EQUAL_OP", "INCREASE", "PARAMETERS", "EFFECT"}


def test_the_grammar_has_every_rule_and_terminal_validation_reads():
    grammar = _grammar()
    assert {r.origin.name for r in grammar.rules} >= RULES
    assert {t.name for t in grammar.terminals} >= TERMINALS
    tree = grammar.parse(readable_domain(LAMPS).text, start="domain")
    action = next(tree.find_data("action_def"))
    assert [str(t) for t in action.children[1:4]] == [":action", "wire", ":parameters"]
    assert action.children[4].children[1].data == "typed_list_variable"
    keyword, precondition, _, effect = action.children[5].children
    assert str(keyword) == ":precondition" and precondition.data == "emptyor_pregd" and effect is not None
