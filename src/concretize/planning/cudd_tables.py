"""SymK's search binary with CUDD's start tables sized for C3's tasks (and fewer variable-ordering restarts).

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

The copy may also run fewer of Gamer's variable-ordering restarts (`restarts`): SymK's
`InfluenceGraph::get_ordering` (src/search/symbolic/opt_order.cc) runs 50,000 random swaps from
the task's order, then 20 times from a random permutation of it (`mov $20, %ebp`, the loop's
counter), keeping the best. Its random numbers come from one generator seeded 0, so the first k
restarts are the same in every binary and the order with k restarts is the best of the first k + 1
runs: on Gripper 2, Satellite 5-7 and Rovers 5 the ordering took 0.10-0.24 s of a 0.15-1.5 s call,
and with 10 restarts half of that, giving SymK's own order on every task measured
(docs/benchmarks.md). The order decides how large the BDDs are, so how fast a search is, never
what it answers.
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
ORDERING = b"_ZNK8symbolic14InfluenceGraph12get_orderingERSt6vectorIiSaIiEE"  # InfluenceGraph::get_ordering
SYMK_RESTARTS = 20  # the restarts of Gamer's ordering in SymK's source
LOAD_RESTARTS = b"\xbd" + struct.pack("<I", SYMK_RESTARTS)  # mov $20, %ebp

_ELF_HEADER = struct.Struct("<16sHHIQQQIHHHHHH")
_PROGRAM_HEADER = struct.Struct("<IIQQQQQQ")
_SECTION_HEADER = struct.Struct("<IIQQQQIIQQ")
_SYMBOL = struct.Struct("<IBBHQQ")
_SHT_SYMTAB = 2


def sized_binary(original: Path, nodes: int, into: Path, restarts: int = SYMK_RESTARTS) -> Path | None:
    """A copy of SymK's `original` search binary in directory `into` starting CUDD with `nodes` nodes and
    cache entries and running `restarts` of Gamer's ordering restarts (None: `original` is not the code this
    patch knows)."""
    if not 0 < nodes < 2**31:
        raise ValueError(f"CUDD's start tables must hold 1 to 2**31 - 1 entries, not {nodes}")
    if not 0 < restarts <= SYMK_RESTARTS:  # the loop counts down to 0 from its start: 0 would be 2**32 - 1 runs
        raise ValueError(f"Gamer's ordering runs 1 to {SYMK_RESTARTS} restarts, not {restarts}")
    with open(original, "rb") as f:
        header = f.read(_ELF_HEADER.size)
        if len(header) < _ELF_HEADER.size or header[:6] != b"\x7fELF\x02\x01":  # 64-bit little-endian only
            return None
        fields = _ELF_HEADER.unpack(header)
        phoff, shoff, phentsize, phnum, shentsize, shnum = fields[5], fields[6], *fields[9:13]
        segments = [_PROGRAM_HEADER.unpack(_read(f, phoff + i * phentsize, _PROGRAM_HEADER.size)) for i in range(phnum)]
        sections = [_SECTION_HEADER.unpack(_read(f, shoff + i * shentsize, _SECTION_HEADER.size)) for i in range(shnum)]
        functions = [_function(f, sections, segments, names) for names in (CONSTRUCTORS, (ORDERING,))]
        end = max(s[2] + s[5] for s in segments)  # the end of the last segment's bytes in the file
        if any(at is None or at[0] + at[1] > end for at in functions):
            return None
        f.seek(0)
        image = bytearray(f.read(end))
    for at, instruction, value in zip(functions, (LOAD_NODES, LOAD_RESTARTS), (nodes, restarts), strict=True):
        assert at is not None
        offset, size = at
        code = image[offset : offset + size]
        if code.count(instruction) != 1:
            return None
        at_immediate = offset + code.index(instruction) + 1
        image[at_immediate : at_immediate + 4] = struct.pack("<I", value)
    # no section headers: the copy ends where the loaded bytes end (e_shoff, e_shnum, e_shstrndx zeroed)
    image[0x28:0x30] = bytes(8)
    image[0x3C:0x40] = bytes(4)
    path = into / f"symk-downward-{nodes}-{restarts}"
    write_scratch(path, bytes(image), executable=True)
    return path


def _read(f, offset: int, size: int) -> bytes:
    f.seek(offset)
    data = f.read(size)
    if len(data) != size:
        raise EOFError
    return data


def _function(f, sections: list[tuple], segments: list[tuple], names: tuple[bytes, ...]) -> tuple[int, int] | None:
    """(file offset, size) of the function named by the first of `names` in the symbol table (None: no such
    symbol, or not in a loaded segment)."""
    for section in sections:
        if section[1] != _SHT_SYMTAB or not 0 <= section[6] < len(sections):
            continue
        strings = sections[section[6]]
        table_names = _read(f, strings[4], strings[5])
        found = [at for at in (table_names.find(b"\0" + name + b"\0") for name in names) if at >= 0]
        if not found:
            return None
        wanted = struct.pack("<I", found[0] + 1)
        table = _read(f, section[4], section[5])
        start = table.find(wanted)
        while start >= 0:
            if start % _SYMBOL.size == 0:
                _, _, _, _, value, size = _SYMBOL.unpack_from(table, start)
                offset = _file_offset(segments, value) if value and size else None
                return None if offset is None else (offset, size)
            start = table.find(wanted, start + 1)
        return None
    return None


def _file_offset(segments: list[tuple], address: int) -> int | None:
    """The file offset of virtual `address` in a loaded segment (None: in none)."""
    for p_type, _, p_offset, p_vaddr, _, p_filesz, _, _ in segments:
        if p_type == 1 and p_vaddr <= address < p_vaddr + p_filesz:  # PT_LOAD
            return p_offset + address - p_vaddr
    return None
