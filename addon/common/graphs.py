"""The scenes' motion graphs as the sections use them: their labels, and the counts the Motion
Graph settings show (the graphs themselves live in :data:`store.graphs`)."""

import bpy

from .store import graphs

#: Motion Graph settings shown from a graph's ``summary()``: (setting, summary key).
COUNTS = (
    ("nodes", "nodes"),
    ("edges", "edges"),
    ("transitions", "transitions"),
    ("augmented_count", "augmented"),
    ("components", "components"),
    ("nodes_before", "nodes_before"),
    ("edges_before", "edges_before"),
    ("components_before", "components_before"),
    ("frames", "frames"),
)


def dropped_labels(graph):
    """The labels pruning removed from ``graph`` (a set of names)."""
    return set(map(str, graph.summary().get("labels_dropped", ())))


def kept_labels(graph):
    """The labels of ``graph`` that pruning kept, in the graph's order."""
    dropped = dropped_labels(graph)
    return [x for x in graph.labels if x not in dropped]


def check_labels(graph, labels):
    """Raise ValueError naming labels the graph lacks or lost in pruning."""
    dropped = dropped_labels(graph)
    known = [x for x in graph.labels if x not in dropped]
    for label in labels:
        if label in dropped:
            raise ValueError(
                f"label {label!r} was pruned from the graph (too few transitions to and from "
                f"it): raise the threshold, add a label pair threshold or loop its clips; "
                f"the graph has {', '.join(known) or 'no labels'}"
            )
        if label not in graph.labels:
            raise ValueError(
                f"unknown label {label!r}; the graph has {', '.join(known) or 'no labels'}"
            )


def show_counts(settings, summary):
    """Copy the counts of a graph's ``summary()`` into the Motion Graph settings."""
    for name, key in COUNTS:
        setattr(settings, name, int(summary.get(key, 0)))


def refresh_counts(graph):
    """Show ``graph``'s counts in every scene whose graph it is (after its augmented
    transitions changed)."""
    summary = graph.summary()
    for scene in bpy.data.scenes:
        if graphs.in_memory(scene) is graph:
            show_counts(scene.augmg_graph, summary)
