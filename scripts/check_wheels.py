"""Checks the augmg wheels in dist/ (or the wheels named on the command line).

For each wheel: the platform tag of its file name (and of its WHEEL metadata) must match the
native module inside (ELF x86-64 / PE32+ x86-64 / Mach-O arm64 / Mach-O x86_64), the wheel
must be abi3, and the module's import table may name only libraries every machine of that
platform has:

* Linux (DT_NEEDED): the manylinux_2_28 base libraries (libc, libm, libpthread, libdl, librt,
  libgcc_s, the dynamic loader), no libpython, and no glibc symbol version newer than the tag's.
* Windows (import and delay-import directories): python3.dll (the stable ABI; never
  python3XY.dll), the Universal CRT's api-ms-win-crt-* sets and Windows system DLLs; no MinGW
  runtime (libgcc_s_*, libwinpthread, libstdc++).
* macOS (LC_LOAD_DYLIB and its weak / re-export / lazy / upward forms): /usr/lib/libSystem,
  libiconv and libcharset and system frameworks, never libpython (an abi3 module finds
  Python's symbols by dynamic lookup); a minimum macOS no newer than the tag's; and arm64
  modules must carry a code signature whose page hashes match (macOS kills unsigned arm64
  code, and stripping after linking breaks the signature).

The headers are parsed here with struct; nothing but the standard library is used.
Run: .venv/bin/python scripts/check_wheels.py [WHEEL ...]; exit status 1 names each wheel and
offending entry.
"""

from __future__ import annotations

import hashlib
import re
import struct
import sys
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# --- what each platform may import ---------------------------------------------------------

# manylinux_2_28 (PEP 600): the glibc libraries of the base image, and libgcc_s.
ELF_ALLOWED = {
    "libc.so.6",
    "libm.so.6",
    "libpthread.so.0",
    "libdl.so.2",
    "librt.so.1",
    "libgcc_s.so.1",
    "ld-linux-x86-64.so.2",
}
# Windows system DLLs (System32 on every Windows Blender 4.5+ runs on) that Rust's std, pyo3
# and the mingw-w64 runtime zig links may import: the real build imports kernel32, ntdll,
# ws2_32, userenv and bcryptprimitives; bcrypt, advapi32 (random numbers on older std), dbghelp
# (backtraces), user32 and synchronization (WaitOnAddress) are on rustc's link line or behind
# the API sets. Plus python3.dll, which every CPython >= 3.5 for Windows installs next to
# python3XY.dll. Compared case-insensitively. msvcrt.dll is absent on purpose: zig links the
# UCRT, and a second C runtime beside Python's would mean another toolchain made the module.
PE_ALLOWED = {
    "python3.dll",
    "kernel32.dll",
    "ntdll.dll",
    "ws2_32.dll",
    "userenv.dll",
    "bcryptprimitives.dll",
    "bcrypt.dll",
    "advapi32.dll",
    "dbghelp.dll",
    "user32.dll",
    "synchronization.dll",
}
# The Universal CRT (a Windows component since Windows 10) and the API sets of the OS core.
PE_ALLOWED_PATTERNS = (
    re.compile(r"api-ms-win-crt-[a-z0-9-]+\.dll", re.IGNORECASE),
    re.compile(r"api-ms-win-core-[a-z0-9-]+\.dll", re.IGNORECASE),
)
PE_PYTHON_VERSIONED = re.compile(r"python3\d+\.dll", re.IGNORECASE)
PE_MINGW_RUNTIME = re.compile(r"lib(gcc_s|winpthread|stdc\+\+|ssp|gomp|quadmath)", re.IGNORECASE)
MACHO_ALLOWED = (
    re.compile(r"/usr/lib/libSystem(\.B)?\.dylib"),
    re.compile(r"/usr/lib/libiconv(\.\d+)*\.dylib"),
    re.compile(r"/usr/lib/libcharset(\.\d+)*\.dylib"),
    re.compile(
        r"/System/Library/Frameworks/[A-Za-z0-9]+\.framework/(Versions/[A-Z]/)?[A-Za-z0-9]+"
    ),
)

# --- binary headers --------------------------------------------------------------------------

