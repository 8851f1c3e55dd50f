"""Augment operators: find candidate augmented transitions for the pose of an annotated
transition frame (in a background thread with progress and cancel, or synchronously in
background mode and from scripts), accept or discard them, and preview a candidate next to
the plain graph's cheapest transition on the active armature as new Actions.

The transition frame: a frame of the Reference Video section's active movie clip (the scene
frame of the timeline marker named ``augmg:transition`` nearest the current frame, or the
current frame, mapped onto the clip's footage by the Reference Video section's frame
mapping), its pose estimated by the BlazePose network; or a pose of a keypoints JSON file.

The candidates found live in memory (not bpy data): the scene's settings hold a key into
``store.searches`` (a fresh one per search) and one summary row per candidate, so undo
brings an earlier search back. A search belongs to the graph it ran on: after the graph is
rebuilt or reloaded its candidates cannot be accepted or previewed. Accepting changes the
scene's motion graph in memory only (no bpy data, so undo does not take it back: Discard
does); Save Graph writes the augmented transitions into the graph file.
"""

import math
import os
from dataclasses import dataclass
from types import SimpleNamespace

import bpy
import numpy as np
from bpy.props import IntProperty

from . import histogram_image, importer, jobs, markers, video_ops
from .graph_ops import AUGMG_OT_graph_walk, check_labels, refresh_counts, write_walk
from .store import graphs, searches

#: The person score below which a video frame counts as showing nobody.
MIN_PERSON_SCORE = 0.5
#: Body-model joints a pose needs (of 15) to count as a person.
MIN_BODY_JOINTS = 6
#: Name prefix of the preview markers (never action labels, see ``video_ops``).
PREFIX = "augmg:"
#: The thumbnails: tile size in pixels, tiles per row, candidates drawn, image name.
TILE_W, TILE_H, TILE_COLUMNS, MAX_THUMBNAILS = 80, 100, 6, 11
THUMBNAIL_IMAGE = "AugMG Candidates"
SEEN_COLOR, CANDIDATE_COLOR = (220, 40, 40), (30, 140, 30)
_EPS = 1e-6


def _native():
    import augmg
    import augmg.images
    import augmg.pose

    return augmg


def _settings(context):
    return context.scene.augmg_augment


def _active_armature(context):
    obj = context.active_object
    return obj if obj is not None and obj.type == "ARMATURE" else None


# --------------------------------------------------------------------------------------------
# The searches in memory


@dataclass(eq=False)
class CandidateSet:
    """One search's result: the graph it ran on and its candidates (cheapest first)."""

    graph: object
    candidates: list
    from_label: str
    to_label: str
    viewpoint: str
    where: str


def scene_set(scene):
    """The scene's last search (None when it has none in memory)."""
    return searches.get(scene.augmg_augment.candidates_key)


def same_transition(a, b):
    """True when two candidates (searched or accepted) are the same transition."""
    return (a.from_label, a.to_label, a.reference, a.enter, a.leave, a.departure, a.arrival) == (
        b.from_label,
        b.to_label,
        b.reference,
        b.enter,
        b.leave,
        b.departure,
        b.arrival,
    )


def accepted_id(graph, candidate, accepted=None):
    """The id of the graph's augmented transition equal to ``candidate`` (None if none)."""
    for a in graph.augmented() if accepted is None else accepted:
        if same_transition(a, candidate):
            return a.id
    return None


def graph_busy(context):
    """Why the scene's graph must not change now (a job reads it in a thread), or ''."""
    for scene in bpy.data.scenes:
        for section, what in (("augment", "a candidate search"), ("style", "a style job")):
            if jobs.running(scene, section) is not None:
                return f"Wait for {what} to end"
    return ""


# --------------------------------------------------------------------------------------------
# The transition frame (main thread)


def transition_scene_frame(scene, settings):
    """(scene frame, how it was chosen) of the transition frame."""
    if settings.frame_source == "CURRENT":
        return int(scene.frame_current), "current frame"
    name = settings.marker.strip()
    if not name:
        raise ValueError("type the name of the transition markers (e.g. augmg:transition)")
    frames = sorted(int(m.frame) for m in scene.timeline_markers if m.name.strip() == name)
    if not frames:
        raise ValueError(
            f"no timeline marker is named {name!r}: add one at the transition frame, or use "
            "the current frame"
        )
    current = scene.frame_current
    frame = min(frames, key=lambda f: (abs(f - current), f))
    return frame, f"marker {name!r}"


