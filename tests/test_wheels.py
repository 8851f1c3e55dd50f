"""scripts/check_wheels.py: the real dist/ wheels pass, and each of its checks can fail.

The failing cases use minimal ELF / PE / Mach-O images built here with struct (so they run
without any wheel), and the real modules of dist/'s wheels with one import-table entry patched
in place (a DLL renamed to python311.dll, a dylib to libpython, a DT_NEEDED to libpython3.so).
"""

from __future__ import annotations

import hashlib
import re
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from scripts import check_wheels as cw

REPO = Path(__file__).resolve().parents[1]
WHEELS = sorted((REPO / "dist").glob("augmg-*.whl"))
INIT = "PyInit__native"

LINUX = cw.platform_from_tag("manylinux_2_28_x86_64")
WINDOWS = cw.platform_from_tag("win_amd64")
MAC_ARM = cw.platform_from_tag("macosx_11_0_arm64")
MAC_X64 = cw.platform_from_tag("macosx_10_12_x86_64")


# --- minimal images ----------------------------------------------------------------------------


def make_elf(
    needed: list[str], machine: int = 62, glibc: str = "GLIBC_2.17", exports=(INIT,)
) -> bytes:
    """A 64-bit ELF shared object: one PT_LOAD over the file; PT_DYNAMIC with DT_NEEDED,
    DT_STRTAB and DT_VERNEED (one glibc version); sections .dynstr (1) and .dynsym (2)."""
    strs = bytearray(b"\0")
    at = {}
    for s in [*needed, "libc.so.6", glibc, *exports]:
        at[s] = len(strs)
        strs += s.encode() + b"\0"
    strtab = 64 + 2 * 56
    verneed = (strtab + len(strs) + 7) & ~7
    dynsym = verneed + 32
    dynamic = dynsym + 24 * (1 + len(exports))
    dyn = [(1, at[n]) for n in needed]
    dyn += [(5, strtab), (10, len(strs)), (0x6FFFFFFE, verneed), (0x6FFFFFFF, 1), (0, 0)]
    shoff = dynamic + 16 * len(dyn)
    size = shoff + 3 * 64
    out = bytearray(size)
    struct.pack_into("<4sBBBB8x", out, 0, b"\x7fELF", 2, 1, 1, 0)
    struct.pack_into("<HHIQQQIHHHHHH", out, 16, 3, machine, 1, 0, 64, shoff, 0, 64, 56, 2, 64, 3, 0)
    struct.pack_into("<IIQQQQQQ", out, 64, 1, 5, 0, 0, 0, size, size, 0x1000)  # PT_LOAD
    struct.pack_into("<IIQQQQQQ", out, 120, 2, 6, dynamic, dynamic, 0, 16 * len(dyn), 0, 8)
    out[strtab : strtab + len(strs)] = strs
    struct.pack_into("<HHIII", out, verneed, 1, 1, at["libc.so.6"], 16, 0)  # Elf64_Verneed
    struct.pack_into("<IHHII", out, verneed + 16, 0, 0, 2, at[glibc], 0)  # Elf64_Vernaux
    for i, name in enumerate(exports):  # STB_GLOBAL STT_FUNC, defined (section 2)
        struct.pack_into("<IBBHQQ", out, dynsym + 24 * (i + 1), at[name], 0x12, 0, 2, 0x1000, 8)
    for i, entry in enumerate(dyn):
        struct.pack_into("<qQ", out, dynamic + 16 * i, *entry)
    section = "<IIQQQQIIQQ"  # name, type, flags, addr, offset, size, link, info, align, entsize
    struct.pack_into(section, out, shoff + 64, 0, 3, 2, strtab, strtab, len(strs), 0, 0, 1, 0)
    dynsym_size = dynamic - dynsym
    struct.pack_into(section, out, shoff + 128, 0, 11, 2, dynsym, dynsym, dynsym_size, 1, 1, 8, 24)
    return bytes(out)


