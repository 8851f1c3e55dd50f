"""Labelled reference performances: actions sampled from a Markov chain, each performed by a
mocap clip of that action (no bpy here; ``render_reference`` renders the result).

A *library* maps each action to one or more Motions (different performances of it); a
performance picks, for every action of the sequence, one of them (``variant``), loops cyclic
clips to a readable length, and the renderer joins them into one continuous take.
"""

from __future__ import annotations

import contextlib
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..quiet import quiet as silenced
from .performance import Clip

__all__ = [
    "DEFAULT_ACTIONS",
    "chain_actions",
    "load_library",
    "performance_clips",
    "render_performance",
    "uniform_chain",
]

#: Action -> DeepMimic clip names (``augmg.datasets.default_clip``); several = several
#: performances of the action.
DEFAULT_ACTIONS: dict[str, tuple[str, ...]] = {
    "walk": ("walk", "walker/0walk_forward"),
    "run": ("run",),
    "jump": ("jump",),
    "punch": ("punch",),
    "kick": ("kick",),
    "spinkick": ("spinkick",),
}

#: Shortest time an action is performed for; cyclic clips loop until they last this long.
MIN_SECONDS = 2.0


def load_library(
    actions: Mapping[str, Sequence[str]] = DEFAULT_ACTIONS, data_home: Any = None
) -> dict[str, list[Any]]:
    """Motions for every action, from the embedded DeepMimic clips (fetched once)."""
    from augmg.datasets import default_clip

    return {a: [default_clip(n, data_home) for n in names] for a, names in actions.items()}


def chain_actions(
    chain: Mapping[str, Mapping[str, float]], start: str, count: int, seed: int = 0
) -> list[str]:
    """``count`` actions from a Markov chain ``{action: {next action: probability}}``."""
    if start not in chain:
        raise ValueError(f"start action {start!r} is not in the chain ({sorted(chain)})")
    rng = np.random.default_rng(seed)
    out = [start]
    while len(out) < count:
        row = chain[out[-1]]
        names = list(row)
        p = np.array([float(row[n]) for n in names])
        if p.sum() <= 0:
            raise ValueError(f"action {out[-1]!r} has no outgoing probability")
        out.append(names[int(rng.choice(len(names), p=p / p.sum()))])
    return out


def _readable(motion: Any) -> Any:
    """A cyclic clip looped until it lasts at least ``MIN_SECONDS``."""
    duration = motion.frame_count / motion.fps
    if duration >= MIN_SECONDS:
        return motion
    cycles = int(np.ceil(MIN_SECONDS / duration))
    return motion.looped(cycles, True)


def performance_clips(
    actions: Sequence[str], library: Mapping[str, Sequence[Any]], variant: int | None = 0
) -> list[Clip]:
    """One :class:`Clip` per action: performance ``variant`` of it (cycling through the
    library's performances; ``None``: the k-th occurrence of an action plays its k-th
    performance, so a take shows all of them), looped to at least ``MIN_SECONDS``."""
    out: list[Clip] = []
    seen: dict[str, int] = {}
    for a in actions:
        if a not in library or not library[a]:
            raise ValueError(f"no clip for action {a!r} (library has {sorted(library)})")
        takes = library[a]
        k = seen.get(a, 0) if variant is None else variant
        seen[a] = seen.get(a, 0) + 1
        out.append(Clip(_readable(takes[k % len(takes)]), a))
    return out


def uniform_chain(actions: Sequence[str]) -> dict[str, dict[str, float]]:
    """Every other action equally likely next (no action follows itself)."""
    return {a: {b: 1.0 for b in actions if b != a} for a in actions}


def render_performance(
    out_dir: Any,
    library: Mapping[str, Sequence[Any]],
    count: int,
    *,
    chain: Mapping[str, Mapping[str, float]] | None = None,
    start: str | None = None,
    seed: int = 0,
    variant: int | None = 0,
    views: Sequence[str | float] = ("front", "left", "right"),
    quiet: bool = False,
    look_seed: int | None = None,
    **render_options: Any,
) -> dict[str, Any]:
    """Renders ``count`` actions sampled from ``chain`` (default: uniform) as one labelled
    performance from ``views``, with a camera that follows the performer, 4 blended frames
    between clips and a random +-10 degree azimuth offset per view (``seed``); returns the
    renderer's manifest with the action sequence under ``"actions"``. ``quiet`` silences
    Blender's per-frame log lines (its C code writes them to the process's stdout).
    ``look_seed``: draw a look, stage, per-view cameras and effects from it
    (``looks.draw_variation``; they replace the following camera and the azimuth offsets;
    None renders the plain mannequin as always)."""
    from .looks import draw_variation
    from .render import render_reference

    chain = chain or uniform_chain(list(library))
    actions = chain_actions(chain, start or sorted(chain)[seed % len(chain)], count, seed)
    options: dict[str, Any] = {"camera": "track", "crossfade": 4, "azimuth_jitter_deg": 10.0}
    if look_seed is not None:
        var = draw_variation(look_seed, len(views))
        options.update(
            camera=var.cameras,
            azimuth_jitter_deg=0.0,
            look=var.look,
            stage=var.stage,
            effects=var.effects,
        )
    options.update(render_options)
    clips = performance_clips(actions, library, variant)
    with silenced((1,)) if quiet else contextlib.nullcontext():
        manifest = render_reference(clips, out_dir, views=views, seed=seed, **options)
    manifest["actions"] = actions
    if look_seed is not None:
        manifest["look_seed"] = int(look_seed)
    return manifest