def footage_frame(timing, frame):
    """The footage frame (0-based) scene ``frame`` shows: the last one starting at or before
    it. Raises ValueError outside the clip."""
    if timing.mapping == "CLIP":
        j = int(frame) - timing.start + timing.offset
    else:
        j = int(
            math.floor(
                timing.offset + (frame - timing.start) * timing.clip_fps / timing.scene_fps + _EPS
            )
        )
    if not 0 <= j < timing.duration:
        raise ValueError(
            f"scene frame {frame} is outside the clip (its scene frames are "
            f"{timing.first}-{timing.last})"
        )
    return j


@dataclass(frozen=True)
class PoseInput:
    """Where the job reads the transition pose: a video frame or a keypoints file's pose."""

    kind: str  # "VIDEO" or "FILE"
    path: str
    index: int  # footage frame, or pose of the file
    where: str  # for reports


def read_pose_input(scene, settings):
    """A :class:`PoseInput` from the settings; raises ValueError on bad input."""
    if settings.source == "FILE":
        if not settings.keypoints_path:
            raise ValueError("choose a keypoints JSON file")
        path = os.path.abspath(bpy.path.abspath(settings.keypoints_path))
        if not os.path.exists(path):
            raise ValueError(f"no file {path}")
        index = int(settings.keypoints_index)
        name = os.path.basename(path.rstrip(os.sep))
        return PoseInput("FILE", path, index, f"{name}, pose {index}")
    item = video_ops.active_item(scene)
    if item is None or item.clip is None:
        raise ValueError(
            "no movie clip: load one in the Reference Video section and select it there"
        )
    mapping = scene.augmg_video.frame_mapping
    clip = video_ops.read_clip(item.clip, scene, mapping, "reference video")
    frame, how = transition_scene_frame(scene, settings)
    try:
        j = footage_frame(clip.timing, frame)
    except ValueError as err:
        raise ValueError(f"{how} ({frame}): {err}") from None
    return PoseInput("VIDEO", clip.path, j, f"{clip.name}, frame {frame} ({how})")


# --------------------------------------------------------------------------------------------
# The search job (no bpy data)


def read_pose(pose):
    """The :class:`augmg.Keypoints` of ``pose``; raises ValueError when nobody is there."""
    augmg = _native()
    if pose.kind == "FILE":
        poses = augmg.load_keypoints(pose.path)
        if not poses:
            raise ValueError(f"{pose.path}: no pose in the file")
        if pose.index >= len(poses):
            n = len(poses)
            raise ValueError(
                f"{pose.path} holds {n} pose{'s' if n > 1 else ''}: choose Pose 0"
                + (f" to {n - 1}" if n > 1 else "")
            )
        kp = poses[pose.index]
    else:
        kp = augmg.estimate_pose_in_video(pose.path, pose.index)
        score = kp.person_score
        if score is not None and score < MIN_PERSON_SCORE:
            raise ValueError(f"no person found in {pose.where} (person score {score:.2f})")
    joints = int(kp.body().valid[: len(augmg.pose.BODY_JOINTS)].sum())
    if joints < MIN_BODY_JOINTS:
        raise ValueError(
            f"no person found in {pose.where}: only {joints} of the body's "
            f"{len(augmg.pose.BODY_JOINTS)} joints are there"
        )
    return kp


def _fit(points, width, height, margin=5, top=12):
    """``{name: (x, y)}`` scaled and centred into a ``width`` x ``height`` tile (below a line
    of text ``top`` pixels high); points that are not finite are left out."""
    points = {n: p for n, p in points.items() if np.isfinite(p).all()}
    if not points:
        return {}
    xy = np.array(list(points.values()), dtype=np.float64)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    span = np.maximum(hi - lo, 1e-9)
    scale = min((width - 2 * margin) / span[0], (height - top - margin) / span[1])
    centre = np.array([width / 2.0, top + (height - top - margin) / 2.0])
    mid = (lo + hi) / 2.0
    return {n: tuple((np.asarray(p) - mid) * scale + centre) for n, p in points.items()}


def _tile(points, label, color):
    augmg = _native()
    img = np.full((TILE_H, TILE_W, 3), 255, np.uint8)
    fitted = _fit(points, TILE_W, TILE_H)
    if fitted:
        kp = augmg.pose.Keypoints.from_dict(fitted)
        img = augmg.pose.draw_keypoints(img, kp, color=color, radius=2, box_color=None)
    augmg.images.draw_text(img, 3, 3, label, (70, 70, 70))
    return img


