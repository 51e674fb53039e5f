"""Valid PDDL that the `pddl` package alone refuses (tests/valid_inputs/): read, and read right.

Each file is a small edit of the bad-input corpus's valid base (`bad_inputs/ok/`): `- object`
before other names, `(either ... object)`, types without :typing (IPC miconic), a type
declared under object and under another type (IPC storage), a UTF-8 byte-order mark; and, as
Fast Downward's translator reads them: sections out of order (a problem's silently, a domain's
with a warning), requirements and constants a domain uses without declaring them (each with a
warning, LENIENT). The
command line accepts each; the model read is the one the file means; and `learn` on a trace
directory whose domain says `- object` on every argument finds what it finds without them.
"""

from __future__ import annotations

import json
import re
import shutil
import warnings
from pathlib import Path

import pytest

from concretize import cli
from concretize.errors import InputWarning
from concretize.learning.candidates import read_candidates
from concretize.strips.model import OBJECT, TypedName
from concretize.strips.pddl_io import domain_to_pddl, parse_domain, parse_domain_text, parse_problem
from concretize.strips.plans import read_plan

VALID = Path(__file__).resolve().parent / "valid_inputs"
OK = VALID.parent / "bad_inputs" / "ok"

CHECKS = {
    "domain/object-in-predicate.pddl": [],
    "domain/object-in-parameters.pddl": [],
    "domain/object-constant.pddl": [],
    "domain/either-object.pddl": [],
    "domain/types-without-typing.pddl": [],
    "domain/type-also-under-object.pddl": [],
    "domain/byte-order-mark.pddl": ["problem/byte-order-mark.pddl", "--plan", "plan/byte-order-mark.plan"],
    "domain/gripper-object.pddl": ["problem/gripper-1.pddl"],
    "../bad_inputs/ok/domain.pddl": ["problem/object-before-names.pddl", "--plan", "plan/byte-order-mark.plan"],
    "../bad_inputs/ok/domain.pddl ": ["problem/goal-before-init.pddl", "--plan", "plan/byte-order-mark.plan"],
    "../bad_inputs/ok/domain.pddl  ": ["problem/objects-last.pddl", "--plan", "plan/byte-order-mark.plan"],
}


# Read as Fast Downward's translator reads them, each assumption with a warning naming its line.
LENIENT = {
    "domain/not-without-requirement.pddl": [
        "domain/not-without-requirement.pddl:21: the negative literal (not (free ?r)) in the precondition of action "
        "'drop' needs the requirement :negative-preconditions, which the domain does not declare; read as declared"
    ],
    "domain/equality-without-requirement.pddl": [
        "domain/equality-without-requirement.pddl:13: the equality (= ?from ?to) in the precondition of action "
        "'move' needs the requirement :equality, which the domain does not declare; read as declared"
    ],
    "domain/constant-not-declared.pddl": [
        "domain/constant-not-declared.pddl:13: constant 'garage' in the precondition of action 'move' is not "
        "declared in (:constants ...); read as a constant of type room"
    ],
    "domain/types-after-predicates.pddl": [
        "domain/types-after-predicates.pddl:10: (:types ...) comes after (:predicates ...); read in PDDL's order"
    ],
    "domain/constants-without-section.pddl": [
        "domain/constants-without-section.pddl:12: constant 'hall' in the precondition of action 'move' is not "
        "declared in (:constants ...); read as a constant of type room",
        "domain/constants-without-section.pddl:12: the negative literal (not (door ?to hall)) in the precondition of "
        "action 'move' needs the requirement :negative-preconditions, which the domain does not declare; read as "
        "declared",
    ],
}


def test_every_valid_input_is_checked():
    files = {str(p.relative_to(VALID)) for sub in ("domain", "problem", "plan") for p in (VALID / sub).iterdir()}
    used = set(CHECKS) | set(LENIENT) | {a for args in CHECKS.values() for a in args if not a.startswith("--")}
    assert files - used == {"problem/gripper-2.pddl"}  # read by the learn test below


@pytest.mark.parametrize("domain", sorted(CHECKS))
def test_check_accepts_it(domain, monkeypatch, capsys):
    monkeypatch.chdir(VALID)
    code = cli.main(["check", domain.strip(), *CHECKS[domain]])
    out = capsys.readouterr()
    assert code == 0, out.err
    assert out.err == ""
    lines = out.out.splitlines()
    assert len(lines) == 1 + sum(not a.startswith("--") for a in CHECKS[domain])
    if "--plan" in CHECKS[domain]:
        assert lines[-1].endswith("3 steps, cost 3; GE: valid; strict: valid")


def _domain(name: str):
    return parse_domain(VALID / "domain" / name)


def _parameters(domain, operator: str) -> list[tuple[str, tuple[str, ...]]]:
    return [(p.name, p.types) for p in domain.operator(operator).parameters]


def _round_trips(domain) -> None:
    assert parse_domain_text(domain_to_pddl(domain)) == domain


def test_object_before_other_names_in_a_predicate():
    domain = _domain("object-in-predicate.pddl")
    assert domain.predicate("holding").parameters == (TypedName("?r", (OBJECT,)), TypedName("?b", ("box",)))
    assert "(holding ?r - object ?b - box)" in domain_to_pddl(domain)  # not `(holding ?r ?b - box)`
    _round_trips(domain)


def test_object_before_other_names_in_parameters():
    domain = _domain("object-in-parameters.pddl")
    assert _parameters(domain, "move") == [("?r", ("robot",)), ("?from", (OBJECT,)), ("?to", ("room",))]
    assert ":parameters (?r - robot ?from - object ?to - room)" in domain_to_pddl(domain)
    _round_trips(domain)


