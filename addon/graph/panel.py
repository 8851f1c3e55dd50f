"""The "Motion Graph" section of the 3D viewport's AugMG sidebar tab: clips, build, the
graph's counts and histogram, and walks onto the active armature."""

import bpy

from ..common.options import WRITE_OPTIONS, copy_options
from ..common.store import graphs
from ..common.ui import (
    GridUIList,
    draw_columns,
    draw_job,
    draw_list,
    draw_save_load,
    draw_status,
    draw_target_hint,
    sidebar_panel,
    split_properties,
)
from .jobs import clip_name, job_for
from .ops import (
    AUGMG_OT_graph_build,
    AUGMG_OT_graph_build_cancel,
    AUGMG_OT_graph_clip_add_action,
    AUGMG_OT_graph_clip_add_files,
    AUGMG_OT_graph_clip_remove,
    AUGMG_OT_graph_load,
    AUGMG_OT_graph_pair_add,
    AUGMG_OT_graph_pair_remove,
    AUGMG_OT_graph_save,
    AUGMG_OT_graph_save_histogram,
    AUGMG_OT_graph_save_picture,
    AUGMG_OT_graph_walk,
)
from .props import WALK_OPTIONS, WALK_SETTINGS


class AUGMG_UL_graph_clips(GridUIList, bpy.types.UIList):
    """Motion graph clips: source, label and loop cycles."""

    @staticmethod
    def item_icon(item):
        return "ACTION" if item.kind == "ACTION" else "FILE"

    @staticmethod
    def draw_row(context, layout, item, icon, index):
        split = layout.split(factor=0.5)
        split.label(text=clip_name(item) or "(choose a source)", icon=icon)
        row = split.row(align=True)
        if item.kind == "ACTION" and item.label_source != "LABEL":
            row.label(text="", icon="MARKER_HLT")
        row.prop(item, "label", text="", emboss=False)
        if item.loop_cycles > 1:
            row.label(text=f"x{item.loop_cycles}")


class AUGMG_UL_graph_pairs(bpy.types.UIList):
    """Per label pair thresholds."""

    bl_idname = "AUGMG_UL_graph_pairs"

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.prop(item, "source", text="", emboss=False)
        row.label(text="", icon="FORWARD")
        row.prop(item, "target", text="", emboss=False)
        row.prop(item, "threshold", text="", emboss=False)


def draw_motion_graph(layout, context):
    """Clips and settings of the motion graph, and the Build button."""
    s = context.scene.augmg_graph

    adders = (
        (AUGMG_OT_graph_clip_add_action, "ACTION"),
        (AUGMG_OT_graph_clip_add_files, "FILEBROWSER"),
    )
    remover = AUGMG_OT_graph_clip_remove
    draw_list(layout, AUGMG_UL_graph_clips, s, "clips", "clip_index", 4, adders, remover)

    split_properties(layout)
    if 0 <= s.clip_index < len(s.clips):
        item = s.clips[s.clip_index]
        box = layout.box()
        box.prop(item, "kind")
        if item.kind == "ACTION":
            box.prop(item, "action")
            box.prop(item, "armature")
            box.prop(item, "label_source")
        else:
            box.prop(item, "filepath")
        box.prop(item, "label")
        box.prop(item, "loop_cycles")

    col = layout.column()
    col.prop(s, "window")
    col.prop(s, "fps")
    col.prop(s, "threshold")
    col.prop(s, "candidates")
    col.prop(s, "per_window")
    col.prop(s, "graph_path")

    job = job_for(context.scene)
    draw_job(layout, job, AUGMG_OT_graph_build_cancel, AUGMG_OT_graph_build, "Build Graph", "GRAPH")
    draw_status(layout, s)


AUGMG_PT_motion_graph = sidebar_panel("AUGMG_PT_motion_graph", "Motion Graph", draw_motion_graph)


