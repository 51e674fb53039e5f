"""SymK's search binary with CUDD's start tables sized for C3's tasks.

SymK hard-codes its BDD manager's start: `SymVariables` (src/search/symbolic/sym_variables.cc)
gives CUDD a unique table of 16,000,000 nodes and a computed-table cache of 16,000,000 entries,
which no option changes (`--help sym_bd` has none; the constants have been there since SymK's
first commit). CUDD fills both tables at start: about 450 MB touched and 0.2-0.4 s of a
SymK call whatever the task, where C3's questions usually need a few thousand nodes. CUDD grows
both tables as a search needs (the unique table by its load, the cache by its hit rate), so the
size at start changes how fast a search is, never what it answers.

`sized_binary` writes a copy of the wheel's binary whose constructor loads `nodes` instead of
16,000,000 (one 32-bit immediate, `mov $16000000, %eax`, stored to both fields): the copy holds
the loadable segments only (about 6 MB; the 214 MB of debugging sections are left out, which
the loader never reads). The constructor is found by its symbol and the instruction must occur
exactly once in it; a binary that differs gets no copy (None), and the caller runs the wheel's
own binary.
"""

from __future__ import annotations

import struct
from pathlib import Path

from concretize.outputs import write_scratch

CONSTRUCTORS = tuple(  # the base and the complete object constructor: GCC emits one body under both names
    f"_ZN8symbolic12SymVariablesC{k}ERKN7plugins7OptionsERKSt10shared_ptrI12AbstractTaskE".encode() for k in (2, 1)
)
SYMK_NODES = 16_000_000  # the constant in SymK's source
LOAD_NODES = b"\xb8" + struct.pack("<I", SYMK_NODES)  # mov $16000000, %eax

_ELF_HEADER = struct.Struct("<16sHHIQQQIHHHHHH")
_PROGRAM_HEADER = struct.Struct("<IIQQQQQQ")
_SECTION_HEADER = struct.Struct("<IIQQQQIIQQ")
_SYMBOL = struct.Struct("<IBBHQQ")
_SHT_SYMTAB = 2


def sized_binary(original: Path, nodes: int, into: Path) -> Path | None:
    """A copy of SymK's `original` search binary in directory `into` starting CUDD with `nodes` nodes and
    cache entries (None: `original` is not the code this patch knows)."""
    if not 0 < nodes < 2**31:
        raise ValueError(f"CUDD's start tables must hold 1 to 2**31 - 1 entries, not {nodes}")
    with open(original, "rb") as f:
        header = f.read(_ELF_HEADER.size)
        if len(header) < _ELF_HEADER.size or header[:6] != b"\x7fELF\x02\x01":  # 64-bit little-endian only
            return None
        fields = _ELF_HEADER.unpack(header)
        phoff, shoff, phentsize, phnum, shentsize, shnum = fields[5], fields[6], *fields[9:13]
        segments = [_PROGRAM_HEADER.unpack(_read(f, phoff + i * phentsize, _PROGRAM_HEADER.size)) for i in range(phnum)]
        sections = [_SECTION_HEADER.unpack(_read(f, shoff + i * shentsize, _SECTION_HEADER.size)) for i in range(shnum)]
        at = _constructor(f, sections)
        if at is None:
            return None
        address, size = at
        offset = _file_offset(segments, address)
        end = max(s[2] + s[5] for s in segments)  # the end of the last segment's bytes in the file
        if offset is None or offset + size > end:
            return None
        f.seek(0)
        image = bytearray(f.read(end))
    code = image[offset : offset + size]
    if code.count(LOAD_NODES) != 1:
        return None
    at_immediate = offset + code.index(LOAD_NODES) + 1
    image[at_immediate : at_immediate + 4] = struct.pack("<I", nodes)
    # no section headers: the copy ends where the loaded bytes end (e_shoff, e_shnum, e_shstrndx zeroed)
    image[0x28:0x30] = bytes(8)
    image[0x3C:0x40] = bytes(4)
    path = into / f"symk-downward-{nodes}"
    write_scratch(path, bytes(image), executable=True)
    return path


def _read(f, offset: int, size: int) -> bytes:
    f.seek(offset)
    data = f.read(size)
    if len(data) != size:
        raise EOFError
    return data


def _constructor(f, sections: list[tuple]) -> tuple[int, int] | None:
    """(address, size) of SymVariables' constructor, by the symbol table (None: no such symbol)."""
    for section in sections:
        if section[1] != _SHT_SYMTAB or not 0 <= section[6] < len(sections):
            continue
        strings = sections[section[6]]
        names = _read(f, strings[4], strings[5])
        found = [at for at in (names.find(b"\0" + name + b"\0") for name in CONSTRUCTORS) if at >= 0]
        if not found:
            return None
        name_at = found[0]
        wanted = struct.pack("<I", name_at + 1)
        table = _read(f, section[4], section[5])
        start = table.find(wanted)
        while start >= 0:
            if start % _SYMBOL.size == 0:
                _, _, _, _, value, size = _SYMBOL.unpack_from(table, start)
                return (value, size) if value and size else None
            start = table.find(wanted, start + 1)
        return None
    return None


def _file_offset(segments: list[tuple], address: int) -> int | None:
    """The file offset of virtual `address` in a loaded segment (None: in none)."""
    for p_type, _, p_offset, p_vaddr, _, p_filesz, _, _ in segments:
        if p_type == 1 and p_vaddr <= address < p_vaddr + p_filesz:  # PT_LOAD
            return p_offset + address - p_vaddr
    return None
