"""AugMG's video features and recogniser training, timed, against scikit-learn's learning steps.

Run: .venv/bin/python bench/video_features.py [--quick] [--data DIR] [--threads N]

Data: one labelled reference performance from the project's renderer (tools/render: 24 actions
sampled with seed 1, 8 with --quick; front, left and right views), cached under ``--data``
(default a temporary directory) so a re-run skips rendering; decoded with ``augmg.load_video``
(160x120, 20 fps, gray), decode timed on its own.

Steps, all on the same videos:

- feature extraction (``_native.extract_features``: silhouettes, flow, salient points, 3D SIFT)
  over every frame of every view, best of the repeats; plus a per-stage split on a sample of
  frames that replays the pipeline one stage call at a time (one thread, so the stage shares
  are comparable) and checks it reproduces ``extract_features`` exactly;
- the person-centred view (``_native.person_view``: background, tracking, 112x112 view) of
  every view and the features on it, as the recogniser's ``person`` setting computes them;
- full ``ActionRecognizer.train`` with its defaults (1000-word vocabulary tree);
- the vocabulary: scikit-learn ``KMeans(1000, n_init=1, max_iter=100, tol=1e-4)`` against
  AugMG's flat ``_native.kmeans`` with the same settings (like for like) and the 10x3
  ``_native.Vocabulary`` tree the recogniser trains, on the descriptors the recogniser samples
  (evenly, at most 60000);
- the SVMs: scikit-learn ``SVC(kernel="rbf", C=1, gamma="scale")`` (one-vs-one) against
  ``_native.Svm`` one-vs-one (like for like) and the recogniser's one-vs-all/one-vs-one, on the
  trained recogniser's PCA features of the labelled frames; every 4th action segment of each
  view is held out and both report accuracy on it (PCA and vocabulary saw those frames, the
  SVMs did not).

AugMG's threads: RAYON_NUM_THREADS (set from ``--threads``); scikit-learn's BLAS/OpenMP pools
get the same limit through threadpoolctl. Ratios are scikit-learn's time over AugMG's
(>= 1: AugMG no slower). The last line is ``frames_per_second: <x>`` (feature extraction).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # the development tools: tools/render
from tools.quiet import quiet  # noqa: E402

VIEWS = ("front", "left", "right")
VOCABULARY_SAMPLE = 60_000  # RecognizerParams::vocabulary_sample
WORDS = 1000
SIFT_RADIUS = 8  # extract_features' default
ROI_MARGIN = 16  # features::extract's flow margin around the silhouette


def rendered(data: Path, actions: int) -> tuple[Path, float | None]:
    """The performance's directory (rendered unless cached) and the render time (None: cached)."""
    out = data / f"performance_{actions}actions_seed1"
    manifest = out / "manifest.json"
    if manifest.exists() and all((out / f"{v}.mp4").exists() for v in VIEWS):
        if len(json.loads(manifest.read_text()).get("actions", [])) == actions:
            return out, None
    from tools.render import dataset  # imports augmg: after main() set RAYON_NUM_THREADS

    t0 = time.perf_counter()
    with quiet():
        made = dataset.render_performance(
            out, dataset.load_library(), actions, seed=1, views=list(VIEWS), check_frames=0
        )
    elapsed = time.perf_counter() - t0
    # render_reference writes manifest.json itself; keep the action list with it for the cache.
    saved = json.loads(manifest.read_text()) if manifest.exists() else {}
    saved["actions"] = made["actions"]
    manifest.write_text(json.dumps(saved, indent=1))
    return out, elapsed


def even_subsample(n: int, k: int) -> np.ndarray:
    """The recogniser's even subsample: k of 0..n (all when k >= n)."""
    if k >= n:
        return np.arange(n)
    return np.arange(k, dtype=np.int64) * n // k


