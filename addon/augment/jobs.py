"""The Augment section's candidate search: the transition frame read from the scene (main
thread), the search job (pose, viewpoint, ``MotionGraph.augment_candidates``, thumbnails) and
the searches kept in memory.

The transition frame: a frame of the Reference Video section's active movie clip (the scene
frame of the timeline marker named ``augmg:transition`` nearest the current frame, or the
current frame, mapped onto the clip's footage by the Reference Video section's frame
mapping), its pose estimated by the BlazePose network; or a pose of a keypoints JSON file.

The candidates found live in memory (not bpy data): the scene's settings hold a key into
``common.store.searches`` (a fresh one per search) and one summary row per candidate, so undo
brings an earlier search back. A search belongs to the graph it ran on: after the graph is
rebuilt or reloaded its candidates cannot be accepted or previewed.
"""

import os
from dataclasses import dataclass

import bpy

from ..common import jobs, native
from ..common.clips import active_item, read_clip
from ..common.graphs import check_labels
from ..common.images import store_image
from ..common.store import graphs, searches
from .thumbnails import THUMBNAIL_IMAGE, thumbnail_sheet

#: The person score below which a video frame counts as showing nobody.
MIN_PERSON_SCORE = 0.5
#: Body-model joints a pose needs (of 15) to count as a person.
MIN_BODY_JOINTS = 6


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
    item = active_item(scene)
    if item is None or item.clip is None:
        raise ValueError(
            "no movie clip: load one in the Reference Video section and select it there"
        )
    mapping = scene.augmg_video.frame_mapping
    clip = read_clip(item.clip, scene, mapping, "reference video")
    frame, how = transition_scene_frame(scene, settings)
    try:
        j = clip.timing.footage_frame(frame)
    except ValueError as err:
        raise ValueError(f"{how} ({frame}): {err}") from None
    return PoseInput("VIDEO", clip.path, j, f"{clip.name}, frame {frame} ({how})")


# --------------------------------------------------------------------------------------------
# The search job (no bpy data)


def read_pose(pose):
    """The :class:`augmg.Keypoints` of ``pose``; raises ValueError when nobody is there."""
    augmg = native.augmg()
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
        self.context = []  # [(seconds, Keypoints)] of the frames around a video pose
        self.candidates = None
        self.thumbnails = None  # RGBA floats, or None when the skeleton has no body model
        self.thumbnail_error = ""
        self._stage = 0.0

    def work(self):
        augmg = native.augmg()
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
        self._stage = 0.65
        self.check()
        # A video frame's neighbours settle side, facing and depth (+-0.1 s either side).
        if self.pose.kind == "VIDEO":
            self.context = augmg.pose.poses_around(self.pose.path, self.pose.index)
        self._stage = 0.7
        self.check()
        candidates = self.graph.augment_candidates(
            kp,
            self.from_label,
            self.to_label,
            viewpoint=viewpoint,
            context=self.context,
            **self.options,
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
            s.thumbnails = store_image(self.thumbnails, s.thumbnails, THUMBNAIL_IMAGE)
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
