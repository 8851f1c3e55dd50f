"""The varied scene in Blender: a dressed mannequin, floor, backdrop, clutter, a second moving
thing, and Workbench shading with cast shadows (bpy; the draws are in ``looks``).

Workbench's ``TEXTURE`` colour mode shows each material's active image texture and falls back
to the material's viewport colour, so plain parts are colours and patterns are small tiled
images. Moving things are posed from precomputed world matrices like the mannequin.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import bpy
import numpy as np

from .looks import Look, Stage, cloth_pixels, floor_pixels, gradient_pixels, part_of_segments
from .mannequin import capsule_mesh, segment_matrices
from .performance import Performance

__all__ = ["build_dressed_mannequin", "build_stage", "configure_shading", "hide_in_front"]

#: Radius of the backdrop cylinder and half-size of the floor around the performance, metres.
BACKDROP_M = 90.0
#: Smallest half-size of the textured middle of the floor, metres.
TEXTURED_FLOOR_M = 12.0
BACKDROP_HEIGHT_M = 70.0


def _image(name: str, rgb: np.ndarray) -> bpy.types.Image:
    """A byte image from (H, W, 3) values in [0, 1], row 0 at the bottom."""
    h, w = rgb.shape[:2]
    img = bpy.data.images.new(name, w, h)
    px = np.ones((h, w, 4), dtype=np.float32)
    px[..., :3] = rgb
    img.pixels.foreach_set(px.ravel())
    img.pack()
    return img


def _material(name: str, colour: Any, pixels: np.ndarray | None = None) -> bpy.types.Material:
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = (*colour, 1.0)
    if pixels is not None:
        mat.use_nodes = True
        nodes = mat.node_tree.nodes
        tex = nodes.new("ShaderNodeTexImage")
        tex.image = _image(name, pixels)
        nodes.active = tex
    return mat


def _set_uv(mesh: bpy.types.Mesh, uv_of: Any) -> None:
    """A UV map from vertex positions: ``uv_of(co (N, 3)) -> (N, 2)``, per face corner; the
    ``u`` of a face that wraps around a seam is unwrapped (for round meshes)."""
    co = np.empty(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", co)
    uv = uv_of(co.reshape(-1, 3))
    idx = np.empty(len(mesh.loops), dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", idx)
    corner = uv[idx]
    for poly in mesh.polygons:
        s = slice(poly.loop_start, poly.loop_start + poly.loop_total)
        u = corner[s, 0]
        if np.ptp(u) > 0.5 * uv_of.period:
            corner[s, 0] = np.where(u < u.mean(), u + uv_of.period, u)
    layer = mesh.uv_layers.new(name="UVMap")
    layer.data.foreach_set("uv", corner.ravel())


class _RoundUV:
    """Cylindrical UVs in metres times ``scale``: u = arc length, v = height."""

    def __init__(self, radius: float, scale: float) -> None:
        self.scale = scale
        self.period = 2 * math.pi * radius * scale

    def __call__(self, co: np.ndarray) -> np.ndarray:
        angle = np.arctan2(co[:, 1], co[:, 0]) % (2 * math.pi)
        return np.stack([angle * self.period / (2 * math.pi), co[:, 2] * self.scale], 1)


def _link(collection: bpy.types.Collection, name: str, mesh: bpy.types.Mesh) -> bpy.types.Object:
    ob = bpy.data.objects.new(name, mesh)
    collection.objects.link(ob)
    return ob


def _face_mesh(mesh: bpy.types.Mesh, length: float, radius: float) -> None:
    """Adds eyes, a nose and a mouth (material 1, dark) on the head capsule's local +Y."""
    r = radius
    centre = 0.45 * length
    features = [  # (x, z offset from the head centre, half sizes x, y, z)
        (-0.35 * r, 0.15 * r, 0.1 * r, 0.08 * r, 0.07 * r),
        (0.35 * r, 0.15 * r, 0.1 * r, 0.08 * r, 0.07 * r),
        (0.0, -0.15 * r, 0.06 * r, 0.12 * r, 0.12 * r),
        (0.0, -0.5 * r, 0.25 * r, 0.08 * r, 0.05 * r),
    ]
    verts = [tuple(v.co) for v in mesh.vertices]
    faces = [tuple(p.vertices) for p in mesh.polygons]
    mats = [0] * len(faces)
    for x, z, hx, hy, hz in features:
        y = math.sqrt(max(r * r - x * x - z * z, 0.0)) * 0.95
        base = len(verts)
        for dx in (-hx, hx):
            for dy in (-hy, hy):
                for dz in (-hz, hz):
                    verts.append((x + dx, y + dy, centre + z + dz))
        for quad in ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4),
                     (1, 5, 7, 3)):  # fmt: skip
            faces.append(tuple(base + q for q in quad))
            mats.append(1)
    mesh.clear_geometry()
    mesh.from_pydata(verts, [], faces)
    mesh.polygons.foreach_set("material_index", mats)
    mesh.update()