ELF_MAGIC = b"\x7fELF"
EM_X86_64, EM_AARCH64 = 62, 183
PE_MACHINES = {0x8664: "x86-64", 0xAA64: "arm64", 0x14C: "x86"}
MH_MAGIC_64 = 0xFEEDFACF
FAT_MAGICS = (b"\xca\xfe\xba\xbe", b"\xca\xfe\xba\xbf")
MACHO_CPUS = {0x01000007: "x86_64", 0x0100000C: "arm64"}
LC_DYLIBS = {
    0xC: "LC_LOAD_DYLIB",
    0x80000018: "LC_LOAD_WEAK_DYLIB",
    0x8000001F: "LC_REEXPORT_DYLIB",
    0x20: "LC_LAZY_LOAD_DYLIB",
    0x80000023: "LC_LOAD_UPWARD_DYLIB",
}
LC_SYMTAB, LC_CODE_SIGNATURE, LC_VERSION_MIN_MACOSX, LC_BUILD_VERSION = 0x2, 0x1D, 0x24, 0x32


class FormatError(ValueError):
    """The bytes are not a well-formed binary of the kind their magic says."""


@dataclass
class Binary:
    """What the checks need from a native module's headers."""

    format: str  # "ELF", "PE32+" or "Mach-O"
    arch: str  # "x86-64" or "arm64" (also "x86_64" for Mach-O, its own spelling)
    imports: list[str]  # DT_NEEDED / DLL names / dylib install names, in file order
    exports: list[str] | None = None  # the defined global symbols; None if unreadable
    glibc_max: tuple[int, ...] | None = None  # ELF: newest GLIBC_x.y symbol version needed
    macos_min: tuple[int, ...] | None = None  # Mach-O: the minimum macOS
    signature: str | None = None  # Mach-O: None (unsigned), "valid" or what is wrong
    notes: list[str] = field(default_factory=list)  # header oddities (each one a problem)


def _unpack(fmt: str, data: bytes, offset: int) -> tuple:
    if offset < 0 or offset + struct.calcsize(fmt) > len(data):
        raise FormatError(f"header field at offset {offset} lies outside the {len(data)}-byte file")
    return struct.unpack_from(fmt, data, offset)


def _cstring(data: bytes, offset: int) -> str:
    if not 0 <= offset < len(data):
        raise FormatError(f"string at offset {offset} lies outside the file")
    end = data.find(b"\0", offset)
    if end < 0:
        raise FormatError(f"string at offset {offset} is not terminated")
    return data[offset:end].decode("utf-8", "replace")


def parse_elf(data: bytes) -> Binary:
    """A 64-bit little-endian ELF shared object: machine, DT_NEEDED, glibc versions needed."""
    if data[:4] != ELF_MAGIC:
        raise FormatError("not an ELF file")
    if data[4] != 2 or data[5] != 1:
        raise FormatError(f"ELF class {data[4]}, encoding {data[5]}: not 64-bit little-endian")
    (e_type, e_machine) = _unpack("<HH", data, 16)
    (e_phoff,) = _unpack("<Q", data, 32)
    (e_phentsize, e_phnum) = _unpack("<HH", data, 54)
    arch = {EM_X86_64: "x86-64", EM_AARCH64: "arm64"}.get(e_machine, f"e_machine {e_machine}")
    loads, dynamic = [], None
    for i in range(e_phnum):
        p_type, _flags, p_offset, p_vaddr, _paddr, p_filesz = _unpack(
            "<IIQQQQ", data, e_phoff + i * e_phentsize
        )
        if p_type == 1:  # PT_LOAD
            loads.append((p_vaddr, p_offset, p_filesz))
        elif p_type == 2:  # PT_DYNAMIC
            dynamic = (p_offset, p_filesz)
    if dynamic is None:
        raise FormatError("ELF file without a PT_DYNAMIC segment (not a shared object)")

    def file_offset(vaddr: int) -> int:
        for start, offset, size in loads:
            if start <= vaddr < start + size:
                return offset + vaddr - start
        raise FormatError(f"ELF address {vaddr:#x} is in no PT_LOAD segment")

    entries: dict[int, list[int]] = {}
    for off in range(dynamic[0], dynamic[0] + dynamic[1] - 15, 16):
        tag, val = _unpack("<qQ", data, off)
        if tag == 0:  # DT_NULL
            break
        entries.setdefault(tag, []).append(val)
    if 5 not in entries:
        raise FormatError("ELF dynamic section without DT_STRTAB")
    strtab = file_offset(entries[5][0])
    needed = [_cstring(data, strtab + v) for v in entries.get(1, [])]  # DT_NEEDED
    notes = []
    glibc: list[tuple[int, ...]] = []
    if 0x6FFFFFFE in entries:  # DT_VERNEED: the symbol versions needed from each library
        off = file_offset(entries[0x6FFFFFFE][0])
        for _ in range(entries.get(0x6FFFFFFF, [0])[0]):  # DT_VERNEEDNUM
            _ver, cnt, _file, aux, nxt = _unpack("<HHIII", data, off)
            a = off + aux
            for _ in range(cnt):
                _hash, _flags, _other, name, anext = _unpack("<IHHII", data, a)
                m = re.fullmatch(r"GLIBC_(\d+(?:\.\d+)*)", _cstring(data, strtab + name))
                if m:
                    glibc.append(tuple(int(x) for x in m.group(1).split(".")))
                a += anext
            if nxt == 0:
                break
            off += nxt
    if e_type != 3:  # ET_DYN
        notes.append(f"e_type {e_type} is not ET_DYN")
    return Binary(
        "ELF",
        arch,
        needed,
        exports=_elf_exports(data),
        glibc_max=max(glibc, default=None),
        notes=notes,
    )


