"""The project's recognition protocol: frame accuracy across performers, sources and renderers.

Run: .venv/bin/python bench/recognition.py --out DIR [--quick] [--set name=value ...]

Data: labelled performances rendered with ``tools.render.dataset.render_performance`` (one mocap
source per take, libraries from ``tools.render.sources``), cached in ``DIR/takes`` (a take is
re-rendered only when its recipe changes). Every method trains once, on the DeepMimic *train*
takes, and is scored on:

- ``cross_performer``: DeepMimic takes of other performers and cameras. Train takes use the
  performers (look / stage seeds) and azimuths of set A, the ``dev`` takes and the ``blind``
  takes each their own performers, azimuths and camera elevation. When the renderer has no
  look/stage options (checked with ``inspect.signature``), the performer is the same mannequin
  everywhere and takes differ only by view azimuth, elevation and seed; the output says which.
- ``cross_source``: takes from other mocap sources, scored on the actions they share with the
  train set (frames of other actions are not counted): ``dev`` cmu_iclone, ``blind``
  cmu_cgspeed + assimp.
- ``foreign_dev``: /work/shared/data/foreign_dev (three views by another renderer), scored on
  the frames whose label the model knows. A development check only: a setting chosen by looking
  at it is tuned on it.

``dev`` is for choosing settings (``--set`` overrides the recogniser's, ``--baseline-set`` the
baseline's); ``blind`` uses performers, cameras and sources no train or dev take uses and must
not be looked at while choosing.

Methods, on the same videos and labels (``recogniser`` and ``motion_energy`` on the same
decoded frames, ``augmg.load_video``: 160x120, 20 fps, gray), with the same cap on the
labelled frames the SVMs see (evenly subsampled, ``svm_sample``):

- ``recogniser``: ``augmg.ActionRecognizer.train`` (``--quick``: a smaller vocabulary);
- ``pose``: ``augmg.ActionRecognizer.train_mocap`` on the DeepMimic clips the train takes
  show (virtual cameras all around, no rendering; the recogniser's pose settings, ``--pose-set``
  overrides them; ``--pose-renders``: and on the train takes' own joint tracks), reading each
  test video's ``augmg.recognition.joint_track`` (person box, BlazePose following the
  performer; cached as ``<video>.track.npy`` beside renders, ``DIR/tracks`` for shared data);
- ``motion_energy``: the baseline, implemented here: frame differences thresholded (as the
  recogniser's silhouettes, 15), over frames t-k..t+k a motion-energy image (any motion) and two
  motion-history images (recency-weighted, past and future), cropped to the moving region's
  bounding box made square and resized to 32x32 (box-filter), plus the box's log aspect ratio
  -> RBF SVM (scikit-learn ``SVC``, C and gamma fixed) -> the recogniser's window smoothing
  (``_native.smooth_labels``, the same window).

Printed per split per method: raw and smoothed frame accuracy and the smoothed confusion matrix
(rows: true action, in percent); ``DIR/results.json`` holds it all. Progress goes to stderr. The
last line is ``smoothed_accuracy (<method>): <x>``: the first method on the blind
cross-performer split.
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # the development tools: tools/render
from tools.quiet import quiet  # noqa: E402

#: Training cameras (set A) and the azimuths / elevations of the dev and blind cameras (B).
TRAIN_VIEWS: tuple[str, ...] = ("front", "left", "right", "back")
DEV_VIEWS: tuple[float, ...] = (45.0, 225.0)
BLIND_VIEWS: tuple[float, ...] = (135.0, 315.0)
ELEVATION = {"train": 0.0, "dev": 10.0, "blind": 15.0}


@dataclass(frozen=True)
class Take:
    """One rendered performance: its recipe (the cache key) and where it goes."""

    name: str
    split: str  # train, dev, blind
    protocol: str  # train, cross_performer, cross_source
    source: str
    count: int
    seed: int
    views: tuple[str | float, ...]
    elevation_deg: float
    performer: int  # look / stage seed (used when the renderer supports looks)

    def recipe(self, look: bool) -> dict[str, Any]:
        out = asdict(self)
        out["views"] = list(self.views)
        out["looks"] = look
        return out


def takes(quick: bool) -> list[Take]:
    """The protocol's takes: seeds, performers and cameras disjoint between train, dev, blind."""
    n_train, per_take = (1, 12) if quick else (3, 18)
    n_test = 6 if quick else 12
    out = [
        Take(f"train_{i}", "train", "train", "deepmimic", per_take, 100 + i, TRAIN_VIEWS, 0.0, i)
        for i in range(1, n_train + 1)
    ]
    tests = {
        "dev": (DEV_VIEWS, 20, ("deepmimic", "cmu_iclone")),
        "blind": (BLIND_VIEWS, 30, ("deepmimic", "cmu_cgspeed", "assimp")),
    }
    for split, (views, base, names) in tests.items():
        for k, source in enumerate(names):
            protocol = "cross_performer" if source == "deepmimic" else "cross_source"
            take = Take(
                f"{split}_{source}",
                split,
                protocol,
                source,
                n_test,
                10 * base + k,
                views,
                ELEVATION[split],
                base + k,
            )
            out.append(take)
    return out


