"""Issue 18: what a user types or loads ends in a clear error naming the argument or file, fast
and without a large allocation, never an abort. Each case is one reproduction from the issue,
run in a child process so that an abort (SIGABRT from a failed allocation) fails the test
instead of killing pytest; the child's peak memory (``VmHWM``) is checked as well."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
WALK = DATA / "mocap" / "deepmimic" / "bvh" / "humanoid3d_walk.bvh"

#: Peak resident memory a refused request may reach (issue 18: under 100 MB; the interpreter,
#: numpy and the module take ~44 MB before the case starts).
PEAK_MB = 100


def run_case(body: str, timeout: float = 60.0) -> dict:
    """Runs ``body`` (which sets ``error``) in a child Python; returns its report."""
    script = textwrap.dedent(
        """
        import json, resource, sys, time
        import augmg
        error = None
        t0 = time.perf_counter()
        try:
        {body}
        except Exception as e:  # the behaviour under test: a Python exception, not an abort
            error = f"{{type(e).__name__}}: {{e}}"
        seconds = time.perf_counter() - t0
        try:  # this process's own high-water mark (ru_maxrss counts the forking parent's too)
            status = open("/proc/self/status").read().split("VmHWM:")[1]
            peak = int(status.split()[0]) / 1024
        except (OSError, IndexError):
            peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(json.dumps({{"error": error, "seconds": seconds, "peak_mb": peak}}))
        """
    ).format(body=textwrap.indent(textwrap.dedent(body), "    "))
    proc = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, "WALK": str(WALK)},
    )
    assert proc.returncode == 0, f"child died (rc {proc.returncode}): {proc.stderr[-2000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


def assert_refused(report: dict, *words: str) -> None:
    assert report["error"] is not None, "accepted"
    for w in words:
        assert w in report["error"], report["error"]
    assert report["seconds"] < 1.0, report
    assert report["peak_mb"] < PEAK_MB, report


def test_a_walk_of_a_billion_seconds_is_refused_before_allocating() -> None:
    for seconds in ("1e9", "1e8"):
        report = run_case(
            f"""
            import os
            m = augmg.load_bvh(os.environ["WALK"])
            g = augmg.MotionGraph.build([m.looped(3)], ["fwd"])
            t0 = time.perf_counter()
            g.walk(["fwd"], [{seconds}])
            """
        )
        assert_refused(report, "at most 3600", "'fwd'")


def test_resampling_to_an_absurd_rate_is_refused() -> None:
    for fps in ("1e9", "1e12", "float('inf')", "0"):
        report = run_case(f"augmg.load_bvh(__import__('os').environ['WALK']).resample({fps})")
        assert_refused(report, "fps must be more than 0 and at most 1000")


def test_a_graph_at_a_million_frames_per_second_is_refused() -> None:
    report = run_case(
        """
        import os
        m = augmg.load_bvh(os.environ["WALK"])
        augmg.MotionGraph.build([m], ["walk"], fps=1e6)
        """
    )
    assert_refused(report, "at most 1000")


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_special_files_are_refused_by_every_reader(device: str) -> None:
    readers = [
        "augmg.load_bvh(D)",
        "augmg.MotionGraph.load(D)",
        "augmg.ActionRecognizer.load(D)",
        "augmg.load_keypoints(D)",
    ]
    for call in readers:
        report = run_case(f"D = {device!r}\n{call}")
        assert_refused(report, device, "not a regular file")


def test_a_directory_is_named_as_one(tmp_path: Path) -> None:
    report = run_case(f"augmg.load_bvh({str(tmp_path)!r})")
    assert_refused(report, str(tmp_path), "directory")


def test_file_errors_are_the_oserror_subclass_with_errno_and_filename(tmp_path: Path) -> None:
    import errno

    import augmg

    for load in (augmg.load_bvh, augmg.MotionGraph.load, augmg.ActionRecognizer.load):
        with pytest.raises(IsADirectoryError) as info:
            load(tmp_path)
        assert info.value.errno == errno.EISDIR and info.value.filename == str(tmp_path)
        missing = tmp_path / "missing.file"
        with pytest.raises(FileNotFoundError) as info:
            load(missing)
        assert info.value.errno == errno.ENOENT and info.value.filename == str(missing)


@pytest.mark.parametrize(
    ("call", "words"),
    [
        ("augmg.load_video('x.mp4', size=(-5, 10))", ("size width", "non-negative", "-5")),
        ("augmg.load_video('x.mp4', size=(160, 2**70))", ("size height", "at most")),
        ("augmg.load_video('x.mp4', size=160)", ("size must be (width, height)",)),
        ("augmg.load_keypoints('x.json', image_size=(10, -1))", ("image_size height",)),
        (
            "augmg.MotionGraph.build([augmg.load_bvh(__import__('os').environ['WALK'])], "
            "['walk'], window=-5)",
            ("window", "non-negative", "-5"),
        ),
        (
            "augmg.MotionGraph.build([augmg.load_bvh(__import__('os').environ['WALK'])], "
            "['walk'], min_self_gap=-1)",
            ("min_self_gap",),
        ),
    ],
)
def test_negative_and_huge_integers_name_the_argument(call: str, words: tuple[str, ...]) -> None:
    report = run_case(call)
    assert_refused(report, "ValueError", *words)


def test_a_recogniser_file_that_is_not_one_names_the_file(tmp_path: Path) -> None:
    import augmg

    junk = tmp_path / "junk.model"
    junk.write_bytes(b"garbage, not a model")
    with pytest.raises(ValueError, match="junk.model: .*not an AugMG model"):
        augmg.ActionRecognizer.load(junk)


def test_a_recogniser_at_a_rate_of_zero_is_refused() -> None:
    import augmg
    import numpy as np

    rng = np.random.default_rng(0)
    videos = [rng.integers(0, 255, (24, 120, 160), dtype=np.uint8) for _ in range(2)]
    for fps in (0.0, -20.0, float("nan"), 1e6):
        with pytest.raises(ValueError, match="fps must be more than 0 and at most 1000"):
            augmg.ActionRecognizer.train(videos, [["a"] * 24, ["b"] * 24], fps=fps)


def test_match_pose_refuses_nan_settings_and_cameras() -> None:
    import augmg
    import numpy as np
    from augmg.pose import body_positions, look_at, project

    walk = augmg.load_bvh(WALK)
    camera = look_at((0.0, 1.0, 4.0), (0.0, 1.0, 0.0), focal=200.0, size=(160, 120))
    names, pos = body_positions(walk)
    kp = {n: tuple(p) for n, p in zip(names, project(camera, pos[5]), strict=True)}
    assert augmg.match_pose(kp, walk, camera=camera, top=1), "the clean case must match"
    with pytest.raises(ValueError, match="length_weight must be finite"):
        augmg.match_pose(kp, walk, viewpoint="front", length_weight=float("nan"))
    for bad in (np.nan, np.inf):
        broken = camera.copy()
        broken[0, 3] = bad
        with pytest.raises(ValueError, match="camera: the projection matrix holds a NaN"):
            augmg.match_pose(kp, walk, camera=broken)


def test_the_cli_reports_bad_files_in_one_line(tmp_path: Path) -> None:
    junk = tmp_path / "junk.model"
    junk.write_bytes(b"not a model")
    for model, words in ((tmp_path, "is a directory"), (junk, "not an AugMG model")):
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "augmg",
                "recognize",
                "predict",
                "--model",
                str(model),
                "clip.mp4",
            ],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert proc.returncode == 1, proc.stderr
        assert "Traceback" not in proc.stderr, proc.stderr
        (line,) = proc.stderr.strip().splitlines()
        assert line.startswith("python -m augmg recognize: error:") and words in line, line
        assert str(model) in line, line