def stage_split(native, videos: list[np.ndarray], extracted: list, sample: int) -> dict:
    """Replays features::extract one stage call at a time on `sample` frames (one thread each).

    Returns seconds per stage and how many frames reproduce extract_features exactly."""
    pairs = [(v, t) for v in range(len(videos)) for t in range(1, len(videos[v]))]
    picks = [pairs[i] for i in even_subsample(len(pairs), sample)]
    times = dict(silhouette=0.0, flow=0.0, salient=0.0, sift=0.0)
    same = points = 0
    for v, t in picks:
        frames = videos[v]
        h, w = frames.shape[1:]
        a, b = frames[t - 1], frames[t]
        t0 = time.perf_counter()
        mask = native.silhouette(a, b)
        times["silhouette"] += time.perf_counter() - t0
        pts = np.zeros((0, 3), np.uint32)
        desc = np.zeros((0, extracted[v][1].shape[1]), np.float32)
        if mask.any():
            rows, cols = np.flatnonzero(mask.any(1)), np.flatnonzero(mask.any(0))
            y0, y1 = max(rows[0] - ROI_MARGIN, 0), min(rows[-1] + 1 + ROI_MARGIN, h)
            x0, x1 = max(cols[0] - ROI_MARGIN, 0), min(cols[-1] + 1 + ROI_MARGIN, w)
            cur = np.ascontiguousarray(b[y0:y1, x0:x1], dtype=np.float32)
            prev = np.ascontiguousarray(a[y0:y1, x0:x1], dtype=np.float32)
            t0 = time.perf_counter()
            flow = native.optical_flow(cur, prev)
            times["flow"] += time.perf_counter() - t0
            magnitude = np.zeros((h, w), np.float32)
            magnitude[y0:y1, x0:x1] = np.hypot(flow[..., 0], flow[..., 1])
            t0 = time.perf_counter()
            pts, _ = native.salient_points(magnitude, mask, t=t)
            times["salient"] += time.perf_counter() - t0
            if len(pts):
                # Only the frames the descriptors read (radius, +1 for the gradient).
                f0, f1 = max(t - SIFT_RADIUS - 1, 0), min(t + SIFT_RADIUS + 2, len(frames))
                volume = frames[f0:f1].astype(np.float32)
                local = pts.astype(np.int64)
                local[:, 0] -= f0
                t0 = time.perf_counter()
                desc = native.sift3d(volume, local)
                times["sift"] += time.perf_counter() - t0
        ref_pts, ref_desc, _ = extracted[v]
        mine = ref_pts[:, 0] == t
        points += len(pts)
        if np.array_equal(ref_pts[mine], pts) and np.allclose(ref_desc[mine], desc, atol=1e-6):
            same += 1
    return dict(times=times, frames=len(picks), same=same, points=points)


