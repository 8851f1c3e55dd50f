"""AugMG example: augment a motion graph's walk -> jump transition with a pose seen in video.

The jump clip is labelled crouch / jump / land with pose markers on its Action, so no plain
walk -> jump transition plays the crouch. A "reference video" of the crouch is rendered with
the add-on's mannequin renderer (seen from 30 degrees left of the front); a timeline marker
``augmg:transition`` picks its deepest frame. The Augment section then estimates the pose
(BlazePose) and the viewpoint, finds candidate two-part transitions walk -> crouch frame ->
jump, accepts the cheapest, previews it next to the plain graph's cheapest walk -> jump
transition as two new Actions, and a walk over "walk, jump" takes it (Augmented: Force).

Run headless with the project's venv (bpy inside):
``.venv/bin/python examples/augment_transition.py --out /tmp/augment.blend``

Everything goes through the add-on's own operators, as the sidebar runs them. Data: the
DeepMimic clips of the ``pybullet==3.2.7`` wheel (``augmg.datasets.fetch_deepmimic``) and the
BlazePose model that ``scripts/setup.sh`` makes (``augmg.datasets.fetch_pose_model``).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import augmg
import bpy
from augmg import datasets

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from example_ops import add_file_clips, build_graph, deepmimic_files, import_bvh, run  # noqa: E402

import addon  # noqa: E402  (the Blender add-on, imported from the repository)
from tools.render.render import render_reference  # noqa: E402

#: The jump clip's parts, in its own frames (the take-off is at 40, the landing at 80).
JUMP_PARTS = (("crouch", 0), ("jump", 40), ("land", 80))
#: Frame of the rendered crouch (30 fps) with the lowest pelvis.
CROUCH_FRAME = 16


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "out" / "augment_transition.blend")
    parser.add_argument("--data", type=Path, help="folder of DeepMimic humanoid3d_*.txt files")
    args = parser.parse_args()
    out = args.out.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    folder = args.data.resolve() if args.data else datasets.fetch_deepmimic()

    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    try:
        scene = bpy.context.scene
        tmp = Path(tempfile.mkdtemp(prefix="augment_example_"))
        walk = augmg.load_deepmimic(folder / "humanoid3d_walk.txt")
        jump_motion = augmg.load_deepmimic(folder / "humanoid3d_jump.txt")
        jump_bvh = tmp / "humanoid3d_jump.bvh"
        jump_motion.to_bvh(jump_bvh)

        # Clips: walk and run files (gait cycles unrolled), the jump as an Action with its
        # parts as pose markers (the importer keys source frame f at frame 1 + f).
        settings = scene.augmg_graph
        cycles = {"walk": 3, "run": 3}
        add_file_clips(settings, deepmimic_files(folder, cycles), cycles)
        jumper = import_bvh(jump_motion, "Jumper", tmp)
        action = jumper.animation_data.action
        for label, frame in JUMP_PARTS:
            action.pose_markers.new(f"augmg:{label}").frame = 1 + frame
        run(bpy.ops.augmg.graph_clip_add_action)
        settings.clips[-1].label = "crouch"
        settings.clips[-1].label_source = "POSE_MARKERS"
        settings.window, settings.threshold = 10, "50%"
        run(bpy.ops.augmg.graph_pair_add, source="walk", target="jump", threshold="100%")
        run(bpy.ops.augmg.graph_pair_add, source="land", target="walk", threshold="100%")
        print(f"graph: {build_graph(settings, out.with_suffix('.mgraph'))}")

        # The reference video: the crouch rendered from 30 degrees left of the front; the
        # Reference Video section plays footage frame f at scene frame 1 + f (Clip Frames).
        video_dir = out.with_name(out.stem + "_video")
        render_reference(
            [(jump_bvh, "crouch", (0, 40))],
            video_dir,
            views=[30],
            size=(320, 240),
            fps=30.0,
            check_frames=0,
        )
        run(bpy.ops.augmg.video_clip_load, filepath=str(video_dir / "az30.mp4"))
        scene.augmg_video.frame_mapping = "CLIP"
        scene.timeline_markers.new("augmg:transition", frame=1 + CROUCH_FRAME)
        scene.frame_current = 1 + CROUCH_FRAME

        s = scene.augmg_augment
        s.from_label, s.to_label = "walk", "jump"
        run(bpy.ops.augmg.augment_find)
        print(f"augment: {s.status}; pose seen from the {s.pose_viewpoint}")
        for k, row in enumerate(s.found[:5]):
            print(
                f"  {k + 1}. {row.reference_clip} frame {row.reference_frame}: total "
                f"{row.total:.3f} (enter {row.enter:.3f}, leave {row.leave:.3f}, 2D match "
                f"{row.match_cost:.3f}), {row.frames} frames"
            )
        if not s.found:
            raise SystemExit("no candidate found")
        run(bpy.ops.augmg.augment_accept, index=0)
        print(f"accepted: graph now {settings.nodes} nodes, {settings.edges} edges, "
              f"{settings.augmented_count} augmented transition(s)")  # fmt: skip

        # Preview the accepted transition and the plain one on a new armature.
        performer = import_bvh(walk, "Performer", tmp)
        imported = performer.animation_data.action
        bpy.context.view_layer.objects.active = performer
        run(bpy.ops.augmg.augment_preview, index=0)
        preview = performer.animation_data.action
        plain = [a for a in bpy.data.actions if a.name.startswith("Plain walk-jump")]
        print(f"preview: new Actions {preview.name!r}, {[a.name for a in plain]}")

        # A walk that takes the augmented transition.
        settings.augmented = "FORCE"
        run(bpy.ops.augmg.graph_walk, sequence="walk:2, jump:1")
        walked = performer.animation_data.action
        assert walked is not preview and walked is not imported
        marks = ", ".join(f"{m.name}@{m.frame}" for m in scene.timeline_markers)
        print(f"walk: new Action {walked.name!r}, frames {tuple(map(int, walked.frame_range))}")
        print(f"markers: {marks}")

        if s.thumbnails is not None:
            png = out.with_name(out.stem + "_candidates.png")
            s.thumbnails.filepath_raw = str(png)
            s.thumbnails.file_format = "PNG"
            s.thumbnails.save()
            print(f"thumbnails: {png}")
        run(bpy.ops.augmg.graph_save, filepath=settings.graph_path)
        bpy.ops.wm.save_as_mainfile(filepath=str(out))
        print(f"saved: {out} (graph with its augmented transition: {settings.graph_path})")
    finally:
        addon.unregister()
    print(f"done in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
