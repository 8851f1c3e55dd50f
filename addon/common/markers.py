"""Timeline markers and the action labels they give (scene data: only ever add new ones, and
remove only those this code added).

Three readings share the names: a marker is named by its label or ``augmg:<label>``
(:func:`label_of`); the ``augmg:`` markers are the ones Recognise writes, except the
annotations (:data:`ANNOTATIONS`), which mark frames rather than start actions.
"""

from bisect import bisect_right

#: Name prefix of the markers AugMG writes ("augmg:walk", "augmg:transition").
PREFIX = "augmg:"

#: Labels of the markers that annotate frames rather than start actions: the Augment
#: section's transition frames and the markers its previews write.
ANNOTATIONS = ("transition", "augmented in", "augmented pose", "augmented out", "plain blend")

#: Marker names that end a segment without starting another (Reference Video labels).
END_NAMES = ("", "-")

_EPS = 1e-6


def is_annotation(name):
    """True for an annotation marker (``augmg:transition``, a preview's markers)."""
    return label_of(name) in ANNOTATIONS


def is_recognised(name):
    """True for the markers Recognise made (not the annotations, such as transition frames)."""
    return name.startswith(PREFIX) and not is_annotation(name)


def label_of(name):
    """The label a marker names: its name, or ``<label>`` of ``augmg:<label>`` (stripped)."""
    name = name.strip()
    if name.startswith(PREFIX):
        name = name[len(PREFIX) :].strip()
    return name


def collapse_runs(labels):
    """``labels`` with each run of equal neighbours kept once."""
    out = []
    for x in labels:
        if not out or out[-1] != x:
            out.append(x)
    return out


# --------------------------------------------------------------------------------------------
# Writing markers


def segment_frames(segments, frame_start=1, time_scale=1.0):
    """(label, frame) of every segment start: ``frame_start`` plus the segment's first motion
    frame times ``time_scale`` (scene frames per motion frame), rounded."""
    return [
        (str(label), int(frame_start + round(start * time_scale))) for label, start, _ in segments
    ]


def add_markers(scene, named_frames):
    """Add one new timeline marker per (name, frame); returns the markers made.

    When adding fails part way, the markers made so far are removed again and the error
    propagates, so the scene's markers are as before."""
    made = []
    try:
        for name, frame in named_frames:
            made.append(scene.timeline_markers.new(name, frame=frame))
    except BaseException:
        remove_markers(scene, made)
        raise
    return made


def remove_markers(scene, markers):
    """Remove ``markers`` (those :func:`add_markers` returned) and no other."""
    for marker in reversed(markers):
        scene.timeline_markers.remove(marker)


# --------------------------------------------------------------------------------------------
# Labels of Motion frames (the Motion Graph section's clips)


def named_frames(markers):
    """(name, frame) of every marker of a collection (timeline or pose markers)."""
    return [(m.name, int(m.frame)) for m in markers]


def timeline_labels_between(scene, first, last):
    """(name, frame) of the scene's label markers from frame ``first`` to ``last``."""
    return [
        m
        for m in named_frames(scene.timeline_markers)
        if first <= m[1] <= last and not is_annotation(m[0])
    ]


def marker_labels(marks, first, count, default, where="clip"):
    """One label per Motion frame (Blender frames ``first + i``, ``i < count``) from
    ``marks``, (marker name, frame) pairs: a marker labels the frames from its own until the
    next marker (markers past the last frame label none); frames before the first marker get
    ``default``. Names are labels, or ``augmg:<label>``. Raises ValueError (starting with
    ``where``) on a marker without a name and on two labels at one frame."""
    starts = []  # (frame, label), by frame
    for name, frame in sorted(marks, key=lambda m: m[1]):
        label = label_of(name)
        if not label:
            raise ValueError(
                f"{where}: the marker at frame {frame} has no name; name it by the label it "
                "starts (or augmg:<label>)"
            )
        if starts and starts[-1][0] == frame and starts[-1][1] != label:
            raise ValueError(
                f"{where}: markers {starts[-1][1]!r} and {label!r} are both at frame {frame}: "
                "keep one of them"
            )
        starts.append((frame, label))
    out, k, current = [], 0, default
    for i in range(count):
        while k < len(starts) and starts[k][0] <= first + i + 1e-4:
            current = starts[k][1]
            k += 1
        out.append(current)
    return out


# --------------------------------------------------------------------------------------------
# Action segments of the scene's timeline (the Style section)


