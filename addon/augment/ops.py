"""Augment operators: find candidate augmented transitions for the pose of an annotated
transition frame (in a background thread with progress and cancel, or synchronously in
background mode and from scripts, see :mod:`.jobs`), accept or discard them, and preview a
candidate next to the plain graph's cheapest transition on the active armature as new Actions.

Accepting changes the scene's motion graph in memory only (no bpy data, so undo does not take
it back: Discard does); Save Graph writes the augmented transitions into the graph file.
"""

import bpy
from bpy.props import IntProperty

from ..common import actions, jobs
from ..common.armature import active_armature
from ..common.graphs import refresh_counts
from ..common.markers import PREFIX
from ..common.store import graphs
from ..common.ui import NEED_ARMATURE, NEED_GRAPH, require
from .jobs import FindJob, accepted_id, graph_busy, listed, prepare_find, usable


def _settings(context):
    return context.scene.augmg_augment


# --------------------------------------------------------------------------------------------
# Operators


class AUGMG_OT_augment_find(jobs.JobOperator, bpy.types.Operator):
    """Find candidate augmented transitions for the pose of the transition frame"""

    bl_idname = "augmg.augment_find"
    bl_label = "Find Candidates"
    bl_description = (
        "Estimate the pose of the transition frame (or read it from the keypoints file) and "
        "find two-part transitions From -> matched frame -> To through the motion graph, "
        "cheapest first (in the background: Esc or Cancel stops it and leaves the scene as it "
        "was)"
    )

    section = FindJob.section
    busy_message = "A candidate search is running"

    @classmethod
    def poll(cls, context):
        return cls.idle(context) and require(cls, (graphs.available(context.scene), NEED_GRAPH))

    def prepare(self, context):
        return prepare_find(context.scene)


AUGMG_OT_augment_cancel = jobs.cancel_operator(
    "augmg.augment_cancel", "Cancel Search", FindJob.section, "the candidate search"
)


class _RowOperator:
    index: IntProperty(
        name="Candidate",
        description="Row of the candidate list (-1: the active row)",
        default=-1,
        options={"SKIP_SAVE"},
    )


class AUGMG_OT_augment_accept(_RowOperator, bpy.types.Operator):
    """Add the candidate to the motion graph as an augmented transition"""

    bl_idname = "augmg.augment_accept"
    bl_label = "Accept Candidate"
    bl_description = (
        "Add the candidate to the scene's motion graph as an augmented transition (walks can "
        "take it). This changes the graph in memory, not the .blend: Undo does not take it "
        "back (Discard in the accepted list does); Save Graph keeps it in the graph file"
    )
    bl_options = {"REGISTER"}

    @classmethod
    def poll(cls, context):
        busy = graph_busy(context)
        return require(cls, (not busy, busy)) and usable(context.scene)

    def execute(self, context):
        busy = graph_busy(context)
        if busy:
            return jobs.fail(self, busy.lower())
        try:
            result, row, candidate = listed(context.scene, self.index)
            graph = result.graph
            old = accepted_id(graph, candidate)
            if old is not None:
                raise ValueError(f"the candidate is already augmented transition #{old}")
            new_id = graph.add_augmented(candidate)
        except Exception as err:
            return jobs.fail(self, err)
        refresh_counts(graph)
        return jobs.done(
            self,
            f"Augmented transition #{new_id}: {candidate.from_label} -> {candidate.to_label} "
            f"through {row.reference_clip} frame {row.reference_frame}",
        )


class AUGMG_OT_augment_remove(_RowOperator, bpy.types.Operator):
    """Remove the candidate from the list (the motion graph does not change)"""

    bl_idname = "augmg.augment_remove"
    bl_label = "Discard Candidate"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return len(_settings(context).found) > 0

    def execute(self, context):
        s = _settings(context)
        index = s.found_index if self.index < 0 else self.index
        if not 0 <= index < len(s.found):
            return jobs.fail(self, "no candidate is selected")
        s.found.remove(index)
        s.found_index = max(0, min(s.found_index, len(s.found) - 1))
        return {"FINISHED"}


class AUGMG_OT_augment_discard(bpy.types.Operator):
    """Remove an augmented transition from the motion graph"""

    bl_idname = "augmg.augment_discard"
    bl_label = "Discard Augmented Transition"
    bl_description = (
        "Remove the augmented transition from the scene's motion graph (the plain graph is as "
        "before it was accepted). This changes the graph in memory, not the .blend: Undo does "
        "not take it back; Save Graph updates the graph file"
    )
    bl_options = {"REGISTER"}

    id: IntProperty(
        name="Id", description="The augmented transition's id", min=0, options={"SKIP_SAVE"}
    )

    @classmethod
    def poll(cls, context):
        busy = graph_busy(context)
        return require(cls, (not busy, busy)) and graphs.in_memory(context.scene) is not None

    def execute(self, context):
        busy = graph_busy(context)
        if busy:
            return jobs.fail(self, busy.lower())
        graph = graphs.in_memory(context.scene)
        if graph is None:
            return jobs.fail(self, "the scene has no motion graph in memory")
        try:
            graph.discard_augmented(int(self.id))
        except Exception as err:
            return jobs.fail(self, err)
        refresh_counts(graph)
        return jobs.done(self, f"Discarded augmented transition #{self.id}")


