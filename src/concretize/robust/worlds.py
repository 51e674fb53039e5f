"""Worlds: the candidate models with their start-state completions (paper III.H, docs/spec.md §5).

A world is a candidate model M_i together with a completion mu of the projected
problem's start state (a set of ground atoms of M_i's new predicates). Its
probability is the model's weight times the completion's probability.

`--init-completions learned` (the default) takes the bound of the learning run,
|mu| <= init_facts, every such mu of a model equally likely; `powerset` is the
paper's compilation, every subset of the new ground atoms equally likely. In both
modes mu ranges over the new atoms that some ground action requires: an atom no
precondition mentions changes no outcome, and since the powerset distribution is a
fair coin per atom, leaving such atoms out changes no probability either.

All worlds share the grounding of M~: a candidate is M~ plus atoms of new
predicates, so its edits are extra precondition / add / delete bits on M~'s ground
actions. Ground actions of M~ that are not relaxed-reachable in M~ can never apply
in any world (every world's state, restricted to M~'s facts, is reachable in M~).

With `caution` C > 0, each candidate that has unobserved edits (learning/completion.py)
stands for two models: itself with the share 1 - C of its weight, and its safe
completion with the share C, over one family of completions mu (the atoms either
model requires). Each world of the completion has a *twin*, the candidate's world
with the same mu, and it counts as a success only if the plan reaches the goal in it
skipping exactly the steps it skips in the twin. Then the plan's run is the same in
every model between the candidate and its completion (any subset of the unobserved
preconditions and deletes): each step the completion applies, all of them apply
(their preconditions are fewer, their new atoms more), each step the candidate skips,
all of them skip, so the state of M~'s facts, and the goal, are the same. A plan that
succeeds in a completion world works whether or not each untested constraint exists.

When the number of worlds exceeds a cap, `samples` worlds are drawn instead, each
with probability count / samples, and `estimate` re-estimates a plan's success on
a fresh sample with a 95% (Wilson) confidence interval.
"""

from __future__ import annotations

import math
import random
import time
from collections import Counter
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import combinations

from concretize.errors import InputError, SettingError
from concretize.learning.candidates import Candidate, CandidateSet
from concretize.learning.invariants import AtMostOne
from concretize.planning.grounding import FALSE_FACT, Task, ground
from concretize.robust import COMPLETIONS
from concretize.strips.model import EQUALS, Atom, Domain, Operator, Part, Problem

DEFAULT_MAX_WORLDS = 4096
DEFAULT_CAUTION = Fraction(1, 2)
DEFAULT_SAMPLES = 2000
# The most worlds held at once, enumerated or drawn: each is a state, a probability and a run of the plan per
# expansion; past this the world set would not fit the memory nor any time limit (it was built before the clock).
MOST_WORLDS = 200_000
REDRAWS = 100  # a sampled start completion breaking a safe completion's invariant is drawn again at most this often
Z95 = 1.959963984540054


@dataclass
class WorldModel:
    """One candidate model as masks over M~'s ground actions."""

    index: int  # position in the candidate set
    name: str  # its file in the candidate directory
    domain: Domain
    weight: Fraction
    pre: list[int]
    add: list[int]
    delete: list[int]
    relevant: list[int]  # single-bit masks: the new atoms some ground action requires
    pre_neg: list[int]  # M~'s negative preconditions and the model's own
    safe: bool = False  # the candidate's safe completion rather than the candidate itself
    twin: int | None = None  # safe: the index (in WorldSet.models) of the candidate it completes
    invariants: tuple[AtMostOne, ...] = ()  # safe: what no trace state broke (learning/invariants.py)
    limits: list[int] = field(default_factory=list)  # the invariants as fact masks of which at most one may hold

    def breaks(self, state: int) -> bool:
        """Whether the state breaks one of the model's invariants."""
        for mask in self.limits:
            x = state & mask
            if x & (x - 1):
                return True
        return False


@dataclass(frozen=True)
class World:
    """A candidate model with one start-state completion and its probability."""

    model: int  # index into WorldSet.models
    mu: int  # bitset of the new atoms true at the start
    probability: Fraction
    init: int
    twin: int | None = None  # a safe completion's world: the index of the candidate's world with the same mu


