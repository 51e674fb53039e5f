"""The import rule of docs/architecture.md, read from every import statement of the package.

A module imports only its own part and the parts below it (LAYERS, lowest first), and
`concretize --help` loads no planner, no PDDL reader and no search.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "src" / "concretize"
LAYERS = ["version", "errors", "outputs", "strips", "data", "planning", "traces", "learning", "robust"]
LAYERS += ["teaching", "api", "demos", "evaluation", "cli"]


def part_of(module: str) -> str | None:
    """`concretize.learning.search` -> `learning`; the package root -> None."""
    names = module.split(".")
    return names[1] if len(names) > 1 else None


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    names = list(rel.parts)
    if names[-1] == "__init__":
        names.pop()
    return ".".join(names)


def imported_modules(path: Path) -> list[tuple[str, int]]:
    """Every `concretize...` module an import statement names (inside functions and TYPE_CHECKING too)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names if a.name.split(".")[0] == "concretize"]
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}:{node.lineno}: relative import"
            if node.module and node.module.split(".")[0] == "concretize":
                if node.module == "concretize":  # from concretize import api: the module api
                    found += [(f"concretize.{a.name}", node.lineno) for a in node.names]
                else:
                    found.append((node.module, node.lineno))
    return found


def imports_the_root(path: Path) -> list[int]:
    """The lines of `from concretize import NAME` where NAME is no module: an arrow up to the package root."""
    lines = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom) and node.module == "concretize":
            names = [a.name for a in node.names]
            if any(not (PACKAGE / f"{n}.py").exists() and not (PACKAGE / n).is_dir() for n in names):
                lines.append(node.lineno)
    return lines


MODULES = sorted(PACKAGE.rglob("*.py"))


@pytest.mark.consistency
def test_every_part_has_a_layer():
    modules = {p.stem for p in PACKAGE.glob("*.py")} - {"__init__"}
    packages = {p.parent.name for p in PACKAGE.glob("*/__init__.py")}
    parts = modules | packages
    assert parts == set(LAYERS), "a new part must get its place in LAYERS and docs/architecture.md"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_imports_go_down_the_layers(path):
    here = part_of(module_name(path))
    if here is None:
        return  # the package root: version and lazy attribute access only
    upward = [
        f"{path.relative_to(ROOT)}:{line}: {here} imports {module} ({part_of(module)})"
        for module, line in imported_modules(path)
        if part_of(module) is not None and LAYERS.index(part_of(module)) > LAYERS.index(here)
    ]
    assert not upward, "imports against the layers:\n" + "\n".join(upward)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_nothing_imports_the_package_root(path):
    # The root lazily imports api.py: a module taking a name from it would point upwards (issue 24).
    assert not imports_the_root(path), f"{path.relative_to(ROOT)}: imports from the package root"


def test_the_root_rule_finds_an_import_of_the_version(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from concretize import __version__\nfrom concretize import api\n")
    assert imports_the_root(bad) == [1]


def test_the_rule_finds_an_upward_import(tmp_path):
    # The checker itself: a planning module importing the model search is caught.
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from concretize.learning.search import search_models\n")
    assert imported_modules(bad) == [("concretize.learning.search", 2)]
    assert LAYERS.index(part_of("concretize.learning.search")) > LAYERS.index("planning")


@pytest.mark.consistency
def test_the_documented_rule_is_this_one():
    text = (ROOT / "docs" / "architecture.md").read_text()
    chain = re.search(r"^cli  >  .*$", text, re.MULTILINE).group(0)
    assert [p.strip() for p in chain.split(">")] == LAYERS[::-1]


def test_the_command_line_starts_without_the_heavy_parts():
    code = (
        "import sys\n"
        "from concretize.cli import build_parser\n"
        "build_parser()\n"
        "print(' '.join(sorted(m for m in sys.modules if m.split('.')[0] in ('concretize', 'lark', 'pddl'))))\n"
    )
    ran = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(ran.stdout.split())
    allowed = {"concretize", "concretize.version"}
    allowed |= {"concretize.errors", "concretize.evaluation", "concretize.learning", "concretize.planning"}
    allowed |= {"concretize.robust", "concretize.evaluation.domains"}  # the registry of domains: names only
    allowed.add("concretize.learning.methods")  # the registry of search methods: names only
    assert loaded - allowed == {m for m in loaded if m.startswith("concretize.cli")}


def test_every_command_is_its_own_module():
    from concretize.cli import COMMAND_MODULES, build_parser

    commands = build_parser()._subparsers._group_actions[0].choices
    assert {name: p.get_default("func").__module__ for name, p in commands.items()} == {
        name: f"concretize.cli.{name}" for name in commands
    }
    assert [f"concretize.cli.{name}" for name in commands] == COMMAND_MODULES  # in the order of --help
