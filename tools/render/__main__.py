"""``python -m tools.render``: render labelled mocap clips to reference videos + labels.

Example (from the repository root, with the bpy venv)::

    python -m tools.render --out /tmp/ref --views front,left,right \\
        --clip ../shared/data/mocap/deepmimic/bvh/humanoid3d_walk.bvh:walk \\
        --clip ../shared/data/mocap/deepmimic/bvh/humanoid3d_punch.bvh:punch:0:40

``--clip PATH[:LABEL[:START:END]]`` (label defaults to the file name; START:END are source
frames, END exclusive) may repeat; ``--clips FILE.json`` reads a list of
``{"source": ..., "label": ..., "start": ..., "end": ...}``. Prints the manifest as JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import augmg

from .performance import Clip


def parse_clip(text: str) -> Clip:
    """``PATH[:LABEL[:START:END]]`` -> Clip."""
    parts = text.rsplit(":", 3)
    if len(parts) == 4 and parts[2].lstrip("-").isdigit() and parts[3].lstrip("-").isdigit():
        return Clip(parts[0], parts[1] or Path(parts[0]).stem, (int(parts[2]), int(parts[3])))
    parts = text.rsplit(":", 1)
    if len(parts) == 2 and parts[1] and "/" not in parts[1] and not Path(text).exists():
        return Clip(parts[0], parts[1])
    return Clip(text, Path(text).stem)


def parse_size(text: str) -> tuple[int, int]:
    w, _, h = text.lower().partition("x")
    return int(w), int(h)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.render", description=__doc__.split("\n")[0])
    p.add_argument("--clip", action="append", default=[], help="PATH[:LABEL[:START:END]]")
    p.add_argument("--clips", type=Path, help="JSON list of clips")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    p.add_argument("--views", default="front,left,right", help="names or azimuths, comma-separated")
    width, height = augmg.WORKING_SIZE
    p.add_argument("--size", default=f"{width}x{height}", type=parse_size)
    p.add_argument("--fps", default=augmg.WORKING_FPS, type=float)
    p.add_argument("--seed", default=0, type=int)
    p.add_argument("--format", default="mp4", choices=["mp4", "png"])
    p.add_argument("--camera", default="fit", choices=["fit", "track"])
    p.add_argument("--crossfade", default=0, type=int, help="frames blended between clips")
    p.add_argument("--aa", default="FXAA", help="Workbench antialiasing: OFF, FXAA, 5, 8, ...")
    p.add_argument("--elevation", default=0.0, type=float, help="camera elevation, degrees")
    p.add_argument("--jitter", default=0.0, type=float, help="random azimuth offset, degrees")
    p.add_argument("--check-frames", default=3, type=int)
    p.add_argument(
        "--look-seed",
        type=int,
        help="draw look, stage, cameras and effects from this seed (replaces --camera)",
    )
    args = p.parse_args(argv)
    clips: list = [parse_clip(c) for c in args.clip]
    if args.clips:
        clips += json.loads(args.clips.read_text())
    if not clips:
        p.error("give at least one --clip or --clips")
    views = [v for v in args.views.split(",") if v.strip()]
    from .render import render_reference

    variation: dict = {}
    if args.look_seed is not None:
        from .looks import draw_variation

        var = draw_variation(args.look_seed, len(views))
        variation = {
            "camera": var.cameras, "look": var.look, "stage": var.stage, "effects": var.effects,
        }  # fmt: skip
    manifest = render_reference(
        clips,
        args.out,
        views=views,
        size=args.size,
        fps=args.fps,
        seed=args.seed,
        video_format=args.format,
        crossfade=args.crossfade,
        antialiasing=args.aa,
        elevation_deg=args.elevation,
        azimuth_jitter_deg=args.jitter,
        check_frames=args.check_frames,
        **({"camera": args.camera} | variation),
    )
    json.dump(manifest, sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