@dataclass(frozen=True)
class Family:
    """The completions of one model: subsets of `bits` of size <= max_size (None: any size)."""

    bits: tuple[int, ...]
    max_size: int | None

    def __len__(self) -> int:
        n = len(self.bits)
        if self.max_size is None or self.max_size >= n:
            return 2**n
        return sum(math.comb(n, k) for k in range(self.max_size + 1))

    def members(self):
        top = len(self.bits) if self.max_size is None else min(self.max_size, len(self.bits))
        for size in range(top + 1):
            for combo in combinations(self.bits, size):
                yield sum(combo)

    def sample(self, rng: random.Random) -> int:
        n = len(self.bits)
        if self.max_size is None or self.max_size >= n:
            return sum(b for b in self.bits if rng.random() < 0.5)
        sizes = list(range(self.max_size + 1))
        size = rng.choices(sizes, weights=[math.comb(n, k) for k in sizes])[0]
        return sum(rng.sample(self.bits, size))


@dataclass(frozen=True)
class Estimate:
    """A success probability estimated on sampled worlds, with its 95% Wilson interval."""

    probability: float
    low: float
    high: float
    samples: int

    def to_json(self) -> dict:
        return {"estimate": self.probability, "ci95": [self.low, self.high], "samples": self.samples}


@dataclass
class WorldSet:
    """The worlds of a candidate set on one projected problem."""

    task: Task
    models: list[WorldModel]
    worlds: list[World]
    completions: str
    population: int  # number of (model, start completion) pairs, before invariants rule some out
    exact: bool  # False: `worlds` is a sample of `samples` draws
    samples: int = 0
    seed: int = 0
    families: list[Family] = field(default_factory=list)
    caution: Fraction = Fraction(0)  # the share of each candidate's weight on its safe completion

    @property
    def safe_models(self) -> int:
        """How many of the models are safe completions."""
        return sum(m.safe for m in self.models)

    @property
    def actions(self):
        return self.task.actions

    def mu_atoms(self, world: World) -> list[Atom]:
        return self.task.atoms_of(world.mu)

    def describe(self, world: World) -> str:
        """E.g. `candidate_02.pddl + (pred_1 book)`, or `candidate_01.pddl` with no unknown start fact."""
        mu = " ".join(map(str, self.mu_atoms(world)))
        name = self.models[world.model].name
        return f"{name} + {mu}" if mu else f"{name} (no unknown start fact)"

    def draw(self, n: int, rng: random.Random, deadline: float | None = None) -> Counter:
        """`n` worlds drawn from the full distribution, as (model, mu) counts; fewer when `deadline`
        (a `time.perf_counter()` value) passes first (the counts then sum to the draws made)."""
        weights = [float(m.weight) for m in self.models]
        picks = rng.choices(range(len(self.models)), weights=weights, k=n)
        counts: Counter = Counter()
        for i, m in enumerate(picks):
            if deadline is not None and not i % 1024 and i and time.perf_counter() > deadline:
                break
            counts[(m, self._consistent(m, rng))] += 1
        return counts

    def _consistent(self, m: int, rng: random.Random) -> int:
        """A start completion drawn from model m's family, drawn again (at most REDRAWS times) while it
        breaks one of the model's invariants: such a start state is not a world of a safe completion."""
        model, family = self.models[m], self.families[m]
        mu = family.sample(rng)
        for _ in range(REDRAWS):
            if not model.breaks(mu):
                break
            mu = family.sample(rng)
        return mu

    def estimate(self, succeeds, n: int | None = None, seed: int | None = None) -> Estimate:
        """Estimate P(success) on `n` fresh draws; `succeeds(model, mu)` runs the plan in one world."""
        n = n or self.samples or DEFAULT_SAMPLES
        rng = random.Random(self.seed + 1 if seed is None else seed)
        hits = sum(count for (m, mu), count in self.draw(n, rng).items() if succeeds(m, mu))
        return wilson(hits, n)

    def _pair(self) -> None:
        """Give every world of a safe completion its twin, adding the twin (probability 0) if it is missing."""
        index = {(w.model, w.mu): i for i, w in enumerate(self.worlds)}
        for i, w in enumerate(list(self.worlds)):
            twin_model = self.models[w.model].twin
            if twin_model is None:
                continue
            t = index.get((twin_model, w.mu))
            if t is None:
                t = index[(twin_model, w.mu)] = len(self.worlds)
                self.worlds.append(World(twin_model, w.mu, Fraction(0), w.init))
            self.worlds[i] = World(w.model, w.mu, w.probability, w.init, t)