def _hair(mesh: bpy.types.Mesh, length: float, radius: float) -> None:
    """Material 2 (hair) on the top and back of the head capsule."""
    idx = []
    for p in mesh.polygons:
        c = p.center
        top = c.z > 0.45 * length + 0.45 * radius
        back = c.z > 0.45 * length - 0.4 * radius and c.y < -0.3 * radius
        idx.append(2 if top or back else p.material_index)
    mesh.polygons.foreach_set("material_index", idx)


def _head_matrices(perf: Performance, m: np.ndarray, s: int) -> None:
    """Turns segment ``s``'s capsule about its axis so its local +Y faces the body's front."""
    if not (perf.left and perf.right):
        return
    pos = perf.positions
    lat = pos[:, perf.left].mean(1) - pos[:, perf.right].mean(1)
    fwd = np.cross(lat, [0.0, 0.0, 1.0])
    z = m[:, s, :3, 2] / np.linalg.norm(m[:, s, :3, 2], axis=1, keepdims=True)
    y = fwd - (fwd * z).sum(1, keepdims=True) * z
    y /= np.maximum(np.linalg.norm(y, axis=1, keepdims=True), 1e-9)
    x = np.cross(y, z)
    m[:, s, :3, 0] = x
    m[:, s, :3, 1] = y


def build_dressed_mannequin(
    perf: Performance, look: Look, collection: bpy.types.Collection, prefix: str = "AugMG"
) -> tuple[list[bpy.types.Object], np.ndarray]:
    """Capsules coloured by the look (top, trousers, skin, shoes, a head with or without a
    face and hair) and their per-frame world matrices (F, S, 4, 4)."""
    matrices, rest = segment_matrices(perf)
    parts = part_of_segments(perf, look)
    scale = look.pattern_scale
    mats = {
        "top": _material(f"{prefix}_top", look.top, cloth_pixels(look, look.top)),
        "trousers": _material(f"{prefix}_trousers", look.trousers),
        "skin": _material(f"{prefix}_skin", look.skin),
        "shoes": _material(f"{prefix}_shoes", look.shoes),
        "dark": _material(f"{prefix}_face", (0.05, 0.04, 0.04)),
        "hair": _material(f"{prefix}_hair", look.hair or look.skin),
    }
    objects = []
    for i, (seg, length, part) in enumerate(zip(perf.segments, rest, parts, strict=True)):
        name = f"{prefix}_{perf.point_names[seg.a]}_{perf.point_names[seg.b]}_{i}"
        mesh = capsule_mesh(name, float(length), seg.radius)
        if part == "head":
            for key in ("skin", "dark", "hair"):
                mesh.materials.append(mats[key])
            if look.face:
                _face_mesh(mesh, float(length), seg.radius)
            if look.hair is not None:
                _hair(mesh, float(length), seg.radius)
            _head_matrices(perf, matrices, i)
        else:
            mesh.materials.append(mats[part])
        _set_uv(mesh, _RoundUV(seg.radius, scale))
        objects.append(_link(collection, name, mesh))
    return objects, matrices


