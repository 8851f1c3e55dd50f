"""What the example scripts share: calling the add-on's operators from a script, the
DeepMimic clip files, importing an armature and building the motion graph."""

from __future__ import annotations

from pathlib import Path

import bpy


def run(op, **kwargs) -> None:
    """Call an operator; exit with its message when it fails."""
    try:
        result = op(**kwargs)
    except RuntimeError as err:
        raise SystemExit(f"{op.idname_py()} failed: {err}") from None
    if result != {"FINISHED"}:
        raise SystemExit(f"{op.idname_py()} returned {result}")


def deepmimic_files(folder: Path, labels) -> dict[str, Path]:
    """The DeepMimic motion file of each of ``labels`` in ``folder``
    (``humanoid3d_<label>.txt``); exits naming the missing ones."""
    files = {label: folder / f"humanoid3d_{label}.txt" for label in labels}
    missing = [str(p) for p in files.values() if not p.is_file()]
    if missing:
        raise SystemExit(f"missing clips: {', '.join(missing)}")
    return files


def import_bvh(motion, name: str, folder: Path) -> bpy.types.Object:
    """``motion`` (an ``augmg.Motion``) as a new armature named ``name`` with its Action, by
    the add-on's importer (the BVH file goes in ``folder``)."""
    path = folder / f"{name}.bvh"
    motion.to_bvh(path)
    run(bpy.ops.augmg.import_mocap, filepath=str(path))
    arm = bpy.context.view_layer.objects.active
    arm.name = name
    return arm


def add_file_clips(settings, files: dict[str, Path], cycles: dict[str, int]) -> None:
    """Add the file of each label of ``cycles`` (in ``files``) to the motion graph's clips
    (``settings``: ``scene.augmg_graph``), labelled and played ``cycles[label]`` times."""
    for label, loops in cycles.items():
        run(bpy.ops.augmg.graph_clip_add_files, filepath=str(files[label]), loop_cycles=loops)
        settings.clips[-1].label = label


def build_graph(settings, path: Path) -> str:
    """Build the motion graph of ``settings`` (saved to ``path``); its counts and labels."""
    settings.graph_path = str(path)
    run(bpy.ops.augmg.graph_build)
    return (
        f"{settings.nodes} nodes, {settings.edges} edges, {settings.transitions} transitions; "
        f"labels {settings.labels}"
        + (f"; dropped {settings.labels_dropped}" if settings.labels_dropped else "")
    )
