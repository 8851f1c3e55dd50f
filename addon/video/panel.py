"""The "Reference Video" section of the AugMG sidebar tab, in the 3D viewport and in the Movie
Clip Editor: movie clips, action labels as timeline markers, training the action recogniser
and recognising a clip's actions."""

import bpy

from ..common import clips, markers
from ..common.store import recognisers
from ..common.ui import (
    GridUIList,
    draw_list,
    draw_progress,
    draw_save_load,
    draw_status,
    sidebar_panel,
    split_properties,
)
from .jobs import job_for
from .ops import (
    AUGMG_OT_video_cancel,
    AUGMG_OT_video_clear_recognised,
    AUGMG_OT_video_clip_add,
    AUGMG_OT_video_clip_load,
    AUGMG_OT_video_clip_remove,
    AUGMG_OT_video_mark_action,
    AUGMG_OT_video_match_scene,
    AUGMG_OT_video_model_load,
    AUGMG_OT_video_model_save,
    AUGMG_OT_video_recognise,
    AUGMG_OT_video_train,
)


class AUGMG_UL_video_clips(GridUIList, bpy.types.UIList):
    """Reference videos: the movie clip and whether it is trained on."""

    icon = "FILE_MOVIE"

    @staticmethod
    def draw_row(context, layout, item, icon, index):
        row = layout.row(align=True)
        row.label(text=item.clip.name if item.clip else "(choose a clip)", icon=icon)
        row.prop(item, "use_train", text="")


def _clip_timing(context, item):
    clip = item.clip if item is not None else None
    if clip is None or clip.frame_duration < 1 or not clip.fps > 0:
        return None
    scene = context.scene
    return clips.clip_timing(clip, scene, scene.augmg_video.frame_mapping)


def draw_clips(layout, context):
    """The clip list, the active clip's details and the frame mapping."""
    scene = context.scene
    s = scene.augmg_video
    adders = ((AUGMG_OT_video_clip_load, "FILEBROWSER"), (AUGMG_OT_video_clip_add, "ADD"))
    remover = AUGMG_OT_video_clip_remove
    draw_list(layout, AUGMG_UL_video_clips, s, "clips", "clip_index", 3, adders, remover)

    split_properties(layout)
    item = clips.active_item(scene)
    if item is not None:
        box = layout.box()
        box.prop(item, "clip")
        box.prop(item, "use_train")
        timing = _clip_timing(context, item)
        if timing is not None:
            box.label(
                text=(
                    f"{timing.clip_fps:g} fps, {timing.duration} frames: scene frames "
                    f"{timing.first}-{timing.last}"
                ),
                icon="INFO",
            )
        elif item.clip is not None:
            box.label(text="Blender cannot read this clip", icon="ERROR")
    layout.prop(s, "frame_mapping")
    timing = _clip_timing(context, item)
    if timing is not None and abs(timing.clip_fps - timing.scene_fps) > 1e-3:
        col = layout.column(align=True)
        col.label(text=f"Scene {timing.scene_fps:g} fps, clip {timing.clip_fps:g} fps")
        col.operator(AUGMG_OT_video_match_scene.bl_idname, icon="TIME")


def draw_labels(layout, context):
    """Mark Action and the active clip's marked frames."""
    scene = context.scene
    s = scene.augmg_video
    row = layout.row(align=True)
    row.prop(s, "action", text="")
    op = row.operator(AUGMG_OT_video_mark_action.bl_idname, text="Mark Action", icon="MARKER_HLT")
    op.action = s.action
    op = row.operator(AUGMG_OT_video_mark_action.bl_idname, text="Mark End", icon="MARKER")
    op.action = "-"
    col = layout.column(align=True)
    col.label(text=f"Frame {scene.frame_current}: a marker starts an action, the next ends it")
    timing = _clip_timing(context, clips.active_item(scene))
    if timing is not None:
        counts = markers.marked_frames(markers.label_markers(scene), timing)
        if counts:
            text = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
            col.label(text=f"Marked frames: {text}", icon="CHECKMARK")
        else:
            col.label(text="No action markers over this clip yet", icon="INFO")


def draw_recogniser(layout, context):
    """Model file, Train / Recognise (or progress and Cancel), results, Save / Load."""
    scene = context.scene
    s = scene.augmg_video
    split_properties(layout)
    layout.prop(s, "method")
    layout.prop(s, "model_path")
    job = job_for(scene)
    if job is not None:
        draw_progress(layout, job, AUGMG_OT_video_cancel.bl_idname)
    else:
        row = layout.row(align=True)
        row.operator(AUGMG_OT_video_train.bl_idname, text="Train", icon="PLAY")
        row.operator(AUGMG_OT_video_recognise.bl_idname, text="Recognise", icon="VIEWZOOM")
    col = layout.column(align=True)
    draw_status(col, s)
    if s.model_key or recognisers.in_memory(scene) is not None:
        col.label(text=f"Actions: {s.model_labels or '(none)'}")
        col.label(text=f"Method: {s.model_method or 'sift3d'}")
        if recognisers.in_memory(scene) is None:
            col.label(
                text="Not in memory: loaded from the model file when needed"
                if recognisers.available(scene)
                else "Not in memory and no model file: train again",
                icon="INFO",
            )
    elif recognisers.available(scene):
        col.label(text="Model file set: Recognise loads it", icon="INFO")
    else:
        col.label(text="No action recogniser yet", icon="INFO")
    if s.recognised_clip:
        col.label(text=f"{s.recognised_clip}: {s.recognised_segments} segments (augmg: markers)")
        if s.accuracy_frames:
            col.label(
                text=f"Agreement with the markers: {100 * s.accuracy:.1f}% of "
                f"{s.accuracy_frames} frames"
            )
    draw_save_load(
        layout, AUGMG_OT_video_model_save.bl_idname, AUGMG_OT_video_model_load.bl_idname, "Model"
    )
    layout.operator(AUGMG_OT_video_clear_recognised.bl_idname, icon="TRASH")


def _panels(space, prefix):
    """The section's panels for one editor (``space``) under class names ``prefix...``."""
    return (
        sidebar_panel(prefix, "Reference Video", draw_clips, space=space),
        sidebar_panel(f"{prefix}_labels", "Action Labels", draw_labels, prefix, space=space),
        sidebar_panel(
            f"{prefix}_recogniser", "Action Recogniser", draw_recogniser, prefix, space=space
        ),
    )


VIEW3D_PANELS = _panels("VIEW_3D", "AUGMG_PT_reference_video")
CLIP_PANELS = _panels("CLIP_EDITOR", "AUGMG_PT_clip_reference_video")

classes = (AUGMG_UL_video_clips, *VIEW3D_PANELS, *CLIP_PANELS)