def action_markers(scene, source="AUTO"):
    """(action, frame) of the markers that name actions, by frame.

    ``source``: 'AUGMG' takes the ``augmg:<action>`` markers, 'PLAIN' every other named
    marker, 'AUTO' the former when there are any, else the latter."""
    tagged, plain = [], []
    for m in scene.timeline_markers:
        name = m.name.strip()
        if is_annotation(name):
            continue
        if name.startswith(PREFIX):
            action = name[len(PREFIX) :].strip()
            if action:
                tagged.append((action, int(m.frame)))
        elif name:
            plain.append((name, int(m.frame)))
    chosen = {"AUGMG": tagged, "PLAIN": plain}.get(source, tagged or plain)
    return sorted(chosen, key=lambda item: item[1])


def marked_segments(scene, source="AUTO"):
    """(action, first frame, end frame exclusive) of the marked segments inside the scene's
    frame range, neighbours of one action merged. Raises ValueError when the markers do not
    give at least two actions."""
    marks = action_markers(scene, source)
    if not marks:
        what = {
            "AUGMG": f"markers named '{PREFIX}<action>'",
            "PLAIN": f"markers named by action (other than '{PREFIX}' ones)",
        }.get(source, "action markers")
        raise ValueError(
            f"the timeline has no {what}: add a marker named by its action (e.g. walk, or "
            f"{PREFIX}walk) at the frame where each action starts"
        )
    for (a, fa), (b, fb) in zip(marks, marks[1:], strict=False):
        if fa == fb and a != b:
            raise ValueError(f"markers {a!r} and {b!r} are both at frame {fa}: keep one of them")
    first, last = int(scene.frame_start), int(scene.frame_end)
    segs = []
    for k, (action, frame) in enumerate(marks):
        end = marks[k + 1][1] if k + 1 < len(marks) else last + 1
        start, end = max(frame, first), min(end, last + 1)
        if end <= start:
            continue
        if segs and segs[-1][0] == action:
            segs[-1] = (action, segs[-1][1], end)
        else:
            segs.append((action, start, end))
    if not segs:
        raise ValueError(
            f"no action marker lies within the scene's frame range {first}..{last}: move the "
            "markers or the range"
        )
    actions = sorted({a for a, _, _ in segs})
    if len(actions) < 2:
        raise ValueError(
            f"the markers name only one action ({actions[0]!r}): a style needs at least two "
            "actions, each marked where it starts"
        )
    return segs


def segment_labels(segments):
    """One action name per frame of ``marked_segments`` output."""
    return [action for action, start, end in segments for _ in range(end - start)]


# --------------------------------------------------------------------------------------------
# Labels of video frames (the Reference Video section; ``timing``: a clips.ClipTiming)


def label_markers(scene):
    """(frame, name) of the scene's label markers (all but Recognise's and annotations)."""
    return sorted(
        (int(m.frame), m.name.strip())
        for m in scene.timeline_markers
        if not is_recognised(m.name) and not is_annotation(m.name)
    )


def _frames(marks):
    return [f for f, _ in marks]


def label_at(marks, frame, frames=None):
    """The action at (fractional) scene ``frame``: the last marker at or before it (None
    before the first one or after an end marker)."""
    frames = _frames(marks) if frames is None else frames
    k = bisect_right(frames, frame + _EPS) - 1
    if k < 0:
        return None
    name = marks[k][1]
    return None if name in END_NAMES else name


def frame_labels(marks, timing, source_indices):
    """The label of every decoded frame, from the footage frame it shows."""
    frames = _frames(marks)
    return [label_at(marks, timing.scene_frame(int(j)), frames) for j in source_indices]


def marked_frames(marks, timing):
    """{action: scene frames of the clip it covers} (end markers and gaps left out)."""
    first, last = timing.first, timing.last
    out = {}
    for k, (frame, name) in enumerate(marks):
        if name in END_NAMES:
            continue
        stop = marks[k + 1][0] - 1 if k + 1 < len(marks) else last
        n = min(stop, last) - max(frame, first) + 1
        if n > 0:
            out[name] = out.get(name, 0) + n
    return out


def segment_markers(segments, timing, source_indices):
    """(``augmg:<action>``, scene frame) at the start of every recognised segment (when two
    starts fall on one scene frame the later segment keeps it)."""
    out = []
    for seg in segments:
        frame = timing.scene_frame_int(int(source_indices[int(seg["start"])]))
        name = PREFIX + str(seg["label"])
        if out and out[-1][1] == frame:
            out[-1] = (name, frame)
        else:
            out.append((name, frame))
    return out
