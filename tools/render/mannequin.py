"""The mannequin: one capsule mesh object per segment, posed by world matrices (bpy)."""

from __future__ import annotations

import math

import bpy
import numpy as np
from mathutils import Matrix

from .performance import Performance

__all__ = ["capsule_mesh", "segment_matrices", "build_mannequin"]


def capsule_mesh(
    name: str, length: float, radius: float, around: int = 12, cap_rings: int = 3
) -> bpy.types.Mesh:
    """A capsule along local +Z: a cylinder from z=0 to z=length with hemispherical caps."""
    profile: list[tuple[float, float]] = []  # (z, ring radius), bottom pole to top pole
    for k in range(cap_rings, 0, -1):
        a = (math.pi / 2) * k / cap_rings
        profile.append((-radius * math.sin(a), radius * math.cos(a)))
    profile.append((0.0, radius))
    profile.append((length, radius))
    for k in range(1, cap_rings + 1):
        a = (math.pi / 2) * k / cap_rings
        profile.append((length + radius * math.sin(a), radius * math.cos(a)))
    verts: list[tuple[float, float, float]] = [(0.0, 0.0, -radius)]
    rings: list[list[int]] = []
    for z, r in profile[1:-1]:
        ring = []
        for i in range(around):
            t = 2 * math.pi * i / around
            ring.append(len(verts))
            verts.append((r * math.cos(t), r * math.sin(t), z))
        rings.append(ring)
    top = len(verts)
    verts.append((0.0, 0.0, length + radius))
    faces: list[tuple[int, ...]] = []
    first, last = rings[0], rings[-1]
    for i in range(around):
        j = (i + 1) % around
        faces.append((0, first[j], first[i]))
        faces.append((top, last[i], last[j]))
    for lo, hi in zip(rings[:-1], rings[1:], strict=True):
        for i in range(around):
            j = (i + 1) % around
            faces.append((lo[i], lo[j], hi[j], hi[i]))
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    mesh.polygons.foreach_set("use_smooth", [True] * len(mesh.polygons))
    mesh.update()
    return mesh


def segment_matrices(perf: Performance) -> tuple[np.ndarray, np.ndarray]:
    """World matrices (F, S, 4, 4) that put each segment's capsule (length = its frame-0
    length) from point a to point b, and those rest lengths (S,)."""
    pos = perf.positions
    a = np.array([s.a for s in perf.segments])
    b = np.array([s.b for s in perf.segments])
    d = pos[:, b, :] - pos[:, a, :]  # (F, S, 3)
    length = np.linalg.norm(d, axis=-1)
    rest = np.maximum(length[0], 1e-6)
    z = d / np.maximum(length, 1e-9)[..., None]
    # Any axis not parallel to z gives x; capsules are round, so the twist is irrelevant.
    helper = np.where(np.abs(z[..., 2:3]) < 0.9, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    y = np.cross(z, x)
    m = np.zeros((*d.shape[:2], 4, 4))
    m[..., :3, 0] = x
    m[..., :3, 1] = y
    m[..., :3, 2] = z * (length / rest)[..., None]
    m[..., :3, 3] = pos[:, a, :]
    m[..., 3, 3] = 1.0
    return m, rest


def build_mannequin(
    perf: Performance, collection: bpy.types.Collection, prefix: str = "AugMG"
) -> tuple[list[bpy.types.Object], np.ndarray]:
    """Capsule objects in ``collection`` and their per-frame world matrices (F, S, 4, 4)."""
    matrices, rest = segment_matrices(perf)
    objects = []
    for i, (seg, length) in enumerate(zip(perf.segments, rest, strict=True)):
        name = f"{prefix}_{perf.point_names[seg.a]}_{perf.point_names[seg.b]}_{i}"
        mesh = capsule_mesh(name, float(length), seg.radius)
        ob = bpy.data.objects.new(name, mesh)
        collection.objects.link(ob)
        ob.matrix_world = Matrix(matrices[0, i].tolist())
        objects.append(ob)
    return objects, matrices
