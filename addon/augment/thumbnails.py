"""The Augment section's thumbnails: the seen 2D pose and the candidates' reference poses
seen from the viewpoint, as one RGBA picture (numpy, no bpy data: made in the search job)."""

import numpy as np

from ..common import native

#: The thumbnails: tile size in pixels, tiles per row, candidates drawn, image name.
TILE_W, TILE_H, TILE_COLUMNS, MAX_THUMBNAILS = 80, 100, 6, 11
THUMBNAIL_IMAGE = "AugMG Candidates"
SEEN_COLOR, CANDIDATE_COLOR = (220, 40, 40), (30, 140, 30)


def _fit(points, width, height, margin=5, top=12):
    """``{name: (x, y)}`` scaled and centred into a ``width`` x ``height`` tile (below a line
    of text ``top`` pixels high); points that are not finite are left out."""
    points = {n: p for n, p in points.items() if np.isfinite(p).all()}
    if not points:
        return {}
    xy = np.array(list(points.values()), dtype=np.float64)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    span = np.maximum(hi - lo, 1e-9)
    scale = min((width - 2 * margin) / span[0], (height - top - margin) / span[1])
    centre = np.array([width / 2.0, top + (height - top - margin) / 2.0])
    mid = (lo + hi) / 2.0
    return {n: tuple((np.asarray(p) - mid) * scale + centre) for n, p in points.items()}


def _tile(points, label, color):
    augmg = native.augmg()
    img = np.full((TILE_H, TILE_W, 3), 255, np.uint8)
    fitted = _fit(points, TILE_W, TILE_H)
    if fitted:
        kp = augmg.pose.Keypoints.from_dict(fitted)
        img = augmg.pose.draw_keypoints(img, kp, color=color, radius=2, box_color=None)
    augmg.images.draw_text(img, 3, 3, label, (70, 70, 70))
    return img


def mocap_view(names, points, viewpoint):
    """``{name: (x, y)}``: body joints ``points`` (J, 3; Y up) seen from ``viewpoint`` (front:
    the camera faces the person, left: it sees the person's left side)."""
    augmg = native.augmg()
    ix = {n: i for i, n in enumerate(names)}
    left = (points[ix["left_hip"]] - points[ix["right_hip"]]) + (
        points[ix["left_shoulder"]] - points[ix["right_shoulder"]]
    )
    left[1] = 0.0
    if not np.linalg.norm(left) > 1e-9:
        left = np.array([1.0, 0.0, 0.0])
    left = left / np.linalg.norm(left)
    forward = np.cross(left, np.array([0.0, 1.0, 0.0]))
    direction = {"front": forward, "back": -forward, "left": left, "right": -left}[viewpoint]
    height = max(float(np.ptp(points[:, 1])), 1e-3)
    pelvis = points[ix["pelvis"]]
    eye = pelvis + 4.0 * height * direction + np.array([0.0, 0.1 * height, 0.0])
    camera = augmg.pose.look_at(eye, pelvis, focal=500.0, size=(TILE_W, TILE_H))
    uv = augmg.pose.project(camera, points)
    return {n: tuple(uv[i]) for i, n in enumerate(names)}


def thumbnail_sheet(graph, kp, candidates, viewpoint):
    """Thumbnails as RGBA floats (H, W, 4), top row first: the seen pose (red, "seen"), then
    the reference pose of each of the first candidates (green, numbered as the list), seen
    from ``viewpoint``. Raises ValueError when the graph's skeleton has no body model."""
    augmg = native.augmg()
    tiles = [_tile(kp.body().to_dict(), "seen", SEEN_COLOR)]
    bodies = {}
    for k, c in enumerate(candidates[:MAX_THUMBNAILS]):
        clip, frame = c.reference
        if clip not in bodies:
            bodies[clip] = augmg.pose.body_positions(graph.clip(clip))
        names, positions = bodies[clip]
        view = mocap_view(names, positions[frame], viewpoint)
        tiles.append(_tile(view, str(k + 1), CANDIDATE_COLOR))
    columns = min(len(tiles), TILE_COLUMNS)
    rows = -(-len(tiles) // columns)
    sheet = np.full((rows * TILE_H, columns * TILE_W, 3), 255, np.uint8)
    for k, tile in enumerate(tiles):
        r, c = divmod(k, columns)
        sheet[r * TILE_H : (r + 1) * TILE_H, c * TILE_W : (c + 1) * TILE_W] = tile
        sheet[r * TILE_H : (r + 1) * TILE_H, c * TILE_W] = 200  # a line between tiles
    rgba = np.ones(sheet.shape[:2] + (4,), np.float32)
    rgba[..., :3] = sheet / 255.0
    return rgba