def wilson(hits: int, n: int) -> Estimate:
    """The estimate hits / n with its 95% Wilson score interval."""
    p = hits / n
    denom = 1 + Z95**2 / n
    centre = (p + Z95**2 / (2 * n)) / denom
    half = Z95 * math.sqrt(p * (1 - p) / n + Z95**2 / (4 * n * n)) / denom
    return Estimate(p, max(0.0, centre - half), min(1.0, centre + half), n)


def require_candidates(cs: CandidateSet) -> None:
    """Raise `InputError` on an empty candidate set."""
    if not cs.candidates:
        raise InputError("the candidate set is empty: learning found no candidate model, there is nothing to plan on")


def build_worlds(
    cs: CandidateSet,
    problem: Problem,
    completions: str = "learned",
    max_worlds: int = DEFAULT_MAX_WORLDS,
    samples: int = DEFAULT_SAMPLES,
    seed: int = 0,
    caution: Fraction | float = 0,
    deadline: float | None = None,
) -> WorldSet:
    """The worlds of `cs` on the projected `problem` (exact up to `max_worlds`, else sampled).

    `caution` is the share of each candidate's weight given to its safe completion (0: the
    paper's worlds, the candidates alone). When `deadline` (a `time.perf_counter()` value)
    passes while the worlds are drawn, the sample is the draws made so far (`samples` says how many).
    """
    caution = check_world_settings(completions, max_worlds, samples, caution)
    require_candidates(cs)
    task = ground(cs.incomplete, problem)
    # A model of weight 0 has only worlds of probability 0: it changes no plan's value.
    models = []
    for i, c in enumerate(cs.candidates):
        if c.weight <= 0:
            continue
        weight = _weight(c)
        if caution and c.safe_file and c.safe is not None:
            own = _world_model(task, cs.incomplete, c.domain, c.file, i, weight * (1 - caution))
            safe = _world_model(task, cs.incomplete, c.safe, c.safe_file, i, weight * caution, True, len(models),
                                _copies(c))  # fmt: skip
            own.relevant = safe.relevant = sorted(set(own.relevant) | set(safe.relevant))
            safe.invariants = c.invariants
            models += [own, safe]
        else:
            models.append(_world_model(task, cs.incomplete, c.domain, c.file, i, weight))
    if not any(m.weight for m in models):
        raise InputError("every candidate has weight 0: there is nothing to plan on")
    for m in models:  # every fact of the task is known now
        m.limits = _limits(task, m.domain, m.invariants)
    # Weights are normalised counts written as floats: recover the fractions, so that
    # world masses are exact (and sum to exactly 1).
    total = sum(m.weight for m in models)
    for m in models:
        m.weight /= total
    bound = cs.init_facts_bound if completions == "learned" else None
    families = [Family(tuple(m.relevant), bound) for m in models]
    population = sum(len(f) for f in families)
    if max_worlds >= population > MOST_WORLDS:
        raise SettingError(
            "max_worlds",
            f"{max_worlds:,} asks for all {population:,} worlds exactly, more than the {MOST_WORLDS:,} that can be "
            f"held at once; give at most {MOST_WORLDS:,} (beyond it the worlds are sampled)",
        )
    ws = WorldSet(task, models, [], completions, population, population <= max_worlds, 0, seed, families, caution)
    if ws.exact:
        for mi, (m, fam) in enumerate(zip(models, families, strict=True)):
            # A start state that breaks a safe completion's invariant is not one of its worlds.
            members = [mu for mu in fam.members() if not m.breaks(mu)]  # the empty completion never breaks one
            p = m.weight / len(members)
            ws.worlds.extend(World(mi, mu, p, task.init | mu) for mu in members)
    else:
        counts = ws.draw(samples, random.Random(seed), deadline)
        ws.samples = drawn = sum(counts.values())
        ws.worlds = [World(m, mu, Fraction(c, drawn), task.init | mu) for (m, mu), c in sorted(counts.items())]
    ws._pair()
    return ws