def log(message: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


def look_options() -> set[str]:
    """The renderer's performer-variation keyword (``look_seed``; empty when it has none)."""
    from tools.render.dataset import render_performance

    return {"look_seed"} & set(inspect.signature(render_performance).parameters)


def render_take(take: Take, folder: Path, data_root: Path, looks: set[str]) -> dict[str, Any]:
    """The take's manifest, rendered unless the cached one has the same recipe."""
    from tools.render import dataset, sources

    recipe = take.recipe(bool(looks))
    recipe_file = folder / "recipe.json"
    manifest_file = folder / "manifest.json"
    if recipe_file.is_file() and manifest_file.is_file():
        if json.loads(recipe_file.read_text()) == recipe:
            return json.loads(manifest_file.read_text())
    library = sources.load_source_library(take.source, data_root)
    actions = sorted(library)
    chain = {actions[0]: {actions[0]: 1.0}} if len(actions) == 1 else dataset.uniform_chain(actions)
    options: dict[str, Any] = {f: take.performer for f in looks}
    with quiet():
        manifest = dataset.render_performance(
            folder,
            library,
            take.count,
            chain=chain,
            seed=take.seed,
            variant=None,
            views=take.views,
            check_frames=1,
            elevation_deg=take.elevation_deg,
            **options,
        )
    manifest_file.write_text(json.dumps(manifest, indent=1))
    recipe_file.write_text(json.dumps(recipe, indent=1))
    return manifest


@dataclass
class Videos:
    """Decoded gray frames and per-frame labels (``None``: not scored) of a set of videos."""

    names: list[str] = field(default_factory=list)
    paths: list[Path] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list)
    labels: list[list[str | None]] = field(default_factory=list)

    def add(self, name: str, video: Path, labels: Sequence[str | None]) -> None:
        import augmg

        frames = augmg.load_video(video).frames
        lab = list(labels)[: len(frames)]
        self.names.append(name)
        self.paths.append(video)
        self.frames.append(frames)
        self.labels.append(lab + [None] * (len(frames) - len(lab)))

    def known(self, actions: Sequence[str]) -> Videos:
        """The same videos with labels outside ``actions`` unscored."""
        keep = set(actions)
        labels = [[x if x in keep else None for x in lab] for lab in self.labels]
        return Videos(self.names, self.paths, self.frames, labels)

    @property
    def frame_count(self) -> int:
        return sum(len(f) for f in self.frames)

    @property
    def scored(self) -> int:
        return sum(x is not None for lab in self.labels for x in lab)


def take_videos(folder: Path, manifest: dict[str, Any], into: Videos) -> None:
    for view in manifest["views"]:
        info = json.loads((folder / view["labels"]).read_text())
        into.add(f"{folder.name}/{view['viewpoint']}", folder / view["video"], info["labels"])


def foreign_videos(data_root: Path) -> Videos:
    out = Videos()
    for view in ("front", "left", "right"):
        stem = data_root / "foreign_dev" / f"actorE_perf5_{view}"
        labels = json.loads(Path(f"{stem}.labels.json").read_text())["labels"]
        out.add(f"foreign_dev/{view}", Path(f"{stem}.mp4"), labels)
    return out


# -- the motion-energy baseline -------------------------------------------------------------------


def box_matrix(n_in: int, n_out: int) -> np.ndarray:
    """(n_out, n_in) box-filter resampling weights (rows sum to 1)."""
    edges = np.linspace(0.0, n_in, n_out + 1)
    lo, hi = edges[:-1, None], edges[1:, None]
    px = np.arange(n_in)[None, :]
    overlap = np.clip(np.minimum(hi, px + 1) - np.maximum(lo, px), 0.0, None)
    return overlap / overlap.sum(axis=1, keepdims=True)