def _elf_exports(data: bytes) -> list[str] | None:
    """The defined global / weak, default-visibility symbols of the SHT_DYNSYM section."""
    (e_shoff,) = _unpack("<Q", data, 40)
    (e_shentsize, e_shnum) = _unpack("<HH", data, 58)
    sections = [_unpack("<IIQQQQIIQQ", data, e_shoff + i * e_shentsize) for i in range(e_shnum)]
    for _name, sh_type, _fl, _addr, offset, size, link, _info, _align, entsize in sections:
        if sh_type != 11 or link >= len(sections):  # SHT_DYNSYM
            continue
        strtab = sections[link][4]
        names = []
        for off in range(offset, offset + size - 23, entsize or 24):
            st_name, st_info, st_other, st_shndx = _unpack("<IBBH", data, off)
            if st_shndx != 0 and st_info >> 4 in (1, 2) and st_other & 3 == 0:
                names.append(_cstring(data, strtab + st_name))
        return names
    return None


def parse_pe(data: bytes) -> Binary:
    """A PE image: machine, PE32 / PE32+, the DLLs of its import and delay-import directories."""
    if data[:2] != b"MZ":
        raise FormatError("not a PE file (no MZ header)")
    (pe,) = _unpack("<I", data, 0x3C)
    if data[pe : pe + 4] != b"PE\0\0":
        raise FormatError("not a PE file (no PE signature)")
    machine, nsections, _time, _sym, _nsym, opt_size, characteristics = _unpack(
        "<HHIIIHH", data, pe + 4
    )
    opt = pe + 24
    (magic,) = _unpack("<H", data, opt)
    if magic == 0x20B:
        fmt, dirs = "PE32+", opt + 112
    elif magic == 0x10B:
        fmt, dirs = "PE32", opt + 96
    else:
        raise FormatError(f"unknown PE optional header magic {magic:#x}")
    (ndirs,) = _unpack("<I", data, dirs - 4)
    sections = []
    for i in range(nsections):
        _name, vsize, vaddr, rawsize, rawptr = _unpack("<8sIIII", data, opt + opt_size + 40 * i)
        sections.append((vaddr, max(vsize, rawsize), rawptr))

    def file_offset(rva: int) -> int:
        for vaddr, size, rawptr in sections:
            if vaddr <= rva < vaddr + size:
                return rawptr + rva - vaddr
        raise FormatError(f"PE RVA {rva:#x} is in no section")

    exports = None
    if ndirs > 0 and (export_rva := _unpack("<I", data, dirs)[0]):
        (_c, _t, _maj, _min, _name, _base, _nfunc, nnames, _funcs, names_rva, _ords) = _unpack(
            "<IIHHIIIIIII", data, file_offset(export_rva)
        )
        names_at = file_offset(names_rva) if nnames else 0
        exports = [
            _cstring(data, file_offset(_unpack("<I", data, names_at + 4 * i)[0]))
            for i in range(nnames)
        ]
    dlls = []
    # Data directory 1: the import table (20-byte descriptors, name RVA at +12).
    # Data directory 13: the delay-import table (32-byte descriptors, name RVA at +4).
    for index, size, name_at in ((1, 20, 12), (13, 32, 4)):
        if index >= ndirs:
            continue
        rva, _dsize = _unpack("<II", data, dirs + 8 * index)
        if rva == 0:
            continue
        off = file_offset(rva)
        while True:
            desc = data[off : off + size]
            if len(desc) < size:
                raise FormatError("PE import directory runs past the end of the file")
            if desc == bytes(size):
                break
            (name_rva,) = struct.unpack_from("<I", desc, name_at)
            dlls.append(_cstring(data, file_offset(name_rva)))
            off += size
    notes = [] if characteristics & 0x2000 else ["not a DLL (IMAGE_FILE_DLL unset)"]
    arch = PE_MACHINES.get(machine, f"machine {machine:#x}")
    return Binary(fmt, arch, dlls, exports=exports, notes=notes)