def _limits(task: Task, domain: Domain, invariants) -> list[int]:
    """Each invariant as fact masks: the atoms of its predicate, grouped by the value of its argument.

    (Candidates share the task, and two of them may name predicates of different arities alike.)
    """
    limits = []
    for inv in invariants:
        arity = domain.predicate(inv.predicate).arity
        groups: dict = {}
        for k, atom in enumerate(task.facts):
            if atom.predicate == inv.predicate and len(atom.args) == arity:
                key = None if inv.per is None else atom.args[inv.per]
                groups[key] = groups.get(key, 0) | 1 << k
        limits += [g for g in groups.values() if g & (g - 1)]
    return limits


def check_world_settings(completions: str, max_worlds: int, samples: int, caution: Fraction | float) -> Fraction:
    """Raise a `SettingError` for a world setting out of range; returns the caution as a fraction."""
    if completions not in COMPLETIONS:
        raise SettingError("init_completions", f"must be one of {', '.join(COMPLETIONS)}, got '{completions}'")
    for name, value in (("max_worlds", max_worlds), ("samples", samples)):
        if value < 1:
            raise SettingError(name, f"must be at least 1, got {value}")
    if samples > MOST_WORLDS:
        raise SettingError("samples", f"must be at most {MOST_WORLDS:,} (drawn worlds are held at once), got {samples}")
    return _fraction(caution)


def _fraction(caution: Fraction | float) -> Fraction:
    """The caution as an exact fraction in [0, 1] (a float is read as the decimal it was written as)."""
    if isinstance(caution, float) and not math.isfinite(caution):
        raise SettingError("caution", f"must be between 0 and 1, got {caution}")
    value = caution if isinstance(caution, Fraction) else Fraction(str(caution))
    if not 0 <= value <= 1:
        raise SettingError("caution", f"must be between 0 and 1, got {float(value):g}")
    return value


def _weight(c: Candidate) -> Fraction:
    """The candidate's weight before normalising: the support count; older manifests only have floats."""
    return Fraction(c.support) if c.support > 0 else Fraction(c.weight).limit_denominator(10**9) or Fraction(c.weight)


def _world_model(
    task: Task,
    incomplete: Domain,
    domain: Domain,
    file: str,
    index: int,
    weight: Fraction,
    safe: bool = False,
    twin: int | None = None,
    starts_false: frozenset[str] = frozenset(),
) -> WorldModel:
    """One model's masks; the atoms of `starts_false` (a completion's copies) are false in every start state."""
    name = file or f"candidate {index + 1}{' (safe)' if safe else ''}"
    edits = _edits(incomplete, domain, name, safe)
    old = {p.name for p in incomplete.predicates} | starts_false
    pre, add, dele, neg = [], [], [], []
    relevant = 0  # the new atoms some precondition reads: what a start completion decides
    for a in task.actions:
        extra_pre, extra_add, extra_del, extra_neg = edits.get(a.operator, ((), (), (), ()))
        binding = dict(zip(incomplete.operator(a.operator).parameter_names, a.args, strict=True))
        p, n = _extra_masks(task, extra_pre, extra_neg, binding)
        relevant |= task.mask(
            x.substitute(binding) for x in (*extra_pre, *extra_neg) if x.predicate not in old and x.predicate != EQUALS
        )
        pre.append(a.pre | p)
        neg.append(a.pre_neg | n)
        add.append(a.add | task.mask(x.substitute(binding) for x in extra_add))
        dele.append(a.delete | task.mask(x.substitute(binding) for x in extra_del))
    bits = []
    while relevant:
        low = relevant & -relevant
        bits.append(low)
        relevant ^= low
    return WorldModel(index, name, domain, weight, pre, add, dele, bits, neg, safe, twin)