def _box_mesh(name: str, sx: float, sy: float, sz: float) -> bpy.types.Mesh:
    verts = [(x * sx / 2, y * sy / 2, z * sz) for x in (-1, 1) for y in (-1, 1) for z in (0, 1)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    return mesh


def _cylinder_mesh(name: str, radius: float, height: float, around: int = 24) -> bpy.types.Mesh:
    angles = [2 * math.pi * i / around for i in range(around)]
    verts = [(radius * math.cos(a), radius * math.sin(a), z) for z in (0.0, height) for a in angles]
    faces = [(i, (i + 1) % around, around + (i + 1) % around, around + i) for i in range(around)]
    faces += [tuple(range(around - 1, -1, -1)), tuple(range(around, 2 * around))]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    return mesh


def _matrix(location: np.ndarray) -> np.ndarray:
    m = np.repeat(np.eye(4)[None], len(location), 0)
    m[:, :3, 3] = location
    return m


#: Something that may stand between a camera and the performer: its objects, where it stands
#: on the floor (x, y) and how far off the line of sight (degrees) it is still hidden.
Blocker = tuple[list[bpy.types.Object], np.ndarray, float]


def build_stage(
    stage: Stage, perf: Performance, collection: bpy.types.Collection, prefix: str = "AugMG"
) -> tuple[list[Blocker], list[tuple[list[bpy.types.Object], np.ndarray]]]:
    """The stage's objects around ``perf``: floor, backdrop, clutter and the extra mover.
    Returns the blockers (clutter and the mover; see :func:`hide_in_front`) and the movers
    as (objects, matrices (F, N, 4, 4)) pairs."""
    pts = perf.positions.reshape(-1, 3)
    lo, hi = pts.min(0), pts.max(0)
    centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0])
    area = float(np.hypot(hi[0] - lo[0], hi[1] - lo[1]) / 2) + 0.5
    floor_z = float(perf.positions[..., 2].min()) - min(s.radius for s in perf.segments)

    # The texture covers the middle; a ring of its mean colour goes on to the backdrop (a
    # tiled floor to the horizon only aliases at this size).
    pixels = floor_pixels(stage)
    inner, outer = max(TEXTURED_FLOOR_M, area + 8.0), BACKDROP_M
    floor = bpy.data.meshes.new(f"{prefix}_floor")
    floor.from_pydata([(-inner, -inner, 0), (inner, -inner, 0), (inner, inner, 0),
                       (-inner, inner, 0)], [], [(0, 1, 2, 3)])  # fmt: skip
    tile = 4 * stage.floor_tile_m if stage.floor == "noise" else 2 * stage.floor_tile_m
    _set_uv(floor, _Planar(tile))
    floor.materials.append(_material(f"{prefix}_floor", stage.floor_colours[0], pixels))
    ring = bpy.data.meshes.new(f"{prefix}_floor_ring")
    corners = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
    verts = [(x * inner, y * inner, 0.0) for x, y in corners]
    verts += [(x * outer, y * outer, 0.0) for x, y in corners]
    ring.from_pydata(verts, [], [(k, (k + 1) % 4, 4 + (k + 1) % 4, 4 + k) for k in range(4)])
    mean = stage.floor_colours[0] if pixels is None else tuple(pixels.mean(axis=(0, 1)))
    ring.materials.append(_material(f"{prefix}_floor_ring", mean))
    for mesh in (floor, ring):
        ob = _link(collection, mesh.name, mesh)
        ob.location = (centre[0], centre[1], floor_z)

    if stage.background == "gradient":
        wall = _cylinder_mesh(f"{prefix}_wall", BACKDROP_M * 0.95, BACKDROP_HEIGHT_M, 48)
        wall.polygons.foreach_set("use_smooth", [True] * len(wall.polygons))
        _set_uv(wall, _WallUV(BACKDROP_HEIGHT_M))
        wall.materials.append(
            _material(f"{prefix}_wall", stage.wall_colours[0], gradient_pixels(stage))
        )
        ob = _link(collection, f"{prefix}_wall", wall)
        ob.location = (centre[0], centre[1], floor_z)

    blockers: list[Blocker] = []
    for k, item in enumerate(stage.clutter):
        sx, sy, sz = item["size_m"]
        name = f"{prefix}_clutter_{k}"
        if item["shape"] == "box":
            mesh = _box_mesh(name, sx, sy, sz)
        else:
            mesh = _cylinder_mesh(name, sx / 2, sz)
        mesh.materials.append(_material(name, item["colour"]))
        ob = _link(collection, name, mesh)
        a = math.radians(item["angle_deg"])
        d = area + item["distance_m"]
        ob.location = (centre[0] + d * math.cos(a), centre[1] + d * math.sin(a), floor_z)
        ob.rotation_euler = (0.0, 0.0, a)
        blockers.append(([ob], np.array(ob.location[:2]), 40.0))

    movers: list[tuple[list[bpy.types.Object], np.ndarray]] = []
    extra = stage.extra
    if extra is not None:
        frames = perf.frame_count
        h = math.radians(extra["heading_deg"])
        direction = np.array([math.cos(h), math.sin(h), 0.0])
        side = np.array([-direction[1], direction[0], 0.0]) * (area + abs(extra["offset_m"]))
        side *= math.copysign(1.0, extra["offset_m"])
        t = np.arange(frames) / perf.fps - extra["delay_s"]
        mat = _material(f"{prefix}_extra", extra["colour"])
        if extra["kind"] == "ball":
            r = extra["radius_m"]
            mesh = capsule_mesh(f"{prefix}_ball", 1e-4, r, cap_rings=4)
            mesh.materials.append(mat)
            ob = _link(collection, f"{prefix}_ball", mesh)
            travel = (t - t.mean())[:, None] * extra["speed_mps"] * direction
            loc = centre + side + travel + [0.0, 0.0, floor_z + r]  # the ball glides
            movers.append(([ob], _matrix(loc)[:, None]))
            blockers.append(([ob], loc[:, :2].mean(0), 90.0))
        else:
            shift = centre + side - np.array([*perf.positions[0, 0, :2], 0.0])
            idx = np.clip(np.arange(frames) - int(round(extra["delay_s"] * perf.fps)), 0, None)
            other = dataclasses.replace(perf, positions=perf.positions[idx] + shift)
            matrices, rest = segment_matrices(other)
            objs = []
            for i, (seg, length) in enumerate(zip(other.segments, rest, strict=True)):
                mesh = capsule_mesh(f"{prefix}_other_{i}", float(length), seg.radius)
                mesh.materials.append(mat)
                objs.append(_link(collection, f"{prefix}_other_{i}", mesh))
            movers.append((objs, matrices))
            blockers.append((objs, other.positions[:, 0, :2].mean(0), 90.0))
    return blockers, movers