def labelled_split(labels: list[str | None], names: list[str]) -> tuple[np.ndarray, ...]:
    """Frame indices and classes of labelled frames; every 4th action segment is held out."""
    train, test, seg, prev = [], [], -1, None
    for f, x in enumerate(labels):
        if x is not None and x != prev:
            seg += 1
        prev = x
        if x is not None:
            (test if seg % 4 == 3 else train).append((f, names.index(x)))
    arr = [np.array(p, dtype=np.int64).reshape(-1, 2) for p in (train, test)]
    return arr[0][:, 0], arr[0][:, 1], arr[1][:, 0], arr[1][:, 1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="8-action render, one repeat")
    parser.add_argument("--data", type=Path, help="render cache directory (default: a temp dir)")
    parser.add_argument(
        "--threads", type=int, default=os.cpu_count(), help="threads for both (default: all)"
    )
    parser.add_argument("--repeats", type=int, help="extraction/decode repeats (default 3, 1)")
    args = parser.parse_args()
    threads = max(1, args.threads)
    # Before augmg's first parallel call: rayon sizes its pool from this once.
    os.environ["RAYON_NUM_THREADS"] = str(threads)
    repeats = args.repeats or (1 if args.quick else 3)
    actions = 8 if args.quick else 24

    import augmg
    import sklearn
    from augmg import _native
    from augmg.recognition import read_labels
    from sklearn.cluster import KMeans
    from sklearn.svm import SVC
    from threadpoolctl import threadpool_limits

    load0 = os.getloadavg()[0]
    tmp = None
    if args.data is None:
        tmp = tempfile.TemporaryDirectory(prefix="augmg_bench_video_")
        data = Path(tmp.name)
    else:
        data = args.data.resolve()
        data.mkdir(parents=True, exist_ok=True)
    root, render_s = rendered(data, actions)
    render_note = "cached" if render_s is None else f"rendered in {render_s:.1f} s"
    print(f"data: {actions} actions x {len(VIEWS)} views in {root} ({render_note})")

    # -- decode --------------------------------------------------------------------------------
    decode_s = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        decoded = [augmg.load_video(root / f"{v}.mp4") for v in VIEWS]
        decode_s = min(decode_s, time.perf_counter() - t0)
    videos = [np.ascontiguousarray(d.frames) for d in decoded]
    frames = sum(len(v) for v in videos)
    h, w = videos[0].shape[1:]
    label_paths = [root / f"{v}.json" for v in VIEWS]
    per_frame = [read_labels(p, len(v)) for p, v in zip(label_paths, videos, strict=True)]
    print(
        f"decoded: {frames} frames {w}x{h} at {decoded[0].fps:g} fps gray "
        f"({', '.join(f'{v} {len(f)}' for v, f in zip(VIEWS, videos, strict=True))})"
    )

    # -- feature extraction --------------------------------------------------------------------
    _native.extract_features(videos[0][:12])  # starts rayon's pool outside the timing
    extract_s, extracted = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = [_native.extract_features(v) for v in videos]
        elapsed = time.perf_counter() - t0
        if elapsed < extract_s:
            extract_s, extracted = elapsed, out
    descriptors = sum(len(e[1]) for e in extracted)
    dim = extracted[0][1].shape[1]
    fps = frames / extract_s
    split = stage_split(_native, videos, extracted, 60 if args.quick else 300)
    print(
        f"extraction: {descriptors} descriptors of {dim} floats; stage replay reproduces "
        f"extract_features on {split['same']}/{split['frames']} sampled frames"
    )

    # -- the person-centred view (recogniser setting person="silhouette") ---------------------
    t0 = time.perf_counter()
    views = [_native.person_view(v)[0] for v in videos]
    track_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    for v in views:
        _native.extract_features(v)
    person_extract_s = time.perf_counter() - t0
    person_fps = frames / (track_s + person_extract_s)

    # -- full training -------------------------------------------------------------------------
    t0 = time.perf_counter()
    model = augmg.ActionRecognizer.train(decoded, label_paths)
    train_s = time.perf_counter() - t0
    print(f"trained: {model!r}")

    # -- vocabulary: k-means on the recogniser's descriptor sample -----------------------------
    every = np.concatenate([e[1] for e in extracted])
    sample = np.ascontiguousarray(every[even_subsample(len(every), VOCABULARY_SAMPLE)])
    t0 = time.perf_counter()
    _, _, our_inertia, our_iter = _native.kmeans(
        sample, WORDS, seed=0, max_iter=100, tol=1e-4, n_init=1
    )
    our_km_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    tree = _native.Vocabulary.train(sample, branching=10, depth=3, seed=0, max_iter=100)
    tree_s = time.perf_counter() - t0
    tree_inertia = tree.inertia(sample)
    km = KMeans(n_clusters=WORDS, n_init=1, max_iter=100, tol=1e-4, random_state=0)
    with threadpool_limits(limits=threads):
        t0 = time.perf_counter()
        km.fit(sample)
        sk_km_s = time.perf_counter() - t0
    print(
        f"k-means on {len(sample)} x {dim} descriptors: inertia augmg flat {our_inertia:.1f} "
        f"({our_iter} it), augmg tree {tree_inertia:.1f} ({len(tree)} words), "
        f"scikit-learn {km.inertia_:.1f} ({km.n_iter_} it)"
    )

    # -- SVMs on the recogniser's PCA features -------------------------------------------------
    names = model.labels
    xs_train, ys_train, xs_test, ys_test = [], [], [], []
    for v, labels in zip(decoded, per_frame, strict=True):
        feats = model.features(v)
        f_tr, y_tr, f_te, y_te = labelled_split(labels, names)
        xs_train.append(feats[f_tr])
        ys_train.append(y_tr)
        xs_test.append(feats[f_te])
        ys_test.append(y_te)
    x_tr = np.ascontiguousarray(np.concatenate(xs_train), dtype=np.float32)
    x_te = np.ascontiguousarray(np.concatenate(xs_test), dtype=np.float32)
    y_tr = np.concatenate(ys_train).astype(np.uint32)
    y_te = np.concatenate(ys_test).astype(np.uint32)
    svm = {}
    for strategy in ("ovo", "ova_ovo"):
        t0 = time.perf_counter()
        m = _native.Svm.train(x_tr, y_tr, c=1.0, gamma="scale", strategy=strategy)
        elapsed = time.perf_counter() - t0
        svm[strategy] = (elapsed, float(np.mean(m.predict(x_te) == y_te)))
    svc = SVC(kernel="rbf", C=1.0, gamma="scale")
    with threadpool_limits(limits=threads):
        t0 = time.perf_counter()
        svc.fit(x_tr, y_tr)
        sk_svm_s = time.perf_counter() - t0
        sk_acc = float(np.mean(svc.predict(x_te) == y_te))
    print(
        f"SVMs on {len(x_tr)} train / {len(x_te)} held-out frames x {x_tr.shape[1]} PCA dims, "
        f"{len(names)} actions ({', '.join(names)})"
    )

    # -- table ---------------------------------------------------------------------------------
    load1 = os.getloadavg()[0]
    print(
        f"augmg {augmg.__version__}, scikit-learn {sklearn.__version__}, numpy {np.__version__}; "
        f"{threads} threads (RAYON_NUM_THREADS={threads}, threadpoolctl {threads}) of "
        f"{os.cpu_count()} cores; load average {load0:.1f} at start, {load1:.1f} at end; "
        f"best of {repeats}"
    )
    stage_total = sum(split["times"].values())
    n_split = split["frames"]
    two_cores = "" if threads == 2 else f" (run on {threads})"
    header = f"{'step':34s} {'augmg':>12s} {'sklearn':>12s} {'ratio':>6s}  goal"
    print(header)
    print("-" * (len(header) + 30))

    def row(step, ours, theirs="", ratio="", goal=""):
        print(f"{step:34s} {ours:>12s} {theirs:>12s} {ratio:>6s}  {goal}".rstrip())

    def verdict(ok: bool) -> str:
        return "met" if ok else "NOT met"

    row(f"decode {frames} frames (s)", f"{decode_s:.2f}")
    row("decode frames/s", f"{frames / decode_s:.0f}")
    row(
        "extraction frames/s",
        f"{fps:.1f}",
        goal=f">= 100 on 2 cores{two_cores}: {verdict(fps >= 100)}",
    )
    row("extraction descriptors/s", f"{descriptors / extract_s:.0f}")
    row(
        "person view + extraction frames/s",
        f"{person_fps:.1f}",
        goal=f">= 100 on 2 cores{two_cores}: {verdict(person_fps >= 100)}",
    )
    row("  person tracking + view (s)", f"{track_s:.2f}")
    row(f"extraction total (s, {frames} fr)", f"{extract_s:.2f}")
    for stage, s in split["times"].items():
        share = 100 * s / stage_total if stage_total else 0.0
        row(f"  {stage} ms/frame, 1 thread", f"{1e3 * s / n_split:.3f}", goal=f"{share:.0f}%")
    row("  all stages ms/frame, 1 thread", f"{1e3 * stage_total / n_split:.3f}")
    row("ActionRecognizer.train (s)", f"{train_s:.1f}", goal=f"< 300 s: {verdict(train_s < 300)}")
    row("  + decode (s)", f"{train_s + decode_s:.1f}")
    ratio = sk_km_s / our_km_s
    row(
        f"k-means flat {WORDS} words (s)",
        f"{our_km_s:.2f}",
        f"{sk_km_s:.2f}",
        f"{ratio:.2f}",
        f">= 1 (no slower): {verdict(ratio >= 1)}",
    )
    row(
        "vocabulary tree 10x3 (s)",
        f"{tree_s:.2f}",
        f"{sk_km_s:.2f}",
        f"{sk_km_s / tree_s:.2f}",
        "vs sklearn flat k-means",
    )
    ratio = sk_svm_s / svm["ovo"][0]
    row(
        "SVM train, one-vs-one (s)",
        f"{svm['ovo'][0]:.2f}",
        f"{sk_svm_s:.2f}",
        f"{ratio:.2f}",
        f">= 1 (no slower): {verdict(ratio >= 1)}",
    )
    row("  held-out accuracy %", f"{100 * svm['ovo'][1]:.1f}", f"{100 * sk_acc:.1f}")
    row(
        "SVM train, ova_ovo recogniser (s)",
        f"{svm['ova_ovo'][0]:.2f}",
        f"{sk_svm_s:.2f}",
        f"{sk_svm_s / svm['ova_ovo'][0]:.2f}",
        "vs sklearn SVC (ovo)",
    )
    row("  held-out accuracy %", f"{100 * svm['ova_ovo'][1]:.1f}", f"{100 * sk_acc:.1f}")
    if tmp is not None:
        tmp.cleanup()
    print(f"frames_per_second: {fps:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