def make_pe(
    dlls: list[str],
    delay: list[str] = (),
    machine: int = 0x8664,
    exports: list[str] = (INIT,),
) -> bytes:
    """A PE32+ DLL with one section holding the export, import and delay-import directories."""
    sect_rva, sect_raw = 0x1000, 0x200
    body = bytearray()

    def put(b: bytes) -> int:
        body.extend(b)
        return sect_rva + len(body) - len(b)

    def name_rva(s: str) -> int:
        return put(s.encode() + b"\0")

    export_names = [name_rva(e) for e in exports]
    names_table = put(b"".join(struct.pack("<I", r) for r in export_names) or b"\0\0\0\0")
    export_dir = put(
        struct.pack("<IIHHIIIIIII", 0, 0, 0, 0, 0, 1, len(exports), len(exports), 0, names_table, 0)
    )
    import_names = [name_rva(d) for d in dlls]
    delay_names = [name_rva(d) for d in delay]
    imports = put(b"".join(struct.pack("<IIIII", 0, 0, 0, r, 0) for r in import_names) + bytes(20))
    delays = put(b"".join(struct.pack("<IIIIIIII", 1, r, 0, 0, 0, 0, 0, 0) for r in delay_names))
    put(bytes(32))
    pe = 0x40
    opt = pe + 24
    out = bytearray(sect_raw + len(body))
    out[:2] = b"MZ"
    struct.pack_into("<I", out, 0x3C, pe)
    out[pe : pe + 4] = b"PE\0\0"
    struct.pack_into("<HHIIIHH", out, pe + 4, machine, 1, 0, 0, 0, 240, 0x2022)
    struct.pack_into("<H", out, opt, 0x20B)
    struct.pack_into("<I", out, opt + 108, 16)
    struct.pack_into("<II", out, opt + 112, export_dir, 40)
    struct.pack_into("<II", out, opt + 112 + 8, imports, 20 * (len(dlls) + 1))
    if delay:
        struct.pack_into("<II", out, opt + 112 + 8 * 13, delays, 32 * (len(delay) + 1))
    struct.pack_into("<8sIIII", out, opt + 240, b".rdata", len(body), sect_rva, len(body), sect_raw)
    out[sect_raw:] = body
    return bytes(out)


def make_macho(
    dylibs: list[str],
    cpu: int = 0x0100000C,
    minos: tuple[int, int] = (11, 0),
    sign: bool = True,
    exports: list[str] = (INIT,),
) -> bytes:
    """A thin 64-bit MH_DYLIB: LC_BUILD_VERSION, LC_LOAD_DYLIB each, LC_SYMTAB, and (sign) an
    ad-hoc LC_CODE_SIGNATURE whose SHA-256 page hashes cover the file before it."""
    cmds = [struct.pack("<IIIIII", 0x32, 24, 1, minos[0] << 16 | minos[1] << 8, 0, 0)]
    for d in dylibs:
        name = d.encode() + b"\0"
        size = (24 + len(name) + 7) & ~7
        cmds.append(struct.pack("<IIIIII", 0xC, size, 24, 0, 0, 0) + name.ljust(size - 24, b"\0"))
    n_cmds = len(cmds) + 1 + sign
    sizeofcmds = sum(map(len, cmds)) + 24 + 16 * sign
    symoff = 32 + sizeofcmds
    strs = bytearray(b"\0")
    syms = bytearray()
    for e in exports:
        syms += struct.pack("<IBBHQ", len(strs), 0x0F, 1, 0, 0x1000)  # N_SECT | N_EXT
        strs += b"_" + e.encode() + b"\0"
    stroff = symoff + len(syms)
    cmds.append(struct.pack("<IIIIII", 0x2, 24, symoff, len(exports), stroff, len(strs)))
    code_end = (stroff + len(strs) + 15) & ~15
    sig = b""
    if sign:
        cmds.append(b"")  # placeholder: the signature command needs the final code bytes
    header = struct.pack("<IiIIIIII", 0xFEEDFACF, cpu, 0, 6, n_cmds, sizeofcmds, 0, 0)

    def assemble(sig_cmd: bytes) -> bytes:
        code = header + b"".join(cmds[:-1] if sign else cmds) + sig_cmd + syms + strs
        return code.ljust(code_end, b"\0")

    if not sign:
        return assemble(b"")
    page_log2 = 12
    ncode = (code_end + 4095) >> page_log2
    cd_len = 44 + 32 * ncode
    sig_len = 20 + cd_len
    code = assemble(struct.pack("<IIII", 0x1D, 16, code_end, sig_len))
    hashes = b"".join(
        hashlib.sha256(code[n << page_log2 : min((n + 1) << page_log2, code_end)]).digest()
        for n in range(ncode)
    )
    cd = struct.pack(
        ">IIIIIIIIIBBBBI",
        0xFADE0C02,
        cd_len,
        0x20400,
        2,
        44,
        0,
        0,
        ncode,
        code_end,
        32,
        2,
        0,
        page_log2,
        0,
    )
    sig = struct.pack(">IIIII", 0xFADE0CC0, sig_len, 1, 0, 20) + cd + hashes
    return code + sig