def mocap_view(names, points, viewpoint):
    """``{name: (x, y)}``: body joints ``points`` (J, 3; Y up) seen from ``viewpoint`` (front:
    the camera faces the person, left: it sees the person's left side)."""
    augmg = _native()
    ix = {n: i for i, n in enumerate(names)}
    left = (points[ix["left_hip"]] - points[ix["right_hip"]]) + (
        points[ix["left_shoulder"]] - points[ix["right_shoulder"]]
    )
    left[1] = 0.0
    if not np.linalg.norm(left) > 1e-9:
        left = np.array([1.0, 0.0, 0.0])
    left = left / np.linalg.norm(left)
    forward = np.cross(left, np.array([0.0, 1.0, 0.0]))
    direction = {"front": forward, "back": -forward, "left": left, "right": -left}[viewpoint]
    height = max(float(np.ptp(points[:, 1])), 1e-3)
    pelvis = points[ix["pelvis"]]
    eye = pelvis + 4.0 * height * direction + np.array([0.0, 0.1 * height, 0.0])
    camera = augmg.pose.look_at(eye, pelvis, focal=500.0, size=(TILE_W, TILE_H))
    uv = augmg.pose.project(camera, points)
    return {n: tuple(uv[i]) for i, n in enumerate(names)}


def thumbnail_sheet(graph, kp, candidates, viewpoint):
    """Thumbnails as RGBA floats (H, W, 4), top row first: the seen pose (red, "seen"), then
    the reference pose of each of the first candidates (green, numbered as the list), seen
    from ``viewpoint``. Raises ValueError when the graph's skeleton has no body model."""
    augmg = _native()
    tiles = [_tile(kp.body().to_dict(), "seen", SEEN_COLOR)]
    bodies = {}
    for k, c in enumerate(candidates[:MAX_THUMBNAILS]):
        clip, frame = c.reference
        if clip not in bodies:
            bodies[clip] = augmg.pose.body_positions(graph.clip(clip))
        names, positions = bodies[clip]
        view = mocap_view(names, positions[frame], viewpoint)
        tiles.append(_tile(view, str(k + 1), CANDIDATE_COLOR))
    columns = min(len(tiles), TILE_COLUMNS)
    rows = -(-len(tiles) // columns)
    sheet = np.full((rows * TILE_H, columns * TILE_W, 3), 255, np.uint8)
    for k, tile in enumerate(tiles):
        r, c = divmod(k, columns)
        sheet[r * TILE_H : (r + 1) * TILE_H, c * TILE_W : (c + 1) * TILE_W] = tile
        sheet[r * TILE_H : (r + 1) * TILE_H, c * TILE_W] = 200  # a line between tiles
    rgba = np.ones(sheet.shape[:2] + (4,), np.float32)
    rgba[..., :3] = sheet / 255.0
    return rgba


class FindJob(jobs.Job):
    """Pose (estimated or read), viewpoint, then ``MotionGraph.augment_candidates``. The
    native calls cannot stop part way, so a cancel gives the scene back at once and the
    thread's result is dropped when it ends."""

    section = "augment"
    what = "Candidate search"
    title = "Finding candidates"
    quits_at_once = True

    def __init__(self, graph, pose, from_label, to_label, viewpoint, options):
        super().__init__()
        self.graph, self.pose = graph, pose
        self.from_label, self.to_label = from_label, to_label
        self.viewpoint = viewpoint  # None: estimated from the pose
        self.options = dict(options)
        self.keypoints = None
        self.candidates = None
        self.thumbnails = None  # RGBA floats, or None when the skeleton has no body model
        self.thumbnail_error = ""
        self._stage = 0.0

    def work(self):
        augmg = _native()
        kp = read_pose(self.pose)
        self._stage = 0.6
        self.check()
        viewpoint = self.viewpoint
        if viewpoint is None:
            try:
                viewpoint = augmg.estimate_viewpoint(kp)
            except ValueError as err:
                raise ValueError(
                    f"no person found in {self.pose.where}: {err} (or choose the viewpoint)"
                ) from None
        self.viewpoint = viewpoint
        self._stage = 0.7
        self.check()
        candidates = self.graph.augment_candidates(
            kp, self.from_label, self.to_label, viewpoint=viewpoint, **self.options
        )
        self._stage = 0.9
        self.check()
        try:
            self.thumbnails = thumbnail_sheet(self.graph, kp, candidates, viewpoint)
        except Exception as err:  # e.g. a skeleton without the body model's joints
            self.thumbnails, self.thumbnail_error = None, str(err)
        self.keypoints = kp
        self.candidates = candidates

    @property
    def fraction(self):
        return 1.0 if self.candidates is not None else self._stage

    def finish(self, op, scene):
        result = CandidateSet(
            self.graph,
            list(self.candidates),
            self.from_label,
            self.to_label,
            str(self.viewpoint),
            self.pose.where,
        )
        show_candidates(scene, result)
        s = scene.augmg_augment
        if self.thumbnails is not None:
            s.thumbnails = histogram_image.store_image(
                self.thumbnails, s.thumbnails, name=THUMBNAIL_IMAGE
            )
        else:
            s.thumbnails = None
        n = len(result.candidates)
        s.status = (
            f"{n} candidate(s) {self.from_label} -> {self.to_label} in {self.seconds:.1f} s "
            f"({self.viewpoint} view)"
        )
        if self.thumbnail_error:
            op.report({"WARNING"}, f"No thumbnails: {self.thumbnail_error}")
        if n:
            op.report({"INFO"}, f"{n} candidate(s) for {self.pose.where}")
        else:
            op.report(
                {"WARNING"},
                f"No candidate for {self.pose.where}: try a larger max offset or more candidates",
            )
        return {"FINISHED"}


def show_candidates(scene, result):
    """Make ``result`` the scene's search: a new key and one list row per candidate."""
    s = scene.augmg_augment
    s.candidates_key = searches.put(result)
    s.pose_viewpoint = result.viewpoint
    s.found.clear()
    names = result.graph.clip_names
    for k, c in enumerate(result.candidates):
        row = s.found.add()
        row.result = k
        clip, frame = c.reference
        row.reference_clip = names[clip] if 0 <= clip < len(names) else str(clip)
        row.reference_frame = int(frame)
        costs = c.costs
        row.total = float(c.total)
        row.enter = float(costs.get("enter", 0.0))
        row.leave = float(costs.get("leave", 0.0))
        row.match_cost = float(costs.get("match_cost", 0.0))
        row.responsiveness = float(costs.get("responsiveness", 0.0))
        row.frames = int(c.frames)
    s.found_index = 0


def job_for(scene):
    """The candidate search running for ``scene`` (None when there is none)."""
    return jobs.running(scene, FindJob.section)


def prepare_find(scene):
    """A :class:`FindJob` for the scene's settings and graph (not started); raises ValueError
    on bad input (no graph, unknown labels, no clip or file, no transition frame)."""
    s = scene.augmg_augment
    try:
        graph = graphs.get(scene)
    except Exception as err:
        raise ValueError(f"graph file {graphs.file(scene)}: {err}") from err
    if graph is None:
        raise ValueError(
            "the scene has no motion graph: build or load one in the Motion Graph section"
        )
    from_label, to_label = s.from_label.strip(), s.to_label.strip()
    if not from_label or not to_label:
        raise ValueError("type the From and To labels of the transition")
    check_labels(graph, [from_label, to_label])
    pose = read_pose_input(scene, s)
    options = {
        "candidates": int(s.candidates),
        "max_offset_s": float(s.max_offset),
        "responsiveness": float(s.responsiveness),
        "match_weight": float(s.match_weight),
    }
    viewpoint = None if s.viewpoint == "AUTO" else s.viewpoint.lower()
    return FindJob(graph, pose, from_label, to_label, viewpoint, options)


# --------------------------------------------------------------------------------------------
# The listed candidates (main thread)


def listed(scene, index):
    """(search, row, candidate) of row ``index`` of the scene's list (-1: the active row).

    Raises ValueError when there is no such row, the search is gone from memory or the
    scene's graph is no longer the one it ran on."""
    s = scene.augmg_augment
    if index < 0:
        index = s.found_index
    if not 0 <= index < len(s.found):
        raise ValueError("no candidate is selected")
    result = scene_set(scene)
    if result is None:
        raise ValueError("the candidates are no longer in memory: find them again")
    if graphs.in_memory(scene) is not result.graph:
        raise ValueError(
            "the scene's motion graph changed since the candidates were found: find them again"
        )
    row = s.found[index]
    if not 0 <= row.result < len(result.candidates):
        raise ValueError("the candidate list does not match its search: find them again")
    return result, row, result.candidates[row.result]


def usable(scene):
    """True when the scene's list belongs to a search of its graph in memory (cheap)."""
    result = scene_set(scene)
    return result is not None and graphs.in_memory(scene) is result.graph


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
        if not cls.idle(context):
            return False
        if not graphs.available(context.scene):
            cls.poll_message_set("Build or load a motion graph first")
            return False
        return True

    def prepare(self, context):
        return prepare_find(context.scene)


class AUGMG_OT_augment_cancel(jobs.CancelOperator, bpy.types.Operator):
    """Stop the candidate search running for this scene"""

    bl_idname = "augmg.augment_cancel"
    bl_label = "Cancel Search"
    bl_description = "Stop the candidate search running for this scene (nothing changes)"

    section = FindJob.section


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
        if busy:
            cls.poll_message_set(busy)
            return False
        return usable(context.scene)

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
        self.report(
            {"INFO"},
            f"Augmented transition #{new_id}: {candidate.from_label} -> {candidate.to_label} "
            f"through {row.reference_clip} frame {row.reference_frame}",
        )
        return {"FINISHED"}


class AUGMG_OT_augment_remove(_RowOperator, bpy.types.Operator):
    """Remove the candidate from the list (the motion graph does not change)"""

    bl_idname = "augmg.augment_remove"
    bl_label = "Discard Candidate"
    bl_description = "Remove the candidate from the list (the motion graph does not change)"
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
        if busy:
            cls.poll_message_set(busy)
            return False
        return graphs.in_memory(context.scene) is not None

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
        self.report({"INFO"}, f"Discarded augmented transition #{self.id}")
        return {"FINISHED"}


def _restore(obj, had_adt, action, slot, fake_user):
    AUGMG_OT_graph_walk._restore(obj, had_adt, action, slot)
    if action is not None:
        action.use_fake_user = fake_user


def write_preview(scene, obj, graph, candidate, name, lead, frame_start=1, use_fps_scale=False):
    """The candidate's clip and the plain graph's cheapest transition between its labels (when
    there is one) onto ``obj`` as new Actions (the candidate's ends up active), with timeline
    markers at their blends. Returns (candidate's Action, plain Action or None, markers).

    On failure the armature, the Actions and the markers are as before."""
    k = int(graph.window)
    aug_motion, aug_start = graph.candidate_clip(candidate, int(lead))
    plain = graph.cheapest_transition(candidate.from_label, candidate.to_label)
    plain_clip = None if plain is None else graph.transition_clip(int(plain), int(lead))
    scale = 1.0
    fps = importer.scene_fps(scene)
    if use_fps_scale and not importer.same_fps(float(aug_motion.fps), fps):
        scale = fps / float(aug_motion.fps)
    named = [
        (f"{PREFIX}augmented in", aug_start),
        (f"{PREFIX}augmented pose", aug_start + int(candidate.reference_offset)),
        (f"{PREFIX}augmented out", aug_start + int(candidate.frames) - k),
    ]
    if plain_clip is not None:
        named.append((f"{PREFIX}plain blend", plain_clip[1]))
    named = [(n, int(frame_start + round(f * scale))) for n, f in named]

    adt = obj.animation_data
    had_adt = adt is not None
    old_action = adt.action if adt is not None else None
    old_slot = adt.action_slot if adt is not None else None
    old_fake = old_action.use_fake_user if old_action is not None else False
    made = []
    options = {"frame_start": frame_start, "use_fps_scale": use_fps_scale}
    labels = f"{candidate.from_label}-{candidate.to_label}"
    try:
        plain_action = None
        if plain_clip is not None:
            walk = SimpleNamespace(motion=plain_clip[0], segments=[])
            plain_action, _ = write_walk(scene, obj, walk, f"Plain {labels}", **options)
            made.append(plain_action)
        walk = SimpleNamespace(motion=aug_motion, segments=[])
        action, _ = write_walk(scene, obj, walk, name, **options)
        made.append(action)
        new_markers = markers.add_markers(scene, named)
    except BaseException:
        _restore(obj, had_adt, old_action, old_slot, old_fake)
        for a in reversed(made):
            bpy.data.actions.remove(a)
        raise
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
        if _active_armature(context) is None:
            cls.poll_message_set("Make an armature active")
            return False
        return usable(context.scene) or graphs.in_memory(context.scene) is not None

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
        obj = _active_armature(context)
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