@dataclass(frozen=True)
class MotionEnergy:
    """Settings of the motion-energy / motion-history features and their SVM."""

    k: int = 3
    threshold: int = 15
    size: int = 32
    c: float = 10.0
    gamma: float | str = "scale"

    def features(self, frames: np.ndarray) -> np.ndarray:
        """(F, 3 * size^2 + 1) float32: MEI, past and future MHI over t-k..t+k, log aspect."""
        f = frames.astype(np.int16)
        moving = np.zeros(frames.shape, dtype=bool)
        moving[1:] = np.abs(f[1:] - f[:-1]) > self.threshold
        n, k, s = len(frames), self.k, self.size
        out = np.zeros((n, 3 * s * s + 1), dtype=np.float32)
        weights = 1.0 - np.abs(np.arange(-k, k + 1)) / (k + 1)
        for t in range(n):
            lo, hi = max(t - k, 0), min(t + k, n - 1)
            win = moving[lo : hi + 1].astype(np.float32)
            w = weights[lo - t + k : hi - t + k + 1, None, None]
            mei = win.max(axis=0)
            ys, xs = np.nonzero(mei)
            if len(ys) < 4:
                continue
            y0, y1 = np.percentile(ys, [1, 99])
            x0, x1 = np.percentile(xs, [1, 99])
            side = int(max(y1 - y0, x1 - x0)) + 1
            cy, cx = int((y0 + y1) / 2), int((x0 + x1) / 2)
            top, left = cy - side // 2, cx - side // 2
            past = (win * w * (np.arange(lo, hi + 1) <= t)[:, None, None]).max(axis=0)
            future = (win * w * (np.arange(lo, hi + 1) >= t)[:, None, None]).max(axis=0)
            stack = np.stack([mei, past, future])
            padded = np.zeros((3, side, side), dtype=np.float32)
            sy0, sx0 = max(top, 0), max(left, 0)
            sy1, sx1 = min(top + side, frames.shape[1]), min(left + side, frames.shape[2])
            padded[:, sy0 - top : sy1 - top, sx0 - left : sx1 - left] = stack[:, sy0:sy1, sx0:sx1]
            m = box_matrix(side, s)
            out[t, :-1] = (m @ padded @ m.T).ravel()
            out[t, -1] = np.log((y1 - y0 + 1) / (x1 - x0 + 1))
        return out


class MotionEnergyBaseline:
    """Motion-energy features -> RBF SVM -> window smoothing."""

    def __init__(self, settings: MotionEnergy, smoothing_window: int) -> None:
        self.settings = settings
        self.smoothing_window = smoothing_window
        self.labels: list[str] = []
        self.svm: Any = None

    def train(self, videos: Videos, sample: int) -> MotionEnergyBaseline:
        from sklearn.svm import SVC

        feats, classes = [], []
        self.labels = sorted({x for lab in videos.labels for x in lab if x is not None})
        index = {a: i for i, a in enumerate(self.labels)}
        for frames, lab in zip(videos.frames, videos.labels, strict=True):
            keep = [t for t, x in enumerate(lab) if x is not None]
            feats.append(self.settings.features(frames)[keep])
            classes.extend(index[lab[t]] for t in keep)
        x, y = np.concatenate(feats), np.asarray(classes)
        picks = even_subsample(len(y), sample)
        svm = SVC(C=self.settings.c, gamma=self.settings.gamma, decision_function_shape="ovr")
        self.svm = svm.fit(x[picks], y[picks])
        return self

    def predict(self, frames: np.ndarray) -> Any:
        from augmg import _native
        from augmg.recognition import Recognition

        x = self.settings.features(frames)
        raw = self.svm.predict(x).astype(np.uint32)
        smoothed = _native.smooth_labels(raw, self.smoothing_window)
        return Recognition(
            labels=[self.labels[i] for i in smoothed],
            raw=[self.labels[i] for i in raw],
            scores=np.asarray(self.svm.decision_function(x), dtype=np.float64),
        )