def draw_motion_graph_pairs(layout, context):
    """Thresholds for transitions between particular labels."""
    s = context.scene.augmg_graph
    adders = ((AUGMG_OT_graph_pair_add, "ADD"),)
    remover = AUGMG_OT_graph_pair_remove
    draw_list(layout, AUGMG_UL_graph_pairs, s, "pairs", "pair_index", 2, adders, remover)


AUGMG_PT_motion_graph_pairs = sidebar_panel(
    "AUGMG_PT_motion_graph_pairs",
    "Label Pair Thresholds",
    draw_motion_graph_pairs,
    parent="AUGMG_PT_motion_graph",
    options={"DEFAULT_CLOSED"},
)


def draw_motion_graph_result(layout, context):
    """Counts, labels and distance histogram of the scene's graph; save and load it."""
    scene = context.scene
    s = scene.augmg_graph
    graph = graphs.in_memory(scene)
    if s.graph_key or graph is not None:
        col = layout.column(align=True)
        col.label(text=f"Nodes {s.nodes}, edges {s.edges}, transitions {s.transitions}")
        if s.augmented_count:
            col.label(text=f"Augmented transitions: {s.augmented_count} (Augment section)")
        col.label(text=f"Strongly connected components: {s.components}")
        col.label(
            text=(
                f"Before pruning: {s.nodes_before} nodes, {s.edges_before} edges, "
                f"{s.components_before} SCCs"
            )
        )
        col.label(
            text=(
                f"Threshold distance: {s.threshold_value:.4g} (joints {s.threshold_height:.2g}% "
                "of the height apart)"
            )
        )
        col.label(text=f"Labels: {s.labels or '(none)'}")
        if s.labels_dropped:
            row = col.row()
            row.alert = True
            row.label(text=f"Dropped: {s.labels_dropped}", icon="ERROR")
        if graph is None:
            layout.label(
                text="Not in memory: loaded from the graph file when needed"
                if graphs.available(scene)
                else "Not in memory and no graph file: build again",
                icon="INFO",
            )
    else:
        layout.label(text="No graph yet", icon="INFO")
    if s.histogram is not None:
        box = layout.box()
        box.template_icon(icon_value=layout.icon(s.histogram), scale=10.0)
        box.label(text="Distances, log scale: grey all, orange minima, red threshold")
    row = layout.row(align=True)
    row.operator(AUGMG_OT_graph_save_histogram.bl_idname, text="Save Histogram", icon="IMAGE_DATA")
    row.operator(AUGMG_OT_graph_save_picture.bl_idname, text="Save Picture", icon="NODETREE")
    draw_save_load(layout, AUGMG_OT_graph_save.bl_idname, AUGMG_OT_graph_load.bl_idname, "Graph")


AUGMG_PT_motion_graph_result = sidebar_panel(
    "AUGMG_PT_motion_graph_result",
    "Graph",
    draw_motion_graph_result,
    parent="AUGMG_PT_motion_graph",
)


def draw_motion_graph_walk(layout, context):
    """Generate a walk through the graph onto the active armature."""
    split_properties(layout)
    s = context.scene.augmg_graph
    draw_columns(layout, s, WALK_OPTIONS, WRITE_OPTIONS)
    draw_target_hint(layout, context)
    op = layout.operator(AUGMG_OT_graph_walk.bl_idname, text="Generate Walk", icon="PLAY")
    copy_options(op, s, WALK_SETTINGS)


AUGMG_PT_motion_graph_walk = sidebar_panel(
    "AUGMG_PT_motion_graph_walk", "Walk", draw_motion_graph_walk, parent="AUGMG_PT_motion_graph"
)


classes = (
    AUGMG_UL_graph_clips,
    AUGMG_UL_graph_pairs,
    AUGMG_PT_motion_graph,
    AUGMG_PT_motion_graph_pairs,
    AUGMG_PT_motion_graph_result,
    AUGMG_PT_motion_graph_walk,
)
