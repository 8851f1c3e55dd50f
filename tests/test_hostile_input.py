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

#: Peak resident memory a refused request may reach (the interpreter, numpy and the module
#: take ~60-80 MB before the case starts).
PEAK_MB = 200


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


def test_keypoints_with_a_byte_order_mark_load(tmp_path: Path) -> None:
    doc = {"people": [{"pose_keypoints_2d": [float(i % 7) + 1.0 for i in range(75)]}]}
    path = tmp_path / "frame_000000000000_keypoints.json"
    path.write_bytes(b"\xef\xbb\xbf" + json.dumps(doc).encode())
    import augmg

    (kp,) = augmg.load_keypoints(path)
    assert kp.format == "openpose25"