def problems(binary: bytes, platform: cw.Platform) -> list[str]:
    return cw.binary_problems(cw.parse_binary(binary), platform, INIT)


def assert_rejected(found: list[str], pattern: str) -> None:
    assert any(re.search(pattern, p) for p in found), (pattern, found)


# --- the minimal images: accepted as built, rejected once broken --------------------------------


def test_minimal_images_parse_and_pass():
    elf = cw.parse_binary(make_elf(["libc.so.6", "libm.so.6"]))
    assert (elf.format, elf.arch, elf.imports) == ("ELF", "x86-64", ["libc.so.6", "libm.so.6"])
    assert elf.glibc_max == (2, 17) and elf.exports == [INIT]
    pe = cw.parse_binary(make_pe(["python3.dll", "KERNEL32.dll"], delay=["bcrypt.dll"]))
    assert (pe.format, pe.arch) == ("PE32+", "x86-64")
    assert pe.imports == ["python3.dll", "KERNEL32.dll", "bcrypt.dll"] and pe.exports == [INIT]
    mac = cw.parse_binary(make_macho(["/usr/lib/libSystem.B.dylib", "/usr/lib/libiconv.2.dylib"]))
    assert (mac.format, mac.arch, mac.macos_min, mac.signature) == (
        "Mach-O",
        "arm64",
        (11, 0, 0),
        "valid",
    )
    assert mac.imports == ["/usr/lib/libSystem.B.dylib", "/usr/lib/libiconv.2.dylib"]
    assert mac.exports == [INIT]
    assert problems(make_elf(["libc.so.6", "libpthread.so.0"]), LINUX) == []
    assert problems(make_pe(["python3.dll", "api-ms-win-crt-heap-l1-1-0.dll"]), WINDOWS) == []
    assert problems(make_macho(["/usr/lib/libSystem.B.dylib"]), MAC_ARM) == []
    x64 = make_macho(["/usr/lib/libSystem.B.dylib"], cpu=0x01000007, minos=(10, 12), sign=False)
    assert problems(x64, MAC_X64) == []


@pytest.mark.parametrize(
    ("dll", "pattern"),
    [
        ("python311.dll", "a version-specific Python DLL"),
        ("python313.dll", "a version-specific Python DLL"),
        ("libgcc_s_seh-1.dll", "a MinGW runtime DLL"),
        ("libwinpthread-1.dll", "a MinGW runtime DLL"),
        ("libstdc++-6.dll", "a MinGW runtime DLL"),
        ("vcruntime140.dll", "not python3.dll, the UCRT or a Windows system DLL"),
    ],
)
def test_pe_forbidden_imports_fail(dll, pattern):
    found = problems(make_pe(["python3.dll", dll]), WINDOWS)
    assert_rejected(found, f"imports {re.escape(dll)}: {pattern}")
    # The delay-import directory is read too.
    assert_rejected(problems(make_pe(["python3.dll"], delay=[dll]), WINDOWS), re.escape(dll))


