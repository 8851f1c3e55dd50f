"""ActionRecognizer on rendered reference performances (issue 4, acceptance 3 and 5).

Train and test are different performances: other action orders (Markov chain samples with
other seeds), other camera azimuth offsets, and for walking another mocap clip (DeepMimic
``walker/0walk_forward`` instead of ``walk``). Six actions, three viewpoints each.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import augmg
import numpy as np
import pytest
from augmg.images import read_png
from augmg.recognition import read_labels

from tools.render import dataset

VIEWS = ("front", "left", "right")


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory) -> Path:
    library = dataset.load_library()
    out = tmp_path_factory.mktemp("rendered")
    dataset.render_performance(out / "train", library, 24, seed=1, variant=0, check_frames=0)
    dataset.render_performance(out / "test", library, 12, seed=2, variant=1, check_frames=0)
    return out


def _pairs(root: Path) -> tuple[list[Path], list[Path]]:
    return [root / f"{v}.mp4" for v in VIEWS], [root / f"{v}.json" for v in VIEWS]


@pytest.fixture(scope="module")
def trained(rendered: Path) -> augmg.ActionRecognizer:
    videos, labels = _pairs(rendered / "train")
    return augmg.ActionRecognizer.train(videos, labels)


@pytest.mark.blender
def test_rendered_dataset_accuracy(rendered: Path, trained: augmg.ActionRecognizer) -> None:
    assert trained.labels == ["jump", "kick", "punch", "run", "spinkick", "walk"]
    assert trained.summary()["vocabulary_size"] == 1000
    videos, labels = _pairs(rendered / "test")
    ev = trained.evaluate(videos, labels)
    print("\nraw\n" + ev.table(smoothed=False) + "\n\nsmoothed\n" + ev.table(smoothed=True))
    report = Path(os.environ.get("AUGMG_REPORT_DIR", rendered))
    report.mkdir(parents=True, exist_ok=True)
    (report / "recognition_rendered.json").write_text(json.dumps(ev.to_dict(), indent=1))
    raw_png = ev.save_png(report / "confusion_raw.png", smoothed=False)
    smooth_png = ev.save_png(report / "confusion_smoothed.png", smoothed=True)
    assert read_png(raw_png).shape == read_png(smooth_png).shape
    # Every test frame is labelled and counted once in each matrix.
    frames = sum(len(json.loads(p.read_text())["labels"]) for p in labels)
    assert ev.raw.sum() == ev.smoothed.sum() == frames
    assert ev.smoothed_accuracy >= 0.70  # the thesis's figure; our goal is 0.90
    assert ev.smoothed_accuracy >= ev.raw_accuracy - 0.01
    # The same matrices from predict() per video (what the demo measures readings with).
    truth = [json.loads(p.read_text())["labels"] for p in labels]
    again = augmg.recognition.Evaluation.of(
        trained.labels, truth, [trained.predict(v) for v in videos]
    )
    np.testing.assert_array_equal(again.raw, ev.raw)
    np.testing.assert_array_equal(again.smoothed, ev.smoothed)


@pytest.mark.blender
def test_predict_save_load_and_cli(
    rendered: Path, trained: augmg.ActionRecognizer, tmp_path: Path
) -> None:
    video = rendered / "test" / "front.mp4"
    rec = trained.predict(video)
    n = augmg.load_video(video).frame_count
    assert len(rec.labels) == len(rec.raw) == n and rec.scores.shape == (n, 6)
    # The raw label is the best one-vs-all score unless several machines said yes.
    best = np.argmax(rec.scores, axis=1)
    agree = np.mean([trained.labels[b] == r for b, r in zip(best, rec.raw, strict=True)])
    assert agree > 0.8
    segs = rec.segments()
    assert segs[0]["start"] == 0 and segs[-1]["end"] == n
    assert sum(s["end"] - s["start"] for s in segs) == n

    path = tmp_path / "model.augmg"
    trained.save(path)
    back = augmg.ActionRecognizer.load(path)
    assert back == trained
    assert back.predict(video).raw == rec.raw
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    damaged = tmp_path / "damaged.augmg"
    damaged.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="damaged"):
        augmg.ActionRecognizer.load(damaged)

    out = tmp_path / "pred.json"
    env = dict(os.environ)
    run = subprocess.run(
        [sys.executable, "-m", "augmg", "recognize", "predict", "--model", str(path),
         str(video), "--json", str(out)],
        capture_output=True, text=True, env=env, check=False,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert json.loads(out.read_text())["labels"] == rec.labels

    videos, labels = _pairs(rendered / "test")
    pngs = tmp_path / "png"
    run = subprocess.run(
        [sys.executable, "-m", "augmg", "recognize", "evaluate", "--model", str(path),
         "--video", str(videos[1]), "--labels", str(labels[1]), "--png", str(pngs)],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "accuracy" in run.stdout and (pngs / "confusion_smoothed.png").is_file()


@pytest.mark.blender
def test_same_seed_same_model(rendered: Path) -> None:
    videos, labels = _pairs(rendered / "train")
    small = {"branching": 4, "depth": 2}
    a = augmg.ActionRecognizer.train(videos[:1], labels[:1], seed=3, **small)
    b = augmg.ActionRecognizer.train(videos[:1], labels[:1], seed=3, **small)
    c = augmg.ActionRecognizer.train(videos[:1], labels[:1], seed=4, **small)
    assert a == b
    assert a._native.to_bytes() == b._native.to_bytes()
    assert a != c


@pytest.mark.blender
def test_bad_input_and_cancel(rendered: Path) -> None:
    videos, labels = _pairs(rendered / "train")
    with pytest.raises(ValueError, match='unknown recogniser setting "pionts"'):
        augmg.ActionRecognizer.train(videos[:1], labels[:1], pionts=5)
    with pytest.raises(ValueError, match="at least 2 actions"):
        augmg.ActionRecognizer.train(videos[:1], [["walk"] * 5000])
    with pytest.raises(ValueError, match="one labels entry per video"):
        augmg.ActionRecognizer.train(videos[:2], labels[:1])
    progress = augmg.Progress()
    progress.cancel()
    with pytest.raises(augmg.Cancelled):
        augmg.ActionRecognizer.train(videos[:1], labels[:1], progress=progress)
    model = augmg.ActionRecognizer.train(videos[:1], labels[:1], branching=4, depth=2)
    small = augmg.load_video(videos[0], size=(80, 60))
    with pytest.raises(ValueError, match="80x60"):
        model.predict(small.frames)
    with pytest.raises(ValueError, match="fps"):
        model.predict(augmg.load_video(videos[0], fps=10.0))
    with pytest.raises(ValueError, match="not one the recogniser knows"):
        model.evaluate([videos[0]], [["dance"] * 5])
    garbage = rendered / "garbage.mp4"
    garbage.write_bytes(b"\x00not a video" * 100)
    with pytest.raises(augmg.VideoError, match="garbage.mp4"):
        model.predict(garbage)


def test_read_labels_forms(tmp_path: Path) -> None:
    segs = [{"start": 0, "end": 2, "label": "walk"}, {"start": 3, "end": 9, "label": "run"}]
    assert read_labels(segs, 5) == ["walk", "walk", None, "run", "run"]
    assert read_labels({"segments": segs}, 4) == ["walk", "walk", None, "run"]
    assert read_labels(["a", None, "b"], 5) == ["a", None, "b", None, None]
    assert read_labels({"labels": ["a"] * 9}, 3) == ["a", "a", "a"]
    p = tmp_path / "labels.json"
    p.write_text(json.dumps({"segments": segs}))
    assert read_labels(p, 3) == ["walk", "walk", None]
    p.write_text("{not json")
    with pytest.raises(ValueError, match="labels.json"):
        read_labels(p, 3)
    with pytest.raises(ValueError, match="segment 0"):
        read_labels([{"start": 4, "end": 1, "label": "x"}], 5)
    with pytest.raises(ValueError, match="frame 1"):
        read_labels(["a", 3], 2)


def test_evaluation_of_predictions_counts_frames() -> None:
    from augmg.recognition import Evaluation, Recognition

    names = ["jump", "walk"]
    rec = Recognition(
        labels=["walk", "walk", "jump", "jump"],
        raw=["walk", "jump", "jump", "walk"],
        scores=np.zeros((4, 2)),
    )
    ev = Evaluation.of(names, [["walk", "walk", None, "jump"]], [rec])
    np.testing.assert_array_equal(ev.smoothed, [[1, 0], [0, 2]])
    np.testing.assert_array_equal(ev.raw, [[0, 1], [1, 1]])
    assert ev.smoothed_accuracy == 1.0 and abs(ev.raw_accuracy - 1 / 3) < 1e-12
    with pytest.raises(ValueError, match="3 true labels but 4 frames"):
        Evaluation.of(names, [["walk"] * 3], [rec])
    with pytest.raises(ValueError, match="'run' is not one of"):
        Evaluation.of(names, [["run"] * 4], [rec])
