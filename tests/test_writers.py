"""Every file the tool writes goes through outputs.py (docs/architecture.md): no other module opens a file
for writing, creates, renames or removes one. Read off the syntax tree of every module, so that a new
writer anywhere fails here."""

from __future__ import annotations

import ast
from pathlib import Path

import concretize

SRC = Path(concretize.__file__).resolve().parent
WRITES = "wax+"  # the letters of a mode that writes
PATH_WRITERS = {"write_text", "write_bytes", "touch", "mkdir", "rmdir", "unlink", "symlink_to", "hardlink_to"}
MODULE_WRITERS = {
    "os": {"open", "rename", "replace", "remove", "unlink", "mkdir", "makedirs", "link", "symlink", "truncate",
           "rmdir", "removedirs", "mkfifo", "chmod"},
    "shutil": {"copy", "copy2", "copyfile", "copytree", "move", "rmtree", "copymode", "copystat"},
}  # fmt: skip
READ_FLAGS = {"O_RDONLY", "O_NONBLOCK", "O_CLOEXEC"}


def _mode(call: ast.Call) -> str | None:
    first = 0 if isinstance(call.func, ast.Attribute) else 1  # Path.open(mode), open(path, mode)
    args = [*call.args[first : first + 1], *(k.value for k in call.keywords if k.arg == "mode")]
    return args[0].value if args and isinstance(args[0], ast.Constant) else ("?" if args else None)


def _writers(tree: ast.AST) -> list[tuple[int, str]]:
    found: list[tuple[tuple[int, int], str]] = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        f = node.func
        if (isinstance(f, ast.Name) and f.id == "open") or (isinstance(f, ast.Attribute) and f.attr == "open" and not (
            isinstance(f.value, ast.Name) and f.value.id == "os"
        )):
            mode = _mode(node)
            if mode is not None and (mode == "?" or set(mode) & set(WRITES)):
                found.append(((node.lineno, node.col_offset), f"open(..., {mode!r})"))
        elif isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and f.value.id in MODULE_WRITERS:
            if f.attr in MODULE_WRITERS[f.value.id]:
                if f.value.id == "os" and f.attr == "open":
                    flags = {n.attr for n in ast.walk(node.args[1]) if isinstance(n, ast.Attribute)} if len(
                        node.args) > 1 else set()  # fmt: skip
                    if flags <= READ_FLAGS or ast.unparse(node.args[0]) == "os.devnull":
                        continue
                found.append(((node.lineno, node.col_offset), f"{f.value.id}.{f.attr}"))
        elif isinstance(f, ast.Attribute) and f.attr in PATH_WRITERS:
            found.append(((node.lineno, node.col_offset), f".{f.attr}()"))
        elif isinstance(f, ast.Attribute) and f.attr in ("savefig", "save"):
            first = node.args[0] if node.args else None
            if not (isinstance(first, ast.Name) and first.id == "buffer"):
                found.append(((node.lineno, node.col_offset), f".{f.attr}() to a file"))
    return [(at[0], what) for at, what in sorted(found)]


def test_no_module_but_outputs_writes_a_file():
    offenders = []
    for path in sorted(SRC.rglob("*.py")):
        if path.name == "outputs.py" and path.parent == SRC:
            continue
        for line, what in _writers(ast.parse(path.read_text(encoding="utf-8"))):
            offenders.append(f"{path.relative_to(SRC)}:{line}: {what}")
    assert offenders == [], "write through concretize.outputs instead:\n" + "\n".join(offenders)


def test_the_check_finds_each_kind_of_writer():
    """The check itself: each way of writing is found, reading is not."""
    source = """
open(p, "w"); open(p, mode="ab"); Path(p).open("r+"); Path(p).write_text(t); p.unlink(); p.mkdir()
os.rename(a, b); os.open(p, os.O_WRONLY | os.O_CREAT); shutil.copyfile(a, b); fig.savefig("x.png")
open(p); open(p, "rb"); Path(p).read_text(); os.open(p, os.O_RDONLY | os.O_NONBLOCK); fig.savefig(buffer)
os.open(os.devnull, os.O_RDWR)
"""
    found = [what for _, what in _writers(ast.parse(source))]
    assert found == ["open(..., 'w')", "open(..., 'ab')", "open(..., 'r+')", ".write_text()", ".unlink()",
                     ".mkdir()", "os.rename", "os.open", "shutil.copyfile", ".savefig() to a file"]  # fmt: skip