def test_pe_wrong_machine_exports_and_tag_fail():
    assert_rejected(problems(make_pe(["python3.dll"], machine=0xAA64), WINDOWS), "PE32\\+ arm64")
    assert_rejected(problems(make_pe(["python3.dll"], exports=[]), WINDOWS), "does not export")
    leaky = make_pe(["python3.dll"], exports=[INIT, "_CRT_INIT"])
    assert_rejected(problems(leaky, WINDOWS), "1 symbols besides PyInit__native")
    assert_rejected(problems(make_pe(["python3.dll"]), LINUX), "tag promises ELF")


@pytest.mark.parametrize(
    ("lib", "pattern"),
    [
        ("libpython3.11.so.1.0", "links libpython"),
        ("libpython3.so", "links libpython"),
        ("libstdc++.so.6", "not a manylinux_2_28 base library"),
        ("libavcodec.so.59", "not a manylinux_2_28 base library"),
    ],
)
def test_elf_forbidden_needed_fail(lib, pattern):
    assert_rejected(
        problems(make_elf(["libc.so.6", lib]), LINUX), f"DT_NEEDED {re.escape(lib)}: {pattern}"
    )


def test_elf_wrong_machine_glibc_and_exports_fail():
    assert_rejected(problems(make_elf(["libc.so.6"], machine=183), LINUX), "ELF arm64")
    assert_rejected(problems(make_elf(["libc.so.6"], glibc="GLIBC_2.34"), LINUX), "GLIBC_2.34")
    assert_rejected(problems(make_elf(["libc.so.6"], exports=["other"]), LINUX), "export")
    assert_rejected(problems(make_elf(["libc.so.6"]), MAC_X64), "tag promises Mach-O")


@pytest.mark.parametrize(
    ("dylib", "pattern"),
    [
        ("/Library/Frameworks/Python.framework/Versions/3.11/Python", "libpython"),
        ("@rpath/libpython3.11.dylib", "libpython"),
        ("/opt/homebrew/lib/libavcodec.61.dylib", "not a macOS system library"),
        ("@rpath/libc++.1.dylib", "not a macOS system library"),
    ],
)
def test_macho_forbidden_dylibs_fail(dylib, pattern):
    found = problems(make_macho(["/usr/lib/libSystem.B.dylib", dylib]), MAC_ARM)
    assert_rejected(found, f"links {re.escape(dylib)}: {pattern}")


def test_macho_arch_version_signature_fail():
    system = ["/usr/lib/libSystem.B.dylib"]
    assert_rejected(problems(make_macho(system), MAC_X64), "Mach-O arm64, the tag promises")
    assert_rejected(problems(make_macho(system, minos=(14, 0)), MAC_ARM), "minimum macOS 14.0")
    assert_rejected(problems(make_macho(system, sign=False), MAC_ARM), "without LC_CODE_SIGNATURE")
    tampered = bytearray(make_macho(system))
    tampered[40] ^= 1  # inside the first load command: page 0 no longer matches its hash
    assert_rejected(problems(bytes(tampered), MAC_ARM), "code signature broken: page 0")
    fat = b"\xca\xfe\xba\xbe" + bytes(28)
    with pytest.raises(cw.FormatError, match="universal"):
        cw.parse_binary(fat)


def test_platform_tags():
    assert (LINUX.name, LINUX.version) == ("linux-x64", (2, 28))
    assert (MAC_ARM.name, MAC_ARM.arch, MAC_X64.name) == ("macos-arm64", "arm64", "macos-x64")
    assert WINDOWS.format == "PE32+"
    with pytest.raises(ValueError, match="platform tag"):
        cw.platform_from_tag("manylinux_2_28_aarch64")


# --- the real wheels -------------------------------------------------------------------------


def wheel_for(platform: str) -> Path:
    found = [w for w in WHEELS if cw.check_wheel(w).platform.name == platform]
    assert len(found) == 1, f"one {platform} wheel expected in dist/: run scripts/setup.sh"
    return found[0]


def module_of(wheel: Path) -> tuple[str, bytes]:
    with zipfile.ZipFile(wheel) as z:
        [name] = [n for n in z.namelist() if n.endswith((".so", ".pyd"))]
        return name, z.read(name)


