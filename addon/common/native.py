"""The one place the add-on imports the ``augmg`` library (the bundled wheel inside Blender,
the installed package in tests), imported on first use so registering stays cheap."""

import warnings


def augmg():
    """The ``augmg`` package, with its ``images`` and ``pose`` modules loaded."""
    import augmg
    import augmg.images
    import augmg.pose

    return augmg


def working_fps():
    """Frame rate (frames per second) videos are decoded at for recognition and poses."""
    return float(augmg().WORKING_FPS)


def working_size():
    """(width, height) in pixels videos are decoded at for recognition."""
    width, height = augmg().WORKING_SIZE
    return int(width), int(height)


def load_motion(filepath):
    """``augmg.load_bvh``; raises ``augmg.BvhError`` (a ValueError) on bad files.

    Non-fatal problems stay in ``Motion.warnings`` (the importer reports them) instead of
    going to Python's warning machinery."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return augmg().load_bvh(filepath)