class PoseMethod:
    """The pose recogniser trained on mocap, reading cached joint tracks of the test videos."""

    def __init__(
        self,
        library: dict[str, list[Any]],
        settings: dict[str, Any],
        cache: Path,
        renders: Videos | None = None,
    ):
        """``renders``: labelled videos whose joint tracks train it too (the train takes)."""
        from augmg.recognition import ActionRecognizer

        motions = [m for clips in library.values() for m in clips]
        names = [a for a, clips in library.items() for _ in clips]
        self.cache = cache
        fps = float(settings.get("fps", 20.0))
        tracks = [self.track(p, fps) for p in renders.paths] if renders else []
        labels = (
            [lab[: len(t)] for lab, t in zip(renders.labels, tracks, strict=True)]
            if renders
            else []
        )
        self.model = ActionRecognizer.train_mocap(
            motions, names, videos=tracks, video_labels=labels, **settings
        )
        self.labels = self.model.labels

    def track(self, video: Path, fps: float | None = None) -> np.ndarray:
        """The video's joint track, from the cache when it is newer than the video."""
        from augmg.recognition import joint_track

        fps = self.model.fps if fps is None else fps

        kept = video.with_suffix(".track.npy")
        if not os.access(video.parent, os.W_OK):
            kept = self.cache / f"{video.parent.name}_{video.stem}.track.npy"
        if kept.is_file() and kept.stat().st_mtime >= video.stat().st_mtime:
            return np.load(kept)
        kp = joint_track(video, fps=fps)
        kept.parent.mkdir(parents=True, exist_ok=True)
        np.save(kept, kp)
        return kp

    def predict(self, frames: np.ndarray, video: Path) -> Any:
        del frames  # the pose method reads the video's colour frames (its joint track)
        return self.model.predict(self.track(video))


class FramesMethod:
    """A method that reads the decoded gray frames (the recogniser, the baseline)."""

    def __init__(self, method: Any) -> None:
        self.method = method
        self.labels = method.labels

    def predict(self, frames: np.ndarray, video: Path) -> Any:
        del video
        return self.method.predict(frames)


def even_subsample(n: int, k: int) -> np.ndarray:
    """The recogniser's even subsample: k of 0..n (all when k >= n)."""
    if k >= n:
        return np.arange(n)
    return np.arange(k, dtype=np.int64) * n // k


# -- protocol -------------------------------------------------------------------------------------


def parse_settings(items: Sequence[str]) -> dict[str, Any]:
    """``name=value`` pairs, values read as JSON when they parse, else as strings."""
    out: dict[str, Any] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"--set {item!r}: use name=value")
        try:
            out[name] = json.loads(value)
        except ValueError:
            out[name] = value
    return out


def score(method: Any, videos: Videos) -> Any:
    from augmg.recognition import Evaluation

    known = videos.known(method.labels)
    recognised = [method.predict(f, p) for f, p in zip(known.frames, known.paths, strict=True)]
    return Evaluation.of(method.labels, known.labels, recognised)


REAL_CLIPS = (*(f"pose2sim_single/cam0{i}.mp4" for i in range(1, 5)), "sports2d/demo.mp4")


