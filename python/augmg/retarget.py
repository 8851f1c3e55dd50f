"""Retargeting: a motion of one skeleton played by another (other names, rest pose, proportions).

Both skeletons are split into the same chains between key joints found by name (CMU, DeepMimic,
iClone CC, assimp, Mixamo, Rigify and more): every bone on a chain is aimed where the source's
chain points, the hips and chest take the source's body frame, other bones keep their reference
pose, and the hips follow the source's path scaled by the ratio of leg lengths, at the height
that puts planted feet on the target's floor. Any role the names miss is given in a bone map:
``{"source": {role: joint}, "target": {role: joint}}`` (roles in :data:`ROLES`), saved and read
as a small JSON file.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path

from augmg import _args
from augmg._native import RETARGET_ROLES, Motion, retarget_roles
from augmg._native import Retarget as _Retarget

__all__ = [
    "ROLES",
    "BoneMap",
    "Retarget",
    "find_roles",
    "load_bone_map",
    "retarget",
    "save_bone_map",
]

ROLES: tuple[str, ...] = tuple(RETARGET_ROLES)

BoneMap = Mapping[str, Mapping[str, str]]


def _side(bone_map: BoneMap | None, side: str) -> dict[str, str]:
    if bone_map is None:
        return {}
    unknown = set(bone_map) - {"source", "target"}
    if unknown:
        raise ValueError(f"bone map: unknown keys {sorted(unknown)}; use 'source' and 'target'")
    part = bone_map.get(side, {})
    if not isinstance(part, Mapping) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in part.items()
    ):
        raise ValueError(f"bone map: {side!r} must map role names to joint names")
    return dict(part)


class Retarget:
    """A retarget from ``source``'s skeleton to ``target``'s (any motion of each skeleton).

    Bones off the chains keep ``target``'s typical pose (every joint's rotation averaged over
    its frames: a rig's rest pose when ``target`` is that one frame; a BVH's rest pose can be
    any pose), or its pose at ``reference_frame``, relative to their parent.
    """

    def __init__(
        self,
        source: Motion,
        target: Motion,
        bone_map: BoneMap | None = None,
        reference_frame: int | None = None,
    ) -> None:
        self._native = _Retarget(
            source,
            target,
            _side(bone_map, "source"),
            _side(bone_map, "target"),
            None if reference_frame is None else _args.count("reference_frame", reference_frame),
        )

    def apply(self, motion: Motion, foot_lock: bool = True) -> Motion:
        """``motion`` (of the source skeleton) played by the target skeleton: a new Motion.
        ``foot_lock`` holds a target foot where it landed while the source's is planted."""
        return self._native.apply(motion, bool(foot_lock))

    def mapping(self) -> list[tuple[str, str]]:
        """How each target joint moves, in joint order: ``(joint, "forearm.L <- LeftForeArm")``,
        ``"pelvis frame"``, ``"chest frame"`` or ``"rest"``."""
        return self._native.mapping()

    @property
    def scale(self) -> float:
        """Target legs' length over the source's: the scale of the root's path."""
        return self._native.scale


def find_roles(motion: Motion, overrides: Mapping[str, str] | None = None) -> dict[str, str | None]:
    """The joint every role of :data:`ROLES` is found at in ``motion``'s skeleton (by the name
    rules and ``overrides``, role -> joint name): what a retarget reads, to show or correct.
    A point at the end of a bone reads ``"<joint> (end)"``; ``None`` is a toe the skeleton
    does not have. Errors name the roles that could not be found."""
    clean = _side({"target": overrides or {}}, "target")
    return dict(retarget_roles(motion, clean))


def retarget(
    motion: Motion, target: Motion, bone_map: BoneMap | None = None, foot_lock: bool = True
) -> Motion:
    """``motion`` played by ``target``'s skeleton (see :class:`Retarget`)."""
    return Retarget(motion, target, bone_map).apply(motion, foot_lock)


def save_bone_map(path: str | os.PathLike[str], bone_map: BoneMap) -> Path:
    """Writes a bone map as JSON; returns the path."""
    clean = {side: _side(bone_map, side) for side in ("source", "target")}
    out = Path(path)
    out.write_text(json.dumps(clean, indent=2, sort_keys=True) + "\n")
    return out


#: The largest bone map file read (a map names a few dozen joints).
MAX_BONE_MAP_BYTES = 1 << 20


def load_bone_map(path: str | os.PathLike[str]) -> dict[str, dict[str, str]]:
    """Reads a bone map written by :func:`save_bone_map`; errors name the file (which must be
    a regular file of at most :data:`MAX_BONE_MAP_BYTES`)."""
    where = os.fspath(path)
    if not Path(path).is_file():
        raise ValueError(f"{where}: not a bone map file (missing, or not a regular file)")
    with open(path, "rb") as f:
        raw = f.read(MAX_BONE_MAP_BYTES + 1)
    if len(raw) > MAX_BONE_MAP_BYTES:
        raise ValueError(f"{where}: not a bone map: larger than {MAX_BONE_MAP_BYTES} bytes")
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"{os.fspath(path)}: not a bone map: {e}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{os.fspath(path)}: a bone map is a JSON object")
    try:
        return {side: _side(data, side) for side in ("source", "target")}
    except ValueError as e:
        raise ValueError(f"{os.fspath(path)}: {e}") from None