def _copies(c: Candidate) -> frozenset[str]:
    """The predicates of a candidate's safe completion that the candidate lacks (its link contexts' copies)."""
    return frozenset(p.name for p in c.safe.predicates) - {p.name for p in c.domain.predicates}


def _extra_masks(task: Task, pre, neg, binding: dict[str, str]) -> tuple[int, int]:
    """The extra precondition and negative-precondition masks. A static atom of M~ or an inequality (a
    safe completion's contexts) is decided here: nothing when it holds for the action, the never-true
    fact when not."""
    masks = [0, 0]
    for positive, atoms in ((True, pre), (False, neg)):
        for x in atoms:
            g = x.substitute(binding)
            if x.predicate == EQUALS:
                if (g.args[0] == g.args[1]) != positive:
                    masks[0] |= 1 << task.fact_id(FALSE_FACT)
            elif x.predicate not in task.static_predicates:
                masks[not positive] |= 1 << task.fact_id(g)
            elif (g in task.static_true) != positive:
                masks[0] |= 1 << task.fact_id(FALSE_FACT)
    return masks[0], masks[1]


def _edits(incomplete: Domain, model: Domain, name: str, safe: bool = False) -> dict[str, tuple[tuple[Atom, ...], ...]]:
    """Per operator, the atoms `model` adds to its lists; raises unless it is M~ plus new-predicate atoms
    (a safe completion may also require M~'s own literals: its contexts, learning/completion.py)."""
    new = {p.name for p in model.predicates} - {p.name for p in incomplete.predicates}
    if {op.name for op in model.operators} != {op.name for op in incomplete.operators}:
        raise InputError(f"{name}: its actions differ from those of the incomplete model")
    if model.constants != incomplete.constants:
        raise InputError(f"{name}: its constants differ from those of the incomplete model")
    edits = {}
    for base in incomplete.operators:
        op = model.operator(base.name)
        _check_extension(base, op, new, name, safe)
        lists = [tuple(a for a in op.atoms(part) if a not in base.atoms(part)) for part in Part]
        for left, right, equal in op.equalities:
            if (left, right, equal) not in base.equalities:
                lists[Part.PRE if equal else Part.NEG] += (Atom(EQUALS, (left, right)),)
        if any(lists):
            edits[base.name] = tuple(lists)
    return edits


def _check_extension(base: Operator, op: Operator, new: set[str], name: str, safe: bool = False) -> None:
    extra = set(op.equalities) - set(base.equalities)  # a safe completion's inequalities (contexts)
    same = op.parameters == base.parameters and set(base.equalities) <= set(op.equalities) and op.cost == base.cost
    same &= not extra or (safe and not any(equal for _, _, equal in extra))
    for part in Part:
        ours = set(op.atoms(part))
        free = safe and part in (Part.PRE, Part.NEG)
        same &= set(base.atoms(part)) <= ours and all(free or a.predicate in new for a in ours - set(base.atoms(part)))
    if not same:
        raise InputError(
            f"{name}: action '{base.name}' is not the incomplete model's action plus atoms of new predicates"
        )


@dataclass(frozen=True)
class WorldRun:
    """A plan executed in one world: success, the skipped steps with their unmet preconditions."""

    success: bool
    skipped: tuple[tuple[int, tuple[str, ...]], ...] = ()  # (0-based step, unmet literals)
    missing: tuple[str, ...] = ()  # goal literals false at the end
    diverged: int | None = None  # a safe completion's world: the first step skipped here or in the twin only
    unseen: tuple[int, str] | None = None  # a safe completion's world: (steps done, the invariant broken)

    def why(self) -> str:
        """One line: the goal literals that fail and the first skipped step."""
        if self.success:
            return "reaches the goal"
        if self.unseen is not None:
            k, what = self.unseen
            return f"after step {k} the state breaks {what}, which held in every state of every trace"
        if self.diverged is not None:
            return (
                f"step {self.diverged + 1} is skipped in the candidate or in its safe completion but not in both: "
                "the plan depends on whether an unobserved edit exists"
            )
        text = f"goal not reached ({' '.join(self.missing)} false at the end)"
        if self.skipped:
            step, unmet = self.skipped[0]
            text += f"; first skipped step {step + 1} (unmet {' '.join(unmet)})"
        return text