class _Planar:
    """Floor UVs: x and y in units of ``tile`` metres."""

    period = math.inf

    def __init__(self, tile: float) -> None:
        self.tile = tile

    def __call__(self, co: np.ndarray) -> np.ndarray:
        return co[:, :2] / self.tile


class _WallUV:
    """Backdrop UVs: v = height share (u constant: the gradient is vertical)."""

    period = math.inf

    def __init__(self, height: float) -> None:
        self.height = height

    def __call__(self, co: np.ndarray) -> np.ndarray:
        return np.stack([np.full(len(co), 0.5), co[:, 2] / self.height], 1)


def hide_in_front(blockers: list[Blocker], centre: np.ndarray, camera: np.ndarray) -> None:
    """Hides, for the next render, the blockers on the camera's side of ``centre`` (seen
    from above, within their angle of the line of sight); shows the rest."""
    view = camera[:2] - centre[:2]
    for objects, where, spread_deg in blockers:
        d = where - centre[:2]
        cos = float(view @ d) / max(float(np.linalg.norm(view) * np.linalg.norm(d)), 1e-9)
        for ob in objects:
            ob.hide_render = cos > math.cos(math.radians(spread_deg))


def configure_shading(scene: bpy.types.Scene, stage: Stage | None) -> None:
    """Workbench colours from materials and textures; with a stage its world colour, light
    direction, cast shadows and exposure."""
    shading = scene.display.shading
    shading.color_type = "TEXTURE"
    if stage is None:
        return
    scene.world.color = stage.world
    shading.show_shadows = stage.shadows
    shading.shadow_intensity = stage.shadow_intensity
    scene.display.light_direction = stage.light_direction
    scene.view_settings.exposure = stage.exposure