def test_object_before_other_names_in_constants_and_objects():
    domain = _domain("object-constant.pddl")
    assert {c.name: c.types for c in domain.constants} == {"nowhere": (OBJECT,), "hall": ("room",)}
    _round_trips(domain)
    problem = parse_problem(VALID / "problem" / "object-before-names.pddl", parse_domain(OK / "domain.pddl"))
    assert {o.name: o.types for o in problem.objects}["nowhere"] == (OBJECT,)
    assert {o.name: o.types for o in problem.objects}["kitchen"] == ("room",)


def test_either_with_object_is_object():
    domain = _domain("either-object.pddl")
    assert domain.predicate("in").parameters[0] == TypedName("?b", (OBJECT,))


def test_types_without_typing_are_read_as_declared_with_it():
    """IPC miconic's form: `(:requirements :strips)` and (:types ...); the same model as with :typing."""
    assert _domain("types-without-typing.pddl") == parse_domain(OK / "domain.pddl")


def test_a_type_declared_under_object_and_under_another_type_has_the_other_parent():
    """IPC storage's form: `room ... - object` and `room - box`: a room is a box."""
    domain = _domain("type-also-under-object.pddl")
    assert dict(domain.types.parents) == {"room": "box", "box": OBJECT, "robot": OBJECT}
    _round_trips(domain)


def test_a_byte_order_mark_changes_nothing():
    domain = _domain("byte-order-mark.pddl")
    assert (VALID / "domain" / "byte-order-mark.pddl").read_bytes().startswith(b"\xef\xbb\xbf")
    assert domain == parse_domain(OK / "domain.pddl")
    problem = parse_problem(VALID / "problem" / "byte-order-mark.pddl", domain)
    assert problem == parse_problem(OK / "problem.pddl", domain)
    plan = read_plan(VALID / "plan" / "byte-order-mark.plan", domain, problem)
    assert plan == read_plan(OK / "plan.plan", domain, problem)
    assert plan.line_numbers == (2, 3, 4)


def test_an_untyped_domain_with_object_on_every_argument_is_the_untyped_domain():
    text = (VALID / "domain" / "gripper-object.pddl").read_text()
    assert len(re.findall(r"\?[\w-]+ - object", text)) == 17
    plain = parse_domain_text(re.sub(r"\s+-\s+object\b", "", text))
    assert _domain("gripper-object.pddl") == plain
    assert plain.requirements == frozenset() and plain.types.parents == ()


def _learn(traces: Path, out: Path) -> dict:
    assert cli.main(["learn", "--traces", str(traces), "--out", str(out)]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    return {key: [c[key] for c in manifest["candidates"]] for key in ("weight", "edits", "init_facts", "diff")}


def test_learn_with_object_annotations_finds_the_candidates_found_without(tmp_path, capsys):
    """The gripper M~ without `carry`, with `- object` on every argument and without them."""
    annotated = VALID / "traces" / "gripper-object"
    plain = tmp_path / "plain"
    shutil.copytree(annotated, plain)
    text = (annotated / "domain.pddl").read_text()
    (plain / "domain.pddl").write_text(re.sub(r"\s+-\s+object\b", "", text))
    assert re.search(r"\?[\w-]+ - object", text)
    assert not re.search(r"\?[\w-]+ -", (plain / "domain.pddl").read_text())

    found = _learn(annotated, tmp_path / "from-annotated")
    assert found == _learn(plain, tmp_path / "from-plain")
    assert found["weight"] == [0.5, 0.5]
    capsys.readouterr()
    domains = [c.domain for c in read_candidates(tmp_path / "from-annotated").candidates]
    assert [p.parameters for d in domains for p in d.predicates if p.name == "pred_1"] == [
        (TypedName("?a1"),),
        (TypedName("?a1"), TypedName("?a2")),
    ]


@pytest.mark.parametrize("domain", sorted(LENIENT))
def test_check_accepts_what_planners_accept_and_warns_of_each_assumption(domain, monkeypatch, capsys):
    monkeypatch.chdir(VALID)
    code = cli.main(["check", domain, "../bad_inputs/ok/problem.pddl"])
    out = capsys.readouterr()
    assert code == 0, out.err
    assert out.err.splitlines() == [f"concretize: warning: {w}" for w in LENIENT[domain]]


def test_what_a_domain_uses_without_declaring_it_is_in_the_model_read():
    base = parse_domain(OK / "domain.pddl")
    with pytest.warns(InputWarning):
        negative = _domain("not-without-requirement.pddl")
    assert negative.requirements == base.requirements | {":negative-preconditions"}
    assert [str(a) for a in negative.operator("drop").pre_neg] == ["(free ?r)"]
    with pytest.warns(InputWarning):
        equality = _domain("equality-without-requirement.pddl")
    assert ":equality" in equality.requirements
    assert equality.operator("move").equalities == (("?from", "?to", False),)
    with pytest.warns(InputWarning):
        constant = _domain("constant-not-declared.pddl")
    assert {c.name: c.types for c in constant.constants} == {"garage": ("room",), "hall": ("room",)}
    with pytest.warns(InputWarning):
        no_section = _domain("constants-without-section.pddl")
    assert no_section.constants == (TypedName("hall", ("room",)),)
    for domain in (negative, equality, constant, no_section):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # the model as written declares all of it
            _round_trips(domain)


def test_sections_out_of_order_are_the_same_domain_and_problem():
    domain = parse_domain(OK / "domain.pddl")
    with pytest.warns(InputWarning, match=r"\(:types \.\.\.\) comes after \(:predicates \.\.\.\)"):
        assert _domain("types-after-predicates.pddl") == domain
    for name in ("goal-before-init.pddl", "objects-last.pddl"):
        assert parse_problem(VALID / "problem" / name, domain) == parse_problem(OK / "problem.pddl", domain)