def write_preview(
    scene, obj, graph, candidate, name, lead, frame_start=1, use_fps_scale=False, retarget=False
):
    """The candidate's clip and the plain graph's cheapest transition between its labels (when
    there is one) onto ``obj`` as new Actions (the candidate's ends up active), with timeline
    markers at their blends; ``retarget``: played on ``obj``'s own bones. Returns
    (candidate's Action, plain Action or None, markers).

    On failure the armature, the Actions and the markers are as before."""
    k = int(graph.window)
    aug_motion, aug_start = graph.candidate_clip(candidate, int(lead))
    plain = graph.cheapest_transition(candidate.from_label, candidate.to_label)
    plain_clip = None if plain is None else graph.transition_clip(int(plain), int(lead))
    named = [
        (f"{PREFIX}augmented in", aug_start),
        (f"{PREFIX}augmented pose", aug_start + int(candidate.reference_offset)),
        (f"{PREFIX}augmented out", aug_start + int(candidate.frames) - k),
    ]
    if plain_clip is not None:
        named.append((f"{PREFIX}plain blend", plain_clip[1]))
    labels = f"{candidate.from_label}-{candidate.to_label}"
    options = {"frame_start": frame_start, "use_fps_scale": use_fps_scale, "retarget": retarget}
    with actions.writing(scene, obj, **options) as writer:
        scale = writer.time_scale(float(aug_motion.fps))
        named = [(n, int(frame_start + round(f * scale))) for n, f in named]
        plain_action = None
        if plain_clip is not None:
            plain_action, _ = writer.write(plain_clip[0], f"Plain {labels}")
        action, _ = writer.write(aug_motion, name)
        new_markers = writer.add_markers(named)
    return action, plain_action, new_markers


class AUGMG_OT_augment_preview(_RowOperator, bpy.types.Operator):
    """Preview the candidate and the plain transition on the active armature as new Actions"""

    bl_idname = "augmg.augment_preview"
    bl_label = "Preview Candidate"
    bl_description = (
        "Write the candidate (or accepted) transition, with Lead frames of the From and To "
        "motion around it, onto the active armature as a new Action, and the plain graph's "
        "cheapest transition between the same labels as another one to compare (switch them "
        "in the Action Editor); timeline markers show where the blends start. Existing "
        "Actions are not changed"
    )
    bl_options = {"REGISTER", "UNDO"}

    accepted: IntProperty(
        name="Accepted",
        description="Id of an augmented transition of the graph to preview (-1: a candidate)",
        default=-1,
        options={"SKIP_SAVE"},
    )

    @classmethod
    def poll(cls, context):
        scene = context.scene
        return require(cls, (active_armature(context) is not None, NEED_ARMATURE)) and (
            usable(scene) or graphs.in_memory(scene) is not None
        )

    def _transition(self, scene):
        """(graph, candidate, reference clip name, reference frame) to preview."""
        if self.accepted < 0:
            result, row, candidate = listed(scene, self.index)
            return result.graph, candidate, row.reference_clip, row.reference_frame
        graph = graphs.in_memory(scene)
        if graph is None:
            raise ValueError("the scene has no motion graph in memory")
        for a in graph.augmented():
            if a.id == self.accepted:
                clip, frame = a.reference
                names = graph.clip_names
                return graph, a, names[clip] if 0 <= clip < len(names) else str(clip), frame
        raise ValueError(f"the graph has no augmented transition #{self.accepted}")

    def execute(self, context):
        obj = active_armature(context)
        if obj is None:
            return jobs.fail(self, "the active object is not an armature")
        scene = context.scene
        s = _settings(context)
        try:
            graph, candidate, clip, frame = self._transition(scene)
            tag = f"#{candidate.id} " if candidate.id is not None else ""
            name = f"Augmented {tag}{candidate.from_label}-{candidate.to_label} {clip}:{frame}"
            action, plain, _ = write_preview(
                scene,
                obj,
                graph,
                candidate,
                name,
                s.lead,
                frame_start=s.frame_start,
                use_fps_scale=s.use_fps_scale,
                retarget=s.retarget,
            )
        except Exception as err:
            return jobs.fail(self, err)
        action["augmg_augment_reference"] = f"{clip}:{frame}"
        action["augmg_augment_total"] = float(candidate.total)
        if plain is None:
            self.report(
                {"WARNING"},
                f"New action {action.name!r}; the plain graph has no "
                f"{candidate.from_label} -> {candidate.to_label} transition to compare",
            )
        else:
            self.report(
                {"INFO"},
                f"New actions {action.name!r} (active) and {plain.name!r} on {obj.name!r}",
            )
        return {"FINISHED"}


classes = (
    AUGMG_OT_augment_find,
    AUGMG_OT_augment_cancel,
    AUGMG_OT_augment_accept,
    AUGMG_OT_augment_remove,
    AUGMG_OT_augment_discard,
    AUGMG_OT_augment_preview,
)
