"""What every section of the add-on shares: Actions and walk writing, armatures, the retarget
bone map, maths, axes, scene and frame-rate helpers, markers, jobs, the in-memory stores,
shared option groups, images, and the one accessor of the ``augmg`` library (:mod:`.native`)."""

from . import (
    actions,
    armature,
    bone_map,
    clips,
    files,
    graphs,
    handlers,
    images,
    jobs,
    markers,
    maths,
    native,
    options,
    scene,
    space,
    store,
    ui,
)

#: The modules, each after those it imports ("Reload Scripts" reloads them in this order).
MODULES = (
    native,
    scene,
    space,
    maths,
    markers,
    handlers,
    jobs,
    store,
    graphs,
    clips,
    images,
    options,
    ui,
    files,
    armature,
    bone_map,
    actions,
)
