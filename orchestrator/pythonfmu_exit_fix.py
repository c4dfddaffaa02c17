"""Remove pythonfmu 0.7's use-after-free at process exit from a built FMU's Linux binary.

pythonfmu 0.7.0's ``libpythonfmu-export.so`` keeps its Python state in a namespace-scope
``std::shared_ptr`` and also resets that pointer in an ``__attribute__((destructor))`` function
(``onLibraryUnload`` -> ``finalizePythonInterpreter``). At ``exit()`` the C++ static destructor
runs first (``__cxa_atexit``) and frees the state; then ``_dl_fini`` calls the destructor
function, which reads and releases the freed control block (valgrind: "Invalid read of size 4 in
finalizePythonInterpreter ... block free'd in __run_exit_handlers"). Most exits survive it; some
abort with ``corrupted double-linked list``, in any host process that instantiated the FMU.

The library is never unloaded before exit (its ``STB_GNU_UNIQUE`` symbols make glibc mark it
NODELETE), so the destructor function only ever runs at exit, after the state is gone: dropping
it from ``DT_FINI_ARRAYSZ`` removes the bug and nothing else. The patch is applied only when the
binary is laid out as expected (the function is the last ``.fini_array`` entry); otherwise the
file is left as it is and :func:`patch_exit_destructor` says why.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

_DESTRUCTOR = b"_ZN12_GLOBAL__N_115onLibraryUnloadEv"
_DT_NULL, _DT_FINI_ARRAYSZ = 0, 28
_R_X86_64_RELATIVE = 8
_SHT_SYMTAB, _SHT_RELA, _SHT_DYNAMIC, _SHT_FINI_ARRAY = 2, 4, 6, 15


@dataclass
class _Section:
    name: str
    type: int
    addr: int
    offset: int
    size: int
    link: int
    entsize: int


def _sections(data: bytes) -> list[_Section]:
    shoff = struct.unpack_from("<Q", data, 0x28)[0]
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x3A)
    raw = []
    for i in range(shnum):
        name, typ, _flags, addr, off, size, link, _info, _align, ent = struct.unpack_from(
            "<IIQQQQIIQQ", data, shoff + i * shentsize
        )
        raw.append((name, typ, addr, off, size, link, ent))
    stroff = raw[shstrndx][3]

    def cstr(at: int) -> str:
        return data[at : data.index(b"\0", at)].decode("ascii", "replace")

    return [_Section(cstr(stroff + n), t, a, o, s, lk, e) for n, t, a, o, s, lk, e in raw]


def _symbol_address(data: bytes, secs: list[_Section], name: bytes) -> int | None:
    for sec in secs:
        if sec.type != _SHT_SYMTAB:
            continue
        strtab = secs[sec.link]
        for k in range(sec.size // 24):
            st_name, _info, _other, _shndx, value, _size = struct.unpack_from(
                "<IBBHQQ", data, sec.offset + 24 * k
            )
            at = strtab.offset + st_name
            if data[at : at + len(name) + 1] == name + b"\0":
                return value
    return None


def patch_exit_destructor(data: bytes) -> tuple[bytes, str]:
    """(patched binary, what was done) for a pythonfmu 0.7 Linux x86-64 export library."""
    try:
        return _patch(data)
    except (struct.error, IndexError, ValueError) as exc:
        return data, f"unreadable ELF ({exc}): left unchanged"


def _patch(data: bytes) -> tuple[bytes, str]:
    if (
        data[:4] != b"\x7fELF"
        or data[4] != 2
        or data[5] != 1
        or struct.unpack_from("<H", data, 0x12)[0] != 62
    ):
        return data, "not an x86-64 little-endian ELF64 library: left unchanged"
    secs = _sections(data)
    fini = next((s for s in secs if s.type == _SHT_FINI_ARRAY), None)
    dyn = next((s for s in secs if s.type == _SHT_DYNAMIC), None)
    target = _symbol_address(data, secs, _DESTRUCTOR)
    if fini is None or dyn is None or target is None:
        return data, "no .fini_array, .dynamic or onLibraryUnload symbol: left unchanged"
    slots = {}
    for sec in secs:
        if sec.type != _SHT_RELA:
            continue
        for k in range(sec.size // 24):
            r_off, r_info, addend = struct.unpack_from("<QQq", data, sec.offset + 24 * k)
            if (
                r_info & 0xFFFFFFFF == _R_X86_64_RELATIVE
                and fini.addr <= r_off < fini.addr + fini.size
            ):
                slots[(r_off - fini.addr) // 8] = addend
    n = fini.size // 8
    hits = [i for i, a in slots.items() if a == target]
    for k in range(dyn.size // 16):
        at = dyn.offset + 16 * k
        tag, value = struct.unpack_from("<qQ", data, at)
        if tag == _DT_NULL:
            break
        if tag != _DT_FINI_ARRAYSZ:
            continue
        if value == 8 * (n - 1) and hits == [n - 1]:
            return data, "already patched"
        if value != 8 * n or hits != [n - 1]:
            return data, "onLibraryUnload is not the last .fini_array entry: left unchanged"
        out = bytearray(data)
        struct.pack_into("<qQ", out, at, tag, 8 * (n - 1))
        return bytes(out), f"dropped onLibraryUnload, fini array {n} -> {n - 1} entries"
    return data, "no DT_FINI_ARRAYSZ: left unchanged"


def fini_array_size(data: bytes) -> int | None:
    """DT_FINI_ARRAYSZ of an ELF64 library (bytes), None if absent."""
    dyn = next((s for s in _sections(data) if s.type == _SHT_DYNAMIC), None)
    if dyn is None:
        return None
    for k in range(dyn.size // 16):
        tag, value = struct.unpack_from("<qQ", data, dyn.offset + 16 * k)
        if tag == _DT_NULL:
            return None
        if tag == _DT_FINI_ARRAYSZ:
            return value
    return None