def read_real_clips(recogniser: Any, data_root: Path) -> dict[str, list[dict[str, Any]]]:
    """What the recogniser reads in the shared real clips (no labels: printed, not scored)."""
    out = {}
    for clip in REAL_CLIPS:
        log(f"read {clip}")
        segments = recogniser.predict(data_root / "video" / clip).segments()
        out[clip] = segments
        reading = ", ".join(f"{s['label']} {s['start']}-{s['end']}" for s in segments)
        print(f"\n== real clip {clip}: {reading}")
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="render cache and results")
    parser.add_argument("--quick", action="store_true", help="few takes, a smaller vocabulary")
    parser.add_argument("--data", type=Path, help="shared data (default: AUGMG_DATA)")
    parser.add_argument(
        "--set", action="append", default=[], metavar="NAME=VALUE", help="recogniser setting"
    )
    parser.add_argument(
        "--baseline-set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="motion-energy setting (k, threshold, size, c, gamma)",
    )
    parser.add_argument(
        "--pose-set", action="append", default=[], metavar="NAME=VALUE", help="pose setting"
    )
    parser.add_argument(
        "--pose-renders",
        action="store_true",
        help="train the pose method on the train takes' joint tracks too (not only mocap)",
    )
    parser.add_argument(
        "--methods",
        default="recogniser,pose,motion_energy",
        help="comma-separated methods to train and score",
    )
    parser.add_argument("--threads", type=int, default=os.cpu_count(), help="AugMG threads")
    args = parser.parse_args()
    os.environ["RAYON_NUM_THREADS"] = str(max(1, args.threads))

    import augmg

    from tools.render import sources

    data_root = (args.data or sources.data_root()).resolve()
    out: Path = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    settings: dict[str, Any] = {"svm_sample": 8000 if args.quick else 20000}
    if args.quick:
        settings.update(branching=8, depth=2, kmeans_iter=30, vocabulary_sample=20000)
    settings.update(parse_settings(args.set))
    baseline = MotionEnergy(**parse_settings(args.baseline_set))
    smoothing = int(settings.get("smoothing_window", 6))

    t = time.perf_counter()
    looks = look_options()
    if looks:
        performers = f"performers differ by look/stage seed ({', '.join(sorted(looks))})"
    else:
        performers = (
            "renderer has no look/stage options: every performer is the same mannequin; "
            "takes differ only by view azimuth, elevation and seed"
        )
    print(f"performers: {performers}")
    plan = takes(args.quick)
    sets: dict[tuple[str, str], Videos] = {}
    for i, take in enumerate(plan):
        log(f"take {i + 1}/{len(plan)} {take.name} ({take.source}, {take.count} actions)")
        folder = out / "takes" / take.name
        manifest = render_take(take, folder, data_root, looks)
        take_videos(folder, manifest, sets.setdefault((take.protocol, take.split), Videos()))
    foreign = foreign_videos(data_root)
    log(f"renders and decoding: {time.perf_counter() - t:.1f} s")

    train = sets.pop(("train", "train"))
    wanted = [m.strip() for m in args.methods.split(",") if m.strip()]
    unknown = set(wanted) - {"recogniser", "pose", "motion_energy"}
    if unknown:
        raise SystemExit(f"--methods: unknown {sorted(unknown)}")
    pose_settings = parse_settings(args.pose_set)
    methods: dict[str, Any] = {}
    seconds: dict[str, float] = {}
    for name in wanted:
        t = time.perf_counter()
        if name == "recogniser":
            log(f"train recogniser on {len(train.frames)} videos, {train.scored} labelled frames")
            with quiet():
                trained = augmg.ActionRecognizer.train(train.frames, train.labels, **settings)
            methods[name] = FramesMethod(trained)
        elif name == "pose":
            what = " and their renders' joint tracks" if args.pose_renders else ""
            log(f"train the pose recogniser on the train takes' DeepMimic clips{what}")
            library = sources.load_source_library("deepmimic", data_root)
            renders = train if args.pose_renders else None
            methods[name] = PoseMethod(library, pose_settings, out / "tracks", renders)
        else:
            sample = int(settings["svm_sample"])
            energy = MotionEnergyBaseline(baseline, smoothing).train(train, sample)
            methods[name] = FramesMethod(energy)
        seconds[name] = time.perf_counter() - t
        log(f"{name} trained in {seconds[name]:.1f} s")

    results: dict[str, Any] = {
        "performers": performers,
        "quick": args.quick,
        "methods": wanted,
        "recogniser_settings": settings,
        "pose_settings": pose_settings,
        "pose_renders": args.pose_renders,
        "baseline_settings": asdict(baseline),
        "train": {"videos": train.names, "labelled_frames": train.scored},
        "train_seconds": seconds,
        "splits": {},
    }
    splits = sorted(sets.items(), key=lambda kv: (kv[0][0], kv[0][1] != "dev"))
    splits.append((("foreign_dev", "dev"), foreign))
    for (protocol, split), videos in splits:
        key = f"{protocol}/{split}"
        entry: dict[str, Any] = {"videos": videos.names}
        for name, method in methods.items():
            log(f"score {name} on {key}")
            ev = score(method, videos)
            entry[name] = ev.to_dict()
            print(
                f"\n== {key} | {name}: raw {ev.raw_accuracy:.3f} smoothed "
                f"{ev.smoothed_accuracy:.3f} ({int(ev.smoothed.sum())} frames, "
                f"{len(videos.names)} videos)"
            )
            print(ev.table(smoothed=True))
        results["splits"][key] = entry
    if "recogniser" in methods:
        results["real_clips"] = read_real_clips(methods["recogniser"].method, data_root)
    (out / "results.json").write_text(json.dumps(results, indent=1))
    blind = results["splits"]["cross_performer/blind"][wanted[0]]
    print(f"smoothed_accuracy ({wanted[0]}): {blind['smoothed_accuracy']:.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
