"""The "Augment" section of the 3D viewport's AugMG sidebar tab: find augmented transitions
through the pose of a transition frame, preview, accept and discard them."""

import bpy

from ..common.clips import active_item
from ..common.store import graphs
from ..common.ui import (
    GridUIList,
    draw_job,
    draw_status,
    draw_target_hint,
    sidebar_panel,
    split_properties,
)
from . import jobs
from .ops import (
    AUGMG_OT_augment_accept,
    AUGMG_OT_augment_cancel,
    AUGMG_OT_augment_discard,
    AUGMG_OT_augment_find,
    AUGMG_OT_augment_preview,
    AUGMG_OT_augment_remove,
)


class AUGMG_UL_augment_candidates(GridUIList, bpy.types.UIList):
    """Candidates: reference clip and frame, total and enter/leave costs, Accept / Discard."""

    icon = "POSE_HLT"

    @staticmethod
    def draw_row(context, layout, item, icon, index):
        split = layout.split(factor=0.45)
        split.label(
            text=f"{item.result + 1}. {item.reference_clip}:{item.reference_frame}", icon=icon
        )
        row = split.row(align=True)
        row.label(text=f"{item.total:.3g}")
        row.label(text=f"{item.enter:.2g} / {item.leave:.2g}")
        scene = context.scene
        graph = graphs.in_memory(scene)
        result = jobs.scene_set(scene)
        done = None
        if graph is not None and result is not None and result.graph is graph:
            if 0 <= item.result < len(result.candidates):
                done = jobs.accepted_id(graph, result.candidates[item.result])
        if done is not None:
            row.label(text=f"#{done}", icon="CHECKMARK")
        else:
            op = row.operator(AUGMG_OT_augment_accept.bl_idname, text="", icon="CHECKMARK")
            op.index = index
        op = row.operator(AUGMG_OT_augment_remove.bl_idname, text="", icon="X")
        op.index = index


def draw_source(layout, context):
    """Where the transition pose comes from, and which frame that is."""
    scene = context.scene
    s = scene.augmg_augment
    layout.prop(s, "source")
    if s.source == "FILE":
        layout.prop(s, "keypoints_path")
        layout.prop(s, "keypoints_index")
        return
    item = active_item(scene)
    clip = item.clip if item is not None else None
    if clip is None:
        layout.label(text="Select a clip in the Reference Video section", icon="INFO")
    else:
        layout.label(text=f"Clip: {clip.name}", icon="FILE_MOVIE")
    layout.prop(s, "frame_source")
    if s.frame_source == "MARKER":
        layout.prop(s, "marker")
    if clip is None:
        return
    try:
        pose = jobs.read_pose_input(scene, s)
    except Exception as err:
        row = layout.row()
        row.alert = True
        row.label(text=str(err), icon="ERROR")
    else:
        layout.label(text=f"Footage frame {pose.index}: {pose.where}", icon="INFO")


def draw_augment(layout, context):
    """The transition frame, the labels and search options, and Find Candidates."""
    scene = context.scene
    s = scene.augmg_augment
    split_properties(layout)
    draw_source(layout.column(), context)

    col = layout.column()
    col.prop(s, "from_label")
    col.prop(s, "to_label")
    labels = scene.augmg_graph.labels
    if graphs.available(scene):
        col.label(text=f"Graph labels: {labels or '(load the graph to list them)'}")
    else:
        col.label(text="Build or load a motion graph first", icon="INFO")
    col = layout.column()
    col.prop(s, "viewpoint")
    col.prop(s, "candidates")
    col.prop(s, "max_offset")
    col.prop(s, "responsiveness")
    col.prop(s, "match_weight")

    job = jobs.job_for(scene)
    draw_job(
        layout, job, AUGMG_OT_augment_cancel, AUGMG_OT_augment_find, "Find Candidates", "VIEWZOOM"
    )
    draw_status(layout, s)


AUGMG_PT_augment = sidebar_panel("AUGMG_PT_augment", "Augment", draw_augment)


def draw_augment_candidates(layout, context):
    """The candidates found: the list, the active one's costs, Preview / Accept / Discard."""
    scene = context.scene
    s = scene.augmg_augment
    if not len(s.found):
        layout.label(text="No candidates yet", icon="INFO")
        return
    layout.template_list(
        AUGMG_UL_augment_candidates.bl_idname, "", s, "found", s, "found_index", rows=4
    )
    if not jobs.usable(scene):
        layout.label(text="The graph changed since this search: find again", icon="ERROR")
    if 0 <= s.found_index < len(s.found):
        item = s.found[s.found_index]
        col = layout.column(align=True)
        col.label(
            text=f"{item.result + 1}. Reference: {item.reference_clip} frame {item.reference_frame}"
        )
        col.label(text=f"Total {item.total:.4g}: enter {item.enter:.4g}, leave {item.leave:.4g}")
        col.label(text=f"Responsiveness {item.responsiveness:.4g}, match {item.match_cost:.4g}")
        col.label(text=f"{item.frames} frames, {s.pose_viewpoint} view")
    if s.thumbnails is not None:
        box = layout.box()
        box.template_icon(icon_value=layout.icon(s.thumbnails), scale=8.0)
        box.label(text="Red: the seen pose; green: the reference poses, numbered as listed")
    split_properties(layout)
    col = layout.column()
    col.prop(s, "lead")
    col.prop(s, "frame_start")
    col.prop(s, "use_fps_scale")
    col.prop(s, "retarget")
    draw_target_hint(layout, context)
    row = layout.row(align=True)
    op = row.operator(AUGMG_OT_augment_preview.bl_idname, text="Preview", icon="PLAY")
    op.index = s.found_index
    op = row.operator(AUGMG_OT_augment_accept.bl_idname, text="Accept", icon="CHECKMARK")
    op.index = s.found_index
    op = row.operator(AUGMG_OT_augment_remove.bl_idname, text="Discard", icon="X")
    op.index = s.found_index


AUGMG_PT_augment_candidates = sidebar_panel(
    "AUGMG_PT_augment_candidates", "Candidates", draw_augment_candidates, parent="AUGMG_PT_augment"
)


def draw_augment_accepted(layout, context):
    """The motion graph's augmented transitions, each with Discard."""
    graph = graphs.in_memory(context.scene)
    if graph is None:
        layout.label(text="No motion graph in memory", icon="INFO")
        return
    accepted = graph.augmented()
    if not accepted:
        layout.label(text="None yet: accept a candidate", icon="INFO")
        return
    names = graph.clip_names
    col = layout.column(align=True)
    for a in accepted:
        clip, frame = a.reference
        name = names[clip] if 0 <= clip < len(names) else str(clip)
        row = col.row(align=True)
        row.label(
            text=f"#{a.id} {a.from_label} -> {a.to_label}: {name}:{frame}, {a.total:.3g}",
            icon="CHECKMARK",
        )
        op = row.operator(AUGMG_OT_augment_preview.bl_idname, text="", icon="PLAY")
        op.accepted = int(a.id)
        op = row.operator(AUGMG_OT_augment_discard.bl_idname, text="", icon="X")
        op.id = int(a.id)
    layout.label(text="Save Graph (Motion Graph section) keeps them in the graph file")


AUGMG_PT_augment_accepted = sidebar_panel(
    "AUGMG_PT_augment_accepted",
    "Augmented Transitions",
    draw_augment_accepted,
    parent="AUGMG_PT_augment",
)


classes = (
    AUGMG_UL_augment_candidates,
    AUGMG_PT_augment,
    AUGMG_PT_augment_candidates,
    AUGMG_PT_augment_accepted,
)
