"""Shared pytest setup: the ``blender`` marker, the data directory and the add-on under bpy.

Blender tests import ``bpy`` in-process and load ``addon/`` from the repository as the package
``augmg_addon`` (its imports are relative, so the name does not matter). The add-on is registered
once per session and unregistered at the end: bpy 4.5 hangs at interpreter exit while Python
classes are still registered (measured), so every test module that registers classes must
unregister them again.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
# The package finds the BlazePose models through AUGMG_DATA too (augmg.pose.pose_model_path),
# also when the add-on asks for them: give it the same default the tests use.
os.environ.setdefault("AUGMG_DATA", str(DATA.resolve()))
ADDON_NAME = "augmg_addon"


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "blender: runs Blender (the bpy module) in-process; run with -m blender"
    )


def pytest_sessionstart(session: pytest.Session) -> None:
    """Missing shared data fails the run (tests must not pass by skipping)."""
    if not (DATA / "mocap").is_dir():
        raise pytest.UsageError(f"shared test data not found at {DATA}: set AUGMG_DATA")


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The shared test data (env AUGMG_DATA, default ../shared/data from the repo root)."""
    return DATA


def _load_addon():
    if ADDON_NAME in sys.modules:
        return sys.modules[ADDON_NAME]
    spec = importlib.util.spec_from_file_location(
        ADDON_NAME, REPO / "addon" / "__init__.py", submodule_search_locations=[str(REPO / "addon")]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[ADDON_NAME] = module
    spec.loader.exec_module(module)
    return module


_registered: list = []


@pytest.fixture(scope="session")
def addon():
    """The add-on package, registered in the in-process Blender for the whole session."""
    bpy = pytest.importorskip("bpy")
    module = _load_addon()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    module.register()
    _registered.append(module)
    yield module
    if _registered:
        _registered.pop().unregister()


@pytest.fixture
def blank(addon):
    """An empty factory-settings scene (the add-on stays registered); returns ``bpy``."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy


def pytest_unconfigure(config: pytest.Config) -> None:
    while _registered:  # a session that ended abnormally must not hang bpy 4.5 at exit
        _registered.pop().unregister()
