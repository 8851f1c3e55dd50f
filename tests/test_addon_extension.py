"""Acceptance: the built extension zip installs into a fresh Blender, imports a BVH, disables;
and each platform's zip carries exactly that platform's wheel.

scripts/build_extension.sh makes one zip per platform (Blender's ``build --split-platforms``):
dist/augmg-<version>-{linux_x64,windows_x64,macos_arm64,macos_x64}.zip. The Linux x64 one is
the one installed here.

Runs in a subprocess (the same Python, so under bpy 5.0 or 4.5) with a fresh Blender user
directory: the bpy module honours BLENDER_USER_RESOURCES, BLENDER_USER_CONFIG,
BLENDER_USER_SCRIPTS and BLENDER_USER_EXTENSIONS (checked with ``bpy.utils.user_resource``).
The zip bundles the augmg wheel; Blender installs it into the extensions' own site-packages.
A real Blender has no other augmg, but this interpreter's venv does, and on a first install
Blender appends that directory to the END of sys.path (``addon_utils._extension_sync_wheels``;
only on the next start does it go first). So the script hides the venv's augmg with a meta-path
finder, checks that ``import augmg`` fails before the install, and that afterwards it resolves
to the bundled wheel and the operator works with it. PyAV is hidden the same way: with no
ffmpeg program on PATH, the extension's own PyAV decodes a shared video.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import textwrap
import tomllib
import zipfile
from pathlib import Path

import pytest

from scripts.check_wheels import platform_from_tag

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
BVH = DATA / "mocap" / "deepmimic" / "bvh" / "humanoid3d_kick.bvh"
VIDEO = DATA / "video" / "pose2sim_single" / "cam02.mp4"
MANIFEST = tomllib.loads((REPO / "addon" / "blender_manifest.toml").read_text())
PLATFORMS = ("windows-x64", "macos-arm64", "macos-x64", "linux-x64")
# Blender's build names a platform's zip <id>-<version>-<platform with "_" for "-">.zip.
ZIPS = {
    p: REPO / "dist" / f"{MANIFEST['id']}-{MANIFEST['version']}-{p.replace('-', '_')}.zip"
    for p in PLATFORMS
}
LINUX_ZIP = ZIPS["linux-x64"]


def wheel_platform(wheel: str) -> str:
    """The Blender platform of a wheel file name (scripts/check_wheels.py's reading of its
    platform tag, independent of Blender's own filter that split the zips)."""
    return platform_from_tag(Path(wheel).stem.split("-")[-1]).name


SCRIPT = textwrap.dedent(
    """
    import importlib.machinery, json, os, site, sys

    INTERPRETER_SITE = set(site.getsitepackages())

    class HideInterpreterAugmg:
        # Find augmg and av anywhere on sys.path except the interpreter's own site-packages.

        def find_spec(self, name, path=None, target=None):
            if name not in ("augmg", "av"):
                return None
            paths = [p for p in sys.path if p not in INTERPRETER_SITE]
            spec = importlib.machinery.PathFinder.find_spec(name, paths)
            if spec is None:
                raise ModuleNotFoundError("augmg hidden from the interpreter's site-packages")
            return spec

    sys.meta_path.insert(0, HideInterpreterAugmg())

    import bpy
    import addon_utils

    zip_path, bvh, user, video, empty = sys.argv[1:6]
    out = {"user_extensions": bpy.utils.user_resource("EXTENSIONS")}
    assert out["user_extensions"].startswith(user), out
    try:
        import augmg
        out["augmg_before_install"] = augmg.__file__
    except ModuleNotFoundError:
        out["augmg_before_install"] = None
    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = bpy.ops.extensions.package_install_files(
        filepath=zip_path, repo="user_default", enable_on_install=True
    )
    out["install"] = sorted(result)
    module = "bl_ext.user_default.augmg"
    out["enabled"] = module in bpy.context.preferences.addons
    out["loaded"] = addon_utils.check(module)
    out["operator"] = hasattr(bpy.ops.augmg, "import_mocap") and "AUGMG_OT_import_mocap" in dir(
        bpy.types
    )
    out["import"] = sorted(bpy.ops.augmg.import_mocap(filepath=bvh))
    obj = bpy.context.object
    out["object"] = [obj.name, obj.type, len(obj.data.bones)]
    out["action"] = obj.animation_data.action.name
    import augmg
    out["augmg_file"] = augmg.__file__
    # Reference video with no ffmpeg program: the bundled PyAV decodes it.
    os.environ["PATH"] = empty
    os.environ.pop("AUGMG_FFMPEG", None)
    os.environ.pop("AUGMG_FFPROBE", None)
    import av
    out["av_file"] = av.__file__
    v = augmg.load_video(video)
    out["video"] = [v.source.backend, v.frame_count, list(v.frames.shape[1:])]
    out["backends"] = {k: augmg.video_backends()[k] for k in ("cli", "pyav", "default")}
    bpy.ops.preferences.addon_disable(module=module)
    out["enabled_after_disable"] = module in bpy.context.preferences.addons
    out["operator_after_disable"] = "AUGMG_OT_import_mocap" in dir(bpy.types)
    out["panel_after_disable"] = "AUGMG_PT_import_mocap" in dir(bpy.types)
    print("RESULT " + json.dumps(out))
    sys.stdout.flush()
    """
)


def test_manifest_declares_every_platform_and_wheel():
    assert sorted(MANIFEST["platforms"]) == sorted(PLATFORMS)
    for package in ("augmg", "av"):
        ours = [w for w in MANIFEST["wheels"] if Path(w).name.startswith(f"{package}-")]
        assert sorted(map(wheel_platform, ours)) == sorted(PLATFORMS), package
    assert len(MANIFEST["wheels"]) == 2 * len(PLATFORMS)


@pytest.mark.parametrize("platform", PLATFORMS)
def test_platform_zip_holds_only_its_wheels(platform):
    """Each zip: the augmg wheel and the PyAV wheel of its platform, nothing else."""
    zip_path = ZIPS[platform]
    assert zip_path.is_file(), f"{zip_path} does not exist: run scripts/build_extension.sh"
    with zipfile.ZipFile(zip_path) as z:
        names = z.namelist()
        manifest = tomllib.loads(z.read("blender_manifest.toml").decode())
    wheels = sorted(n for n in names if n.endswith(".whl"))
    assert len(wheels) == 2, wheels
    ours, av = wheels
    assert ours.startswith("wheels/augmg-") and av.startswith("wheels/av-18.1.1-"), wheels
    assert wheel_platform(ours) == wheel_platform(av) == platform, wheels
    # augmg's is the one in dist/ (the one scripts/check_wheels.py checked), PyAV's the one
    # setup.sh downloaded with the pinned hash.
    cache = Path(os.environ.get("AUGMG_HOME", Path.home() / ".cache" / "augmg")) / "wheels"
    with zipfile.ZipFile(zip_path) as z:
        assert z.read(ours) == (REPO / "dist" / Path(ours).name).read_bytes()
        digest = hashlib.sha256(z.read(av)).hexdigest()
    assert digest == hashlib.sha256((cache / Path(av).name).read_bytes()).hexdigest()
    assert (
        f"--hash=sha256:{digest}" in (REPO / "scripts" / "requirements-extension.txt").read_text()
    )
    # Blender reads the platforms and wheels of the generated section, not the source's lists.
    generated = manifest["build"]["generated"]
    assert generated["platforms"] == [platform], generated
    assert sorted(generated["wheels"]) == [f"./{ours}", f"./{av}"], generated
    assert manifest["platforms"] == MANIFEST["platforms"]  # the source manifest, unchanged
    assert "__init__.py" in names
    assert not any(n.startswith("wheels/") and n not in wheels for n in names)


@pytest.mark.blender
def test_extension_installs_imports_and_disables(tmp_path):
    assert LINUX_ZIP.is_file(), (
        f"{LINUX_ZIP} does not exist: run scripts/setup.sh (or build_extension.sh)"
    )
    pytest.importorskip("bpy")
    user = tmp_path / "blender_user"
    env = dict(os.environ)
    for var, sub in (
        ("BLENDER_USER_RESOURCES", ""),
        ("BLENDER_USER_CONFIG", "config"),
        ("BLENDER_USER_SCRIPTS", "scripts"),
        ("BLENDER_USER_EXTENSIONS", "extensions"),
    ):
        env[var] = str(user / sub)
    env.pop("PYTHONPATH", None)
    empty = tmp_path / "no-programs"  # PATH inside Blender once installed: no ffmpeg
    empty.mkdir()
    script = tmp_path / "install.py"
    script.write_text(SCRIPT)
    proc = subprocess.run(
        [sys.executable, str(script), str(LINUX_ZIP), str(BVH), str(user), str(VIDEO), str(empty)],
        cwd=tmp_path,  # not the repo: its python/ dir must not shadow anything
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")]
    assert proc.returncode == 0 and lines, proc.stdout[-3000:] + proc.stderr[-3000:]
    out = json.loads(lines[-1][len("RESULT ") :])
    assert out["augmg_before_install"] is None
    assert out["install"] == ["FINISHED"]
    assert out["enabled"] and out["loaded"][0] and out["loaded"][1], out
    assert out["operator"]
    assert out["import"] == ["FINISHED"]
    assert out["object"] == ["humanoid3d_kick", "ARMATURE", 13]
    assert out["action"] == "humanoid3d_kick"
    extensions = Path(out["user_extensions"]).resolve()
    assert Path(out["augmg_file"]).resolve().is_relative_to(extensions), out["augmg_file"]
    assert not out["enabled_after_disable"]
    assert not out["operator_after_disable"] and not out["panel_after_disable"]
    assert Path(out["av_file"]).resolve().is_relative_to(extensions), out["av_file"]
    assert out["backends"] == {"cli": False, "pyav": "18.1.1", "default": "pyav"}
    assert out["video"] == ["pyav", 34, [120, 160]]
