"""The scene's frame rate and frame range, and the limits Blender puts on them."""

import bpy

#: BVH frame times are rounded decimals (0.016667 s is 59.9988 fps): frame rates closer than
#: this relative tolerance count as equal, so no resampling happens for them.
FPS_REL_TOL = 1e-4


def scene_fps(scene):
    """The scene's frame rate in frames per second."""
    return scene.render.fps / scene.render.fps_base


def same_fps(a, b):
    """True when two frame rates agree within :data:`FPS_REL_TOL`."""
    return abs(a - b) <= FPS_REL_TOL * max(abs(a), abs(b))


def _hard_range(struct, name):
    prop = struct.bl_rna.properties[name]
    return prop.hard_min, prop.hard_max


def _fps_parts(fps):
    whole = max(1, int(round(fps)))
    return whole, 1.0 if same_fps(whole, fps) else whole / fps


def check_scene_fps(fps, what="the motion"):
    """Raise ``ValueError`` unless a scene can run at ``fps`` (Blender's limits on the
    rate and its base, read from the running Blender)."""
    lo, hi = _hard_range(bpy.types.RenderSettings, "fps")
    base_lo, base_hi = _hard_range(bpy.types.RenderSettings, "fps_base")
    if fps == fps and fps > 0:  # not NaN
        whole, base = _fps_parts(fps)
        if lo <= whole <= hi and base_lo <= base <= base_hi:
            return
    raise ValueError(
        f"{what} runs at {fps:g} fps; a Blender scene runs at {lo / base_hi:g} to {hi:g} fps"
    )


def set_scene_fps(scene, fps):
    """Set the scene's frame rate; near-integer rates (59.9988) become exact (60, base 1).
    Call :func:`check_scene_fps` first: a rate out of Blender's range raises here."""
    check_scene_fps(fps)
    scene.render.fps, scene.render.fps_base = _fps_parts(fps)


def check_frames(first, count, what="the motion"):
    """Raise ``ValueError`` unless frames ``first`` .. ``first + count - 1`` are scene frames
    (Blender's frame range, read from the running Blender)."""
    lo, hi = _hard_range(bpy.types.Scene, "frame_current")
    last = first + max(int(count), 1) - 1
    if not (lo <= first and last <= hi):
        raise ValueError(
            f"{what} would take frames {first} to {last}; Blender's frames run from {lo} to {hi}"
        )


def extend_frame_end(scene, last):
    """Move the scene's end frame out to ``last`` (never in)."""
    if scene.frame_end < last:
        scene.frame_end = last
