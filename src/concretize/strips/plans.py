"""Plans in IPC format: one `(action arg ...)` per line, `;` comments, any case."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from concretize.errors import InputError
from concretize.strips.model import Domain, Problem

Step = tuple[str, tuple[str, ...]]

_STEP = re.compile(r"^\s*(?:\d+(?:\.\d+)?\s*:\s*)?\(\s*([^\s()]+)((?:\s+[^\s()]+)*)\s*\)\s*(?:\[[^\]]*\])?\s*$")


@dataclass(frozen=True)
class Plan:
    """A sequence of ground steps `(operator, args)`; `line_numbers` are their lines in `file`, the file read."""

    steps: tuple[Step, ...]
    line_numbers: tuple[int, ...] = field(default=(), compare=False)
    file: str | None = field(default=None, compare=False)

    def line_of(self, index: int) -> int | None:
        """The line of step `index` (0-based) in the file read, if known."""
        return self.line_numbers[index] if index < len(self.line_numbers) else None

    def __len__(self) -> int:
        return len(self.steps)

    def __iter__(self):
        return iter(self.steps)

    def lines(self) -> list[str]:
        return [format_step(s) for s in self.steps]


def format_step(step: Step) -> str:
    name, args = step
    return f"({' '.join((name, *args))})"


def parse_plan_text(text: str, domain: Domain, problem: Problem, file: str = "<plan>") -> Plan:
    """Parse a plan and check every step against the domain and the problem's objects."""
    text = text.removeprefix("\ufeff")  # a UTF-8 byte-order mark
    objects = {c.name: c.types for c in domain.constants}
    objects.update({o.name: o.types for o in problem.objects})
    steps: list[Step] = []
    lines: list[int] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split(";", 1)[0].strip().lower()
        if not line:
            continue
        m = _STEP.match(line)
        if not m:
            raise InputError(f"cannot read '{line}' as a plan step: {_why_unreadable(line)}", file=file, line=lineno)
        name, args = m.group(1), tuple(m.group(2).split())
        if not domain.has_operator(name):
            known = ", ".join(op.name for op in domain.operators)
            raise InputError(f"unknown action '{name}' (the domain has: {known})", file=file, line=lineno)
        op = domain.operator(name)
        if len(args) != len(op.parameters):
            raise InputError(
                f"action '{name}' takes {len(op.parameters)} argument(s) ({' '.join(op.parameter_names)}), "
                f"the step gives {len(args)}",
                file=file,
                line=lineno,
            )
        for i, (arg, param) in enumerate(zip(args, op.parameters, strict=True)):
            if arg not in objects:
                raise InputError(f"unknown object '{arg}' in step ({name} {' '.join(args)})", file=file, line=lineno)
            if not domain.types.fits(objects[arg], param.types):
                raise InputError(
                    f"argument {i + 1} of '{name}' must be of type {param.type_str}, "
                    f"'{arg}' is of type {'/'.join(objects[arg])}",
                    file=file,
                    line=lineno,
                )
        steps.append((name, args))
        lines.append(lineno)
    return Plan(tuple(steps), tuple(lines), file)


def _why_unreadable(line: str) -> str:
    if line.count("(") != line.count(")"):
        return "unbalanced parentheses (one step per line, written (action arg ...))"
    if "(" not in line:
        return "a step must be written in parentheses, (action arg ...)"
    return "expected one step per line, written (action arg ...)"


def read_plan(path: str | Path, domain: Domain, problem: Problem) -> Plan:
    """Read and check an IPC plan file."""
    from concretize.strips.pddl_io import read_source

    try:
        text, file = read_source(path, "a plan file")
    except InputError as exc:
        if exc.message == "no such file":
            exc.message = "no such plan file"
        raise
    return parse_plan_text(text, domain, problem, file)


def plan_to_text(plan: Plan, cost: int, unit_cost: bool) -> str:
    """The IPC plan text with its `; cost = N` line."""
    kind = "unit cost" if unit_cost else "general cost"
    return "".join(line + "\n" for line in plan.lines()) + f"; cost = {cost} ({kind})\n"