def test_dist_wheels_pass():
    assert WHEELS, "dist/augmg-*.whl does not exist: run scripts/setup.sh"
    reports = [cw.check_wheel(w) for w in WHEELS]
    assert sorted(r.platform.name for r in reports) == sorted(cw.REQUIRED_PLATFORMS)
    for r in reports:
        assert r.problems == [], cw.describe(r)
        [binary] = r.modules.values()
        assert binary.exports is not None and INIT in binary.exports
    assert cw.main([]) == 0


def patched(data: bytes, old: str, new: str) -> bytes:
    """`data` with the NUL-terminated string `old` overwritten in place by `new` (no longer)."""
    assert len(new) <= len(old)
    key = old.encode() + b"\0"
    assert data.count(key) >= 1, old
    at = data.index(key)
    return data[:at] + new.encode().ljust(len(key), b"\0") + data[at + len(key) :]


def test_real_windows_module_with_python311_fails(tmp_path):
    wheel = wheel_for("windows-x64")
    name, data = module_of(wheel)
    binary = cw.parse_binary(data)
    assert "python3.dll" in binary.imports
    assert not any(cw.PE_MINGW_RUNTIME.match(d) for d in binary.imports)
    longest = max(binary.imports, key=len)  # room for "python311.dll" in place
    bad = patched(data, longest, "python311.dll")
    found = cw.binary_problems(cw.parse_binary(bad), WINDOWS, INIT)
    assert found == [
        "imports python311.dll: a version-specific Python DLL (not abi3; must be python3.dll)"
    ]
    assert_rejected(
        cw.binary_problems(
            cw.parse_binary(patched(data, longest, "libwinpthread-1.dll")), WINDOWS, INIT
        ),
        "MinGW runtime",
    )
    # The command line names the wheel and the entry, and exits 1.
    bad_wheel = tmp_path / wheel.name
    with zipfile.ZipFile(wheel) as src, zipfile.ZipFile(bad_wheel, "w") as dst:
        for item in src.infolist():
            dst.writestr(item, bad if item.filename == name else src.read(item))
    proc = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "check_wheels.py"), str(bad_wheel)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 1
    assert f"FAIL: {wheel.name}: {name}: imports python311.dll" in proc.stderr


def test_real_macos_modules_with_libpython_fail():
    for platform, tag in (("macos-arm64", MAC_ARM), ("macos-x64", MAC_X64)):
        _name, data = module_of(wheel_for(platform))
        binary = cw.parse_binary(data)
        assert "/usr/lib/libSystem.B.dylib" in binary.imports
        if platform == "macos-arm64":
            assert binary.signature == "valid"
        bad = patched(data, "/usr/lib/libSystem.B.dylib", "/usr/lib/libpython3.dylib")
        found = cw.binary_problems(cw.parse_binary(bad), tag, INIT)
        assert_rejected(found, "links /usr/lib/libpython3.dylib: libpython")
        if platform == "macos-arm64":  # the patch also breaks the signature, as stripping would
            assert_rejected(found, "code signature broken")


def test_real_linux_module_with_libpython_fails():
    _name, data = module_of(wheel_for("linux-x64"))
    binary = cw.parse_binary(data)
    assert binary.glibc_max <= (2, 28)
    victim = max(binary.imports, key=len)
    bad = patched(data, victim, "libpython3.so")
    found = cw.binary_problems(cw.parse_binary(bad), LINUX, INIT)
    assert found == ["DT_NEEDED libpython3.so: links libpython (abi3 modules must not)"]


def test_wheel_name_metadata_and_binary_must_agree(tmp_path):
    linux = wheel_for("linux-x64")
    renamed = tmp_path / linux.name.replace("manylinux_2_28_x86_64", "win_amd64")
    shutil.copy(linux, renamed)
    found = cw.check_wheel(renamed).problems
    assert_rejected(found, "WHEEL metadata tags")
    assert_rejected(found, "binary is ELF x86-64, the tag promises PE32\\+ x86-64")
    non_abi3 = tmp_path / linux.name.replace("abi3", "cp311")
    shutil.copy(linux, non_abi3)
    assert_rejected(cw.check_wheel(non_abi3).problems, "ABI tag cp311: not abi3")
