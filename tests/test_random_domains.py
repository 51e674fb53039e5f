"""Theorem 4 on random tiny domains: SS returns exactly BF's weighted candidate set, and BF
what whole levels of single-edit successors return (the independent check of enumeration.py).

Each seed draws small typed STRIPS domains (some with negative preconditions, whose model
space has a fourth list of edits), one or two solvable problems each, removes
one or two predicates that no goal mentions, and learns from the teacher's traces with
random bounds (arity, predicates, unknown start facts). A seed's case is its first draw
where M~ fails the traces and BF finds candidates within the bounds, so every case
compares two non-empty candidate sets.
"""

from __future__ import annotations

import random

import pytest

from concretize.api import learn
from concretize.learning.settings import LearnSettings
from concretize.strips.model import Part

from helpers import reference_bf
from random_cases import MAX_DRAWS, draw_case


def _negative(seed: int) -> bool:
    return seed >= 60


# Seeds 60-101: domains declaring `:negative-preconditions`, whose model space has negative precondition
# edits (seed - 60 is the generator's seed; its seeds 16 and 31 draw no case). make test-fast runs the first 6 of
# each kind.
NEGATIVE_SEEDS = [60 + s for s in range(42) if s not in (16, 31)]
# The negative seeds whose BF candidates include a negative precondition edit (the others' candidates have none):
# the fourth list is not only searched but found. make test-fast also runs 67 and 68 of them.
WITH_NEG_EDIT = {62, 67, 68, 69, 71, 77, 78, 83, 86, 89, 90, 92, 93, 94, 96, 97, 99, 101}


@pytest.mark.parametrize(
    "seed",
    [
        s if s % 60 < 6 or s in (67, 68) else pytest.param(s, marks=pytest.mark.slow)
        for s in [*range(60), *NEGATIVE_SEEDS]
    ],
)
def test_ss_equals_bf_on_a_random_domain(seed):
    rng = random.Random(seed - 60 if _negative(seed) else seed)
    for _ in range(MAX_DRAWS):
        case = draw_case(rng, _negative(seed))
        if case is None:
            continue
        incomplete, traces, settings = case
        bf = learn(incomplete, traces, LearnSettings(method="bf", **settings))
        assert bf.complete
        if bf.candidates:
            break
    else:
        pytest.fail(f"no draw in {MAX_DRAWS} where M~ fails and BF finds candidates")
    neg = any(part == Part.NEG for c in bf.candidates for _, edits in c.model.key for _, part, _ in edits)
    assert neg == (seed in WITH_NEG_EDIT)
    ss = learn(incomplete, traces, LearnSettings(method="ss", **settings))
    assert ss.complete
    assert {c.model.key: pytest.approx(c.weight) for c in ss.candidates} == {
        c.model.key: c.weight for c in bf.candidates
    }
    expected = reference_bf(incomplete, traces, LearnSettings(method="bf", **settings))
    assert ({c.model.key for c in bf.candidates}, bf.stats.models_searched) == expected