def _macos_version(packed: int) -> tuple[int, int, int]:
    return packed >> 16, (packed >> 8) & 0xFF, packed & 0xFF


def _code_signature(data: bytes, dataoff: int) -> str:
    """'valid' when the signature's CodeDirectory hashes every page it covers correctly."""
    magic, _length, count = _unpack(">III", data, dataoff)
    if magic != 0xFADE0CC0:  # CSMAGIC_EMBEDDED_SIGNATURE
        return f"signature blob magic {magic:#x} is not an embedded signature"
    for i in range(count):
        _slot, off = _unpack(">II", data, dataoff + 12 + 8 * i)
        cd = dataoff + off
        (cd_magic,) = _unpack(">I", data, cd)
        if cd_magic != 0xFADE0C02:  # CSMAGIC_CODEDIRECTORY
            continue
        (
            _m,
            _len,
            _ver,
            _flags,
            hash_off,
            _ident,
            _nspecial,
            ncode,
            limit,
            hsize,
            htype,
            _platform,
            page_log2,
        ) = _unpack(">IIIIIIIIIBBBB", data, cd)
        algo = {1: "sha1", 2: "sha256"}.get(htype)
        if algo is None:
            return f"CodeDirectory hash type {htype} unknown"
        page = 1 << page_log2 if page_log2 else limit
        for n in range(ncode):
            want = data[cd + hash_off + n * hsize : cd + hash_off + (n + 1) * hsize]
            got = hashlib.new(algo, data[n * page : min((n + 1) * page, limit)]).digest()
            if got[:hsize] != want:
                return f"page {n} of {ncode} does not match its CodeDirectory hash"
        if ncode * page < limit:
            return "the CodeDirectory does not cover the whole file"
        return "valid"
    return "no CodeDirectory in the signature"


