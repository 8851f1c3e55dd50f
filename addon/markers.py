"""Timeline markers for the labelled segments of a walk (scene data: only ever add new ones,
and remove only those this code added), and the labels that markers name."""

#: Name prefix of the markers the Reference Video section writes ("augmg:walk").
PREFIX = "augmg:"


#: Labels of the markers that annotate frames rather than start actions: the Augment
#: section's transition frames and the markers its previews write.
ANNOTATIONS = ("transition", "augmented in", "augmented pose", "augmented out", "plain blend")


def is_annotation(name):
    """True for an annotation marker (``augmg:transition``, a preview's markers)."""
    return label_of(name) in ANNOTATIONS


def label_of(name):
    """The label a marker names: its name, or ``<label>`` of ``augmg:<label>`` (stripped)."""
    name = name.strip()
    if name.startswith(PREFIX):
        name = name[len(PREFIX) :].strip()
    return name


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