def simulate_all(ws: WorldSet, steps) -> list[WorldRun]:
    """The run of `steps` in every world; a safe completion's world succeeds only where it skips as its twin."""
    runs = [simulate(ws, w, steps) for w in ws.worlds]
    for i, w in enumerate(ws.worlds):
        if w.twin is not None:
            runs[i] = paired(runs[i], runs[w.twin])
            m = ws.models[w.model]
            if runs[i].success and m.invariants:
                runs[i] = kept(runs[i], m, ws.task.problem, ws.mu_atoms(w), steps)
    return runs


def kept(run: WorldRun, m: WorldModel, problem: Problem, mu, steps) -> WorldRun:
    """The run judged against the model's invariants, from the start state on (lifted, in its PDDL operators)."""
    for k, state in enumerate(states_in(m.domain, problem, mu, steps)):
        broken = next((inv for inv in m.invariants if inv.broken(state)), None)
        if broken is not None:
            return WorldRun(False, run.skipped, run.missing, unseen=(k, broken.describe()))
    return run


def states_in(domain: Domain, problem: Problem, mu, steps):
    """The states of a GE run (sets of atoms), the start state first."""
    state = set(problem.init) | set(mu)
    yield state
    for name, args in steps:
        op = domain.operator(name)
        binding = dict(zip(op.parameter_names, args, strict=True))
        if _applicable(op, binding, state):
            state = (state - {a.substitute(binding) for a in op.delete}) | {a.substitute(binding) for a in op.add}
        yield state


def _applicable(op: Operator, binding: dict[str, str], state: set) -> bool:
    if any(a.substitute(binding) not in state for a in op.pre):
        return False
    if any(a.substitute(binding) in state for a in op.pre_neg):
        return False
    return all((binding.get(x, x) == binding.get(y, y)) == equal for x, y, equal in op.equalities)


def paired(run: WorldRun, twin: WorldRun) -> WorldRun:
    """A safe completion's run judged against its twin's: a success only with the same skipped steps."""
    mine, theirs = {k for k, _ in run.skipped}, {k for k, _ in twin.skipped}
    if mine == theirs:
        return run
    return WorldRun(False, run.skipped, run.missing, min(mine ^ theirs))


def simulate(ws: WorldSet, world: World, steps) -> WorldRun:
    """Run `steps` ((operator, args) pairs) under GE in the world's own lifted model.

    This reads the candidate's PDDL operators directly, not the shared masks, so it
    is an independent check of what the robust search computes.
    """
    return simulate_in(ws.models[world.model].domain, ws.task.problem, ws.mu_atoms(world), steps)


def simulate_in(domain: Domain, problem: Problem, mu, steps) -> WorldRun:
    """Run `steps` under GE in `domain` from the problem's start state completed by the atoms `mu`."""
    state = set(problem.init) | set(mu)
    skipped = []
    for i, (name, args) in enumerate(steps):
        op = domain.operator(name)
        binding = dict(zip(op.parameter_names, args, strict=True))
        unmet = [str(g) for g in (a.substitute(binding) for a in op.pre) if g not in state]
        unmet += [f"(not {g})" for g in (a.substitute(binding) for a in op.pre_neg) if g in state]
        for left, right, equal in op.equalities:
            lv, rv = binding.get(left, left), binding.get(right, right)
            if (lv == rv) != equal:
                unmet.append(f"(= {lv} {rv})" if equal else f"(not (= {lv} {rv}))")
        if unmet:
            skipped.append((i, tuple(unmet)))
            continue
        state.difference_update(a.substitute(binding) for a in op.delete)
        state.update(a.substitute(binding) for a in op.add)
    missing = [str(g) for g in problem.goal if g not in state]
    missing += [f"(not {g})" for g in problem.goal_neg if g in state]
    return WorldRun(not missing, tuple(skipped), tuple(missing))
