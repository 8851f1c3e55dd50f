"""The "Style" section of the 3D viewport's AugMG sidebar tab: learn a behaviour model from the
timeline's action markers, show its transition matrix, save/load it, and generate behaviour
in that style through the motion graph onto the active armature."""

from ..common.markers import marked_segments
from ..common.options import WRITE_OPTIONS, copy_options
from ..common.store import graphs
from ..common.ui import (
    draw_columns,
    draw_progress,
    draw_save_load,
    draw_status,
    draw_target_hint,
    sidebar_panel,
    split_properties,
)
from . import props
from .jobs import job_for
from .ops import (
    AUGMG_OT_style_cancel,
    AUGMG_OT_style_generate,
    AUGMG_OT_style_learn,
    AUGMG_OT_style_load,
    AUGMG_OT_style_save,
)
from .props import GENERATE_SETTINGS

#: Up to this many actions the transition matrix is drawn as a grid, else as one line per row.
MAX_GRID = 7
#: Characters of an action name in the grid's headers.
SHORT = 5


def _short(name):
    return name if len(name) <= SHORT else name[: SHORT - 1] + "."


def _p(value):
    """A probability in 4 characters: '·' for 0, '1' for 1, else '.25'."""
    if value <= 0.0:
        return "·"
    if value >= 0.995:
        return "1"
    return f"{value:.2f}".removeprefix("0")


def timeline_summary(scene, source):
    """One line on what Learn would read from the timeline (or why it cannot)."""
    try:
        segs = marked_segments(scene, source)
    except ValueError as err:
        return str(err), False
    actions = sorted({a for a, _, _ in segs})
    frames = sum(e - s for _, s, e in segs)
    return f"{len(segs)} segments, {frames} frames: {', '.join(actions)}", True


def draw_job_or_button(layout, scene, what, idname, text, icon):
    """The running job's progress and a Cancel button when it is ``what``, else the button."""
    job = job_for(scene)
    if job is not None and job.what == what:
        draw_progress(
            layout, job, AUGMG_OT_style_cancel.bl_idname, text=f"{what} {job.elapsed:.1f} s"
        )
        return None
    return layout.operator(idname, text=text, icon=icon)


def draw_matrix(layout, labels, matrix, mean_seconds):
    """The transition matrix (rows: from, columns: to) and each action's mean duration."""
    col = layout.column(align=True)
    if len(labels) <= MAX_GRID:
        row = col.row(align=True)
        row.label(text="from \\ to")
        for name in labels:
            row.label(text=_short(name))
        row.label(text="mean")
        for i, name in enumerate(labels):
            row = col.row(align=True)
            row.label(text=_short(name))
            for j in range(len(labels)):
                row.label(text=_p(float(matrix[i][j])))
            row.label(text=f"{mean_seconds[name]:.2f}s")
        return
    for i, name in enumerate(labels):
        order = sorted(range(len(labels)), key=lambda j: -float(matrix[i][j]))
        top = ", ".join(f"{labels[j]} {_p(float(matrix[i][j]))}" for j in order[:3] if matrix[i][j])
        col.label(text=f"{name} ({mean_seconds[name]:.2f}s) -> {top}")


def draw_style(layout, context):
    """Learn the style from the timeline's action markers."""
    scene = context.scene
    s = scene.augmg_style
    split_properties(layout)
    col = layout.column()
    col.prop(s, "marker_source")
    col.prop(s, "confusion_path")
    col.prop(s, "min_seconds")
    col.prop(s, "max_seconds")
    text, ok = timeline_summary(scene, s.marker_source)
    row = layout.row()
    row.alert = not ok
    row.label(text=text, icon="MARKER_HLT" if ok else "ERROR")
    draw_job_or_button(
        layout,
        scene,
        "Style learning",
        AUGMG_OT_style_learn.bl_idname,
        "Learn Style",
        "SEQUENCE",
    )
    draw_status(layout, s)


AUGMG_PT_style = sidebar_panel("AUGMG_PT_style", "Style", draw_style)


def draw_style_model(layout, context):
    """The learned style: actions, transition matrix, durations; save and load it."""
    s = context.scene.augmg_style
    try:
        model = props.model_of(s)
    except Exception as err:
        row = layout.row()
        row.alert = True
        row.label(text=f"Unreadable model: {err}", icon="ERROR")
        model = None
    if model is not None:
        kind = "labels as truth" if model.plain else f"confusion, {model.iterations} EM iter."
        layout.label(text=f"{len(model.labels)} actions at {model.fps:g} fps, {kind}")
        draw_matrix(layout.box(), model.labels, model.transition_matrix(), model.mean_durations())
        starts = model.start_probabilities()
        layout.label(
            text="Starts: "
            + ", ".join(
                f"{x} {_p(float(p))}" for x, p in zip(model.labels, starts, strict=True) if p > 0
            )
        )
    elif not s.model_json:
        layout.label(text="No style yet: learn or load one", icon="INFO")
    draw_save_load(layout, AUGMG_OT_style_save.bl_idname, AUGMG_OT_style_load.bl_idname, "Style")


AUGMG_PT_style_model = sidebar_panel(
    "AUGMG_PT_style_model", "Behaviour Model", draw_style_model, parent="AUGMG_PT_style"
)


def draw_style_generate(layout, context):
    """Generate behaviour in the style through the motion graph onto the active armature."""
    split_properties(layout)
    scene = context.scene
    s = scene.augmg_style
    draw_columns(layout, s, ("seconds", "start", "seed"), WRITE_OPTIONS)
    draw_target_hint(layout, context)
    if not graphs.available(scene):
        layout.label(text="Build a motion graph (Motion Graph section)", icon="INFO")
    op = draw_job_or_button(
        layout,
        scene,
        "Style generation",
        AUGMG_OT_style_generate.bl_idname,
        "Generate",
        "PLAY",
    )
    if op is not None:
        copy_options(op, s, GENERATE_SETTINGS)
        op.start = props.start_action(s)


AUGMG_PT_style_generate = sidebar_panel(
    "AUGMG_PT_style_generate", "Generate", draw_style_generate, parent="AUGMG_PT_style"
)


classes = (AUGMG_PT_style, AUGMG_PT_style_model, AUGMG_PT_style_generate)