def parse_macho(data: bytes) -> Binary:
    """A thin 64-bit Mach-O: CPU, linked dylibs, minimum macOS and the code signature."""
    if data[:4] in FAT_MAGICS:
        raise FormatError("a universal (fat) Mach-O; the wheels carry one architecture each")
    (magic,) = _unpack("<I", data, 0)
    if magic != MH_MAGIC_64:
        raise FormatError("not a 64-bit little-endian Mach-O file")
    _magic, cputype, _sub, filetype, ncmds, _sizeofcmds, _flags, _res = _unpack(
        "<IiIIIIII", data, 0
    )
    arch = MACHO_CPUS.get(cputype & 0xFFFFFFFF, f"cputype {cputype:#x}")
    dylibs, notes = [], []
    macos_min = None
    signature = None
    exports = None
    off = 32
    for _ in range(ncmds):
        cmd, cmdsize = _unpack("<II", data, off)
        if cmdsize < 8:
            raise FormatError(f"Mach-O load command at {off} has size {cmdsize}")
        if cmd in LC_DYLIBS:
            (name_off,) = _unpack("<I", data, off + 8)
            dylibs.append(_cstring(data[: off + cmdsize], off + name_off))
        elif cmd == LC_BUILD_VERSION:
            platform, minos = _unpack("<II", data, off + 8)
            if platform != 1:  # PLATFORM_MACOS
                notes.append(f"LC_BUILD_VERSION platform {platform} is not macOS")
            macos_min = _macos_version(minos)
        elif cmd == LC_VERSION_MIN_MACOSX:
            macos_min = _macos_version(_unpack("<I", data, off + 8)[0])
        elif cmd == LC_SYMTAB:
            symoff, nsyms, stroff, _strsize = _unpack("<IIII", data, off + 8)
            exports = []
            for i in range(nsyms):
                n_strx, n_type = _unpack("<IB", data, symoff + 16 * i)
                # N_EXT, N_SECT (defined in a section), not a debugging (N_STAB) entry.
                if n_type & 0xE0 == 0 and n_type & 0x0E == 0x0E and n_type & 1:
                    name = _cstring(data, stroff + n_strx)
                    exports.append(name[1:] if name.startswith("_") else name)
        elif cmd == LC_CODE_SIGNATURE:
            dataoff, _datasize = _unpack("<II", data, off + 8)
            signature = _code_signature(data, dataoff)
        off += cmdsize
    if filetype not in (6, 8):  # MH_DYLIB, MH_BUNDLE
        notes.append(f"filetype {filetype} is neither MH_DYLIB nor MH_BUNDLE")
    return Binary(
        "Mach-O",
        arch,
        dylibs,
        exports=exports,
        macos_min=macos_min,
        signature=signature,
        notes=notes,
    )


def parse_binary(data: bytes) -> Binary:
    if data[:4] == ELF_MAGIC:
        return parse_elf(data)
    if data[:2] == b"MZ":
        return parse_pe(data)
    if data[:4] in FAT_MAGICS or data[:4] in (b"\xcf\xfa\xed\xfe", b"\xce\xfa\xed\xfe"):
        return parse_macho(data)
    raise FormatError(f"unknown binary format (magic {data[:4].hex()})")


def is_native(data: bytes) -> bool:
    return data[:4] in (ELF_MAGIC, b"\xcf\xfa\xed\xfe", b"\xce\xfa\xed\xfe", *FAT_MAGICS) or (
        data[:2] == b"MZ"
    )


# --- platform tags ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Platform:
    """What a wheel platform tag promises about the binary inside."""

    name: str  # the Blender platform: linux-x64, windows-x64, macos-arm64, macos-x64
    format: str
    arch: str
    suffix: str  # the extension module's file name ending
    version: tuple[int, ...]  # manylinux glibc / macOS version of the tag; () for Windows


def platform_from_tag(tag: str) -> Platform:
    """The promise of a wheel platform tag; ValueError for a tag this project does not build."""
    if tag == "win_amd64":
        return Platform("windows-x64", "PE32+", "x86-64", ".pyd", ())
    if m := re.fullmatch(r"manylinux_(\d+)_(\d+)_x86_64", tag):
        return Platform("linux-x64", "ELF", "x86-64", ".abi3.so", (int(m[1]), int(m[2])))
    if m := re.fullmatch(r"macosx_(\d+)_(\d+)_(arm64|x86_64)", tag):
        name = "macos-arm64" if m[3] == "arm64" else "macos-x64"
        return Platform(name, "Mach-O", m[3], ".abi3.so", (int(m[1]), int(m[2])))
    raise ValueError(
        f"platform tag {tag!r} is none of win_amd64, manylinux_X_Y_x86_64, "
        "macosx_X_Y_arm64, macosx_X_Y_x86_64"
    )


