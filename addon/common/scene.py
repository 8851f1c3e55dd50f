"""The scene's frame rate and frame range."""

#: BVH frame times are rounded decimals (0.016667 s is 59.9988 fps): frame rates closer than
#: this relative tolerance count as equal, so no resampling happens for them.
FPS_REL_TOL = 1e-4


def scene_fps(scene):
    """The scene's frame rate in frames per second."""
    return scene.render.fps / scene.render.fps_base


def same_fps(a, b):
    """True when two frame rates agree within :data:`FPS_REL_TOL`."""
    return abs(a - b) <= FPS_REL_TOL * max(abs(a), abs(b))


def set_scene_fps(scene, fps):
    """Set the scene's frame rate; near-integer rates (59.9988) become exact (60, base 1)."""
    whole = max(1, int(round(fps)))
    scene.render.fps = whole
    scene.render.fps_base = 1.0 if same_fps(whole, fps) else whole / fps


def extend_frame_end(scene, last):
    """Move the scene's end frame out to ``last`` (never in)."""
    if scene.frame_end < last:
        scene.frame_end = last