def import_problems(binary: Binary, platform: Platform) -> list[str]:
    """The entries of the import table a machine of `platform` may lack or must not load."""
    problems = []
    for name in binary.imports:
        low = name.lower()
        if platform.format == "ELF":
            if "libpython" in low:
                problems.append(f"DT_NEEDED {name}: links libpython (abi3 modules must not)")
            elif name not in ELF_ALLOWED:
                problems.append(f"DT_NEEDED {name}: not a manylinux_2_28 base library")
        elif platform.format.startswith("PE"):
            if PE_PYTHON_VERSIONED.fullmatch(name):
                problems.append(
                    f"imports {name}: a version-specific Python DLL (not abi3; must be python3.dll)"
                )
            elif PE_MINGW_RUNTIME.match(low):
                problems.append(f"imports {name}: a MinGW runtime DLL Windows does not have")
            elif low not in PE_ALLOWED and not any(p.fullmatch(name) for p in PE_ALLOWED_PATTERNS):
                problems.append(
                    f"imports {name}: not python3.dll, the UCRT or a Windows system DLL"
                )
        else:
            if "python" in low:
                problems.append(f"links {name}: libpython (abi3 modules use dynamic lookup)")
            elif not any(p.fullmatch(name) for p in MACHO_ALLOWED):
                problems.append(f"links {name}: not a macOS system library")
    return problems


def export_problems(binary: Binary, platform: Platform, init: str) -> list[str]:
    """Python imports the module through `init` (PyInit_<name>): it must be exported, and on
    Windows it must be the only export (the .def lists it; without one zig exports everything)."""
    if binary.exports is None:
        return ["no symbol table to find the exports in"]
    if init not in binary.exports:
        return [f"does not export {init}: Python cannot import it"]
    if platform.format.startswith("PE") and binary.exports != [init]:
        extra = [e for e in binary.exports if e != init]
        return [
            f"exports {len(extra)} symbols besides {init} (e.g. {extra[0]}): the export "
            "list should be scripts/windows_exports.def's"
        ]
    return []


def binary_problems(binary: Binary, platform: Platform, init: str = "PyInit__native") -> list[str]:
    """Everything wrong with `binary` as the native module (init function `init`) of a
    `platform` wheel."""
    problems = []
    if binary.format != platform.format or binary.arch != platform.arch:
        problems.append(
            f"binary is {binary.format} {binary.arch}, the tag promises "
            f"{platform.format} {platform.arch} ({platform.name})"
        )
        return problems
    problems += import_problems(binary, platform)
    problems += export_problems(binary, platform, init)
    problems += binary.notes
    if binary.format == "ELF":
        if binary.glibc_max is not None and binary.glibc_max > platform.version:
            problems.append(
                "needs GLIBC_"
                + ".".join(map(str, binary.glibc_max))
                + f", newer than the tag's glibc {platform.version[0]}."
                f"{platform.version[1]}"
            )
    if binary.format == "Mach-O":
        if binary.macos_min is None:
            problems.append("no LC_BUILD_VERSION / LC_VERSION_MIN_MACOSX (minimum macOS unknown)")
        elif binary.macos_min[:2] > platform.version:
            problems.append(
                f"minimum macOS {'.'.join(map(str, binary.macos_min))} is newer "
                f"than the tag's {platform.version[0]}.{platform.version[1]}"
            )
        if binary.signature is None and binary.arch == "arm64":
            problems.append("arm64 Mach-O without LC_CODE_SIGNATURE: macOS will not load it")
        elif binary.signature not in (None, "valid"):
            problems.append(f"code signature broken: {binary.signature}")
    return problems


# --- wheels ----------------------------------------------------------------------------------


@dataclass
class WheelReport:
    path: Path
    platform: Platform | None
    modules: dict[str, Binary]
    problems: list[str]


def check_wheel(path: Path) -> WheelReport:
    """Checks one wheel: file name tags, WHEEL metadata, and each native file inside."""
    problems: list[str] = []
    parts = path.name[: -len(".whl")].split("-")
    if not path.name.endswith(".whl") or len(parts) not in (5, 6):
        return WheelReport(path, None, {}, [f"{path.name}: not a wheel file name"])
    py_tag, abi_tag, plat_tag = parts[-3:]
    if abi_tag != "abi3":
        problems.append(
            f"ABI tag {abi_tag}: not abi3 (one wheel per platform serves every "
            "Python >= 3.11 only with the stable ABI)"
        )
    if py_tag != "cp311":
        problems.append(f"Python tag {py_tag}: expected cp311 (abi3-py311)")
    try:
        platform: Platform | None = platform_from_tag(plat_tag)
    except ValueError as e:
        platform = None
        problems.append(str(e))
    modules: dict[str, Binary] = {}
    with zipfile.ZipFile(path) as z:
        wheel_meta = [n for n in z.namelist() if n.endswith(".dist-info/WHEEL")]
        if len(wheel_meta) != 1:
            problems.append(f"{len(wheel_meta)} .dist-info/WHEEL files, expected 1")
        else:
            tags = re.findall(r"^Tag: (\S+)$", z.read(wheel_meta[0]).decode(), re.MULTILINE)
            if tags != [f"{py_tag}-{abi_tag}-{plat_tag}"]:
                problems.append(
                    f"WHEEL metadata tags {tags} differ from the file name's "
                    f"{py_tag}-{abi_tag}-{plat_tag}"
                )
        for name in z.namelist():
            with z.open(name) as f:
                head = f.read(4)
            if not is_native(head):
                continue
            try:
                modules[name] = binary = parse_binary(z.read(name))
            except FormatError as e:
                problems.append(f"{name}: {e}")
                continue
            if platform is not None:
                if not name.endswith(platform.suffix):
                    problems.append(
                        f"{name}: a {platform.name} abi3 module ends in {platform.suffix}"
                    )
                init = "PyInit_" + name.rsplit("/", 1)[-1].split(".", 1)[0]
                problems += [f"{name}: {p}" for p in binary_problems(binary, platform, init)]
    if not modules:
        problems.append("no native module (ELF / PE / Mach-O) in the wheel")
    return WheelReport(path, platform, modules, problems)


def describe(report: WheelReport) -> str:
    lines = [f"{report.path.name} ({report.platform.name if report.platform else '?'})"]
    for name, b in report.modules.items():
        extra = []
        if b.glibc_max:
            extra.append("newest glibc symbol GLIBC_" + ".".join(map(str, b.glibc_max)))
        if b.macos_min:
            extra.append("minimum macOS " + ".".join(map(str, b.macos_min)))
        if b.format == "Mach-O":
            extra.append(f"code signature {b.signature or 'none'}")
        lines.append(f"  {name}: {b.format} {b.arch}" + (f"; {'; '.join(extra)}" if extra else ""))
        lines.append(f"    imports: {', '.join(b.imports) or '(none)'}")
        init = [e for e in b.exports or [] if e.startswith("PyInit_")]
        lines.append(
            f"    exports: {', '.join(init) or '(no PyInit_)'} "
            f"({len(b.exports) if b.exports is not None else '?'} in all)"
        )
    lines += [f"  FAIL: {p}" for p in report.problems]
    lines.append("  ok" if not report.problems else f"  {len(report.problems)} problem(s)")
    return "\n".join(lines)


# The Blender platforms addon/blender_manifest.toml declares; dist/ must hold a wheel for each.
REQUIRED_PLATFORMS = ("windows-x64", "macos-arm64", "macos-x64", "linux-x64")


def main(argv: list[str]) -> int:
    """Checks the wheels named in `argv`, or every dist/augmg-*.whl and then also that dist/
    holds one wheel for each of REQUIRED_PLATFORMS. Returns the exit status."""
    wheels = [Path(a) for a in argv] or sorted((REPO / "dist").glob("augmg-*.whl"))
    if not wheels:
        print("check_wheels: FAIL: no dist/augmg-*.whl: run scripts/setup.sh", file=sys.stderr)
        return 1
    reports = [check_wheel(w) for w in wheels]
    failures = [f"{r.path.name}: {p}" for r in reports for p in r.problems]
    if not argv:
        have = [r.platform.name for r in reports if r.platform]
        failures += [
            f"dist/ holds {have.count(p)} {p} wheels, expected 1"
            for p in REQUIRED_PLATFORMS
            if have.count(p) != 1
        ]
    for r in reports:
        print(describe(r))
    for f in failures:
        print(f"check_wheels: FAIL: {f}", file=sys.stderr)
    if failures:
        return 1
    print(f"check_wheels: {len(reports)} wheels ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
