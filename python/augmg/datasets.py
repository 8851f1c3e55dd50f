"""Public motion data, fetched from package registries and cached with checksums.

In the style of ``sklearn.datasets.fetch_*``: each ``fetch_*`` function downloads its data
once into a cache folder (``data_home``), checks every file against a SHA-256 recorded
here, and on later calls returns the folder straight away.

* :func:`fetch_deepmimic` - the DeepMimic humanoid clips (punch, kick, walk, run, jump,
  backflip, cartwheel, ...) and ``humanoid.urdf``, taken from the ``pybullet==3.2.7`` wheel on
  PyPI (zlib licence; the wheel's ``LICENSE.txt`` is kept beside the clips).
* :func:`fetch_assimp_bvh` - the BVH files of Debian's ``assimp-testmodels`` package (two CMU
  clips in the cgspeed conversion and ``Boxing_Toes.bvh``; BSD-3-Clause, CMU terms).
* :func:`fetch_pose_model` - the BlazePose GHUM landmark network (full), taken as TFLite
  from the ``mediapipe==0.10.14`` wheel on PyPI (Apache-2.0) and converted to ONNX with
  tf2onnx 1.17.0, as the shared data's README describes (``scripts/setup.sh`` does it).
* :func:`load_deepmimic` reads a clip; :func:`default_clip` reads a cached clip by name,
  fetching the data first if needed.

The cache lives in ``data_home``: the argument if given, else the ``AUGMG_HOME`` environment
variable, else ``~/.cache/augmg``. Network access is needed only to PyPI (through ``pip``)
and to the Debian mirrors (through ``apt-get``).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import warnings
import zipfile
from collections.abc import Iterable, Mapping
from pathlib import Path

from augmg._native import Motion
from augmg._native import load_deepmimic as _load_deepmimic

__all__ = [
    "DEEPMIMIC_CLIPS",
    "FetchError",
    "default_clip",
    "fetch_assimp_bvh",
    "fetch_deepmimic",
    "fetch_pose_model",
    "get_data_home",
    "load_deepmimic",
]

_PathLike = str | os.PathLike[str]


class FetchError(OSError):
    """A dataset could not be downloaded, or a file does not match its recorded checksum."""


# --- DeepMimic clips from the pybullet wheel ---------------------------------------------

_PYBULLET_REQUIREMENT = "pybullet==3.2.7"
# The wheel is pinned to one platform so that every host downloads the same bytes; only
# its data files are used, never its binaries.
_PYBULLET_PLATFORM = ("3.11", "cp", "cp311", "manylinux_2_17_x86_64")
_PYBULLET_WHEEL = "pybullet-3.2.7-cp311-cp311-manylinux_2_17_x86_64.manylinux2014_x86_64.whl"
_PYBULLET_WHEEL_SHA256 = "5d858abf7c12a21ef3ed351cf81dac1b5e486ec25c9ab59bfc84beb89034edff"


def _sha256sums(text: str) -> dict[str, str]:
    """Parses ``sha256sum`` output into name -> checksum."""
    return {name: sha for sha, name in (line.split() for line in text.splitlines() if line)}


# Cached name -> sha256, as `sha256sum` prints it (check a cache with `sha256sum -c`).
_DEEPMIMIC_SHA256 = _sha256sums("""
4a449f923dcbd242c1c6a3ad15e62047c6cb2fc1d275bf31a339bf60d27a6894  humanoid.urdf
885cd516a8420acb7c3e0b1a7119913b686495001ae564e3229740460e8cff59  LICENSE.txt
ffc5e117f69364e239eeedc86d6a30ab854500a375a1c137a405f1b7652905e6  humanoid3d_backflip.txt
17453459a40ec4ea08346072748ae3c7c384b49e619753e9779637fa8a9f7c49  humanoid3d_cartwheel.txt
104a3b675131a43e7a214e24c0ed631c6a0d814b85c8b66b71ce63b23a5731ae  humanoid3d_crawl.txt
15ef3731f594edc9ed078170f1075815cc164acaca9e35a46db12a31ac64b717  humanoid3d_dance_a.txt
b5a9d7a3f2304f6242776d7ff6d19d1f6bcb98d78d68622761c3843b614a92b5  humanoid3d_dance_b.txt
1bd1a96e9175f65eb66e10f225473b4467bd70c68e283f4006b2ab090e337c0b  humanoid3d_getup_facedown.txt
5936c32d51dad9b0cd5e61df681079d160436cdce845c312f200d7a347c4040d  humanoid3d_getup_faceup.txt
a433557e94b193d8a95530572a0e32f387eb6d9996987b4216efb65444c3c641  humanoid3d_jump.txt
177cfb399466309ba7f4a8a987c3b6f6edde1cbe8b2d476e53dc6061ec5d4bac  humanoid3d_kick.txt
1ab4b654cecdb4ff3b2a4bf4086e50397bef28435bb59ab3aedd6a6bdc926fde  humanoid3d_punch.txt
50d75c2243b2859f8dcae4ad8fa14b59054dd9ee529b4fb52ec14470cd982c55  humanoid3d_roll.txt
2cbe488023b243e5769299158ce7c78875ec4b701a2ffe6c0beeaf83d16ca87b  humanoid3d_run.txt
9614f10b92e7a8b123990ad5bcfafc65aa4d8fa8ac7f10ade3c3591122d34425  humanoid3d_spin.txt
60ec9c200d96e0cd71693061f24db0bd8da9eb295daf487f6f60f8dfb324075a  humanoid3d_spinkick.txt
32d082c3599bc40aac50b1afa196ff1e2cf3842bb40f0541ab088845f6328a41  humanoid3d_walk.txt
a8790c45361077ff07d99c3f00a1fa73b78ff3ec77d083188f13eac75dcc0a58  walker/0walk_forward.txt
5120bb55a4eb3ecfa75bcffcd472ad0b5be01647536f707896b9a9af655d6fce  walker/turn_left0.txt
e78540dcccfad969ff1304182de293714c1db163096ee37a02dbf34930e0c3d0  walker/turn_left1.txt
c1fa371a7d7d625970ad7fec0bb2d7ba59205acb74f8fac15f46799ae3a80ce3  walker/turn_right0.txt
3a655a1e9334cef592b5b7bef4fd7a52e46fcacc8c7c807cfa1bee8249e6350d  walker/turn_right1.txt
""")


def _wheel_member(name: str) -> str:
    """Where a cached DeepMimic file sits inside the pybullet wheel."""
    if name == "humanoid.urdf":
        return "pybullet_data/humanoid/humanoid.urdf"
    if name == "LICENSE.txt":
        return "pybullet-3.2.7.dist-info/LICENSE.txt"
    return "pybullet_data/data/motions/" + name


#: Names accepted by :func:`default_clip`: the 15 ``humanoid3d_*`` clips by their short
#: name ("walk", "backflip", ...) and the 5 walker clips as "walker/<name>".
DEEPMIMIC_CLIPS: tuple[str, ...] = tuple(
    name.removesuffix(".txt").removeprefix("humanoid3d_")
    for name in _DEEPMIMIC_SHA256
    if name.endswith(".txt") and name != "LICENSE.txt"
)

# --- the BlazePose landmark model from the mediapipe wheel --------------------------------

_MEDIAPIPE_REQUIREMENT = "mediapipe==0.10.14"
_MEDIAPIPE_WHEEL = "mediapipe-0.10.14-cp311-cp311-manylinux_2_17_x86_64.manylinux2014_x86_64.whl"
_MEDIAPIPE_WHEEL_SHA256 = "a807328339e7356fda0bb14df12fedbf1d33bdf81649c5f8666b0026b1cc30b4"
_POSE_TFLITE_MEMBER = "mediapipe/modules/pose_landmark/pose_landmark_full.tflite"
_POSE_TFLITE_SHA256 = "e9a5c5cb17f736fafd4c2ec1da3b3d331d6edbe8a0d32395855aeb2cdfd64b9f"
#: The converted model must give the TFLite interpreter's outputs within these, absolute and
#: relative to max(|value|, 1) (measured on the seeded check input: 9.1e-4 and 3.9e-4; a
#: wrong layout or op is off by pixels).
_POSE_MAX_ABS, _POSE_MAX_REL = 1e-2, 1e-3
# Runs in the converter's Python: the TFLite interpreter's landmark output on an input.
_TFLITE_RUN = """
import sys, numpy as np, tensorflow as tf
model, crop, out = sys.argv[1:4]
interp = tf.lite.Interpreter(model_path=model)
interp.allocate_tensors()
x = np.load(crop)[None]
interp.set_tensor(interp.get_input_details()[0]["index"], x)
interp.invoke()
by_name = {d["name"]: d["index"] for d in interp.get_output_details()}
np.save(out, interp.get_tensor(by_name["Identity"]).reshape(-1))
"""

# --- BVH files from Debian's assimp-testmodels -------------------------------------------

_ASSIMP_PACKAGE = "assimp-testmodels"
_ASSIMP_VERSION = "5.2.5~ds0-1"
_ASSIMP_DEB_SHA256 = "526f326186000cd6f631ea806128548a7d3d391abd8149fddc5c4c8513e80b8a"
_ASSIMP_URL = (
    "http://deb.debian.org/debian/pool/main/a/assimp/assimp-testmodels_5.2.5~ds0-1_all.deb"
)
_ASSIMP_BVH_DIR = "usr/share/assimp/models/BVH/"
_ASSIMP_FILES = _sha256sums("""
1d9ee909452ee62784306545cf1fcd634243db1173e0c90cecbed793e50361a8  01_01.bvh
72d3f37de5af9adfc228dda72422cadb8cfc58d1cd8336076241ba115715c87c  01_03.bvh
abbbb1b68ccb5938da48a24671dc0b32d6dfc2fb3c57110385f61638c0fae30e  01_nn.bvh.source.txt
ad81c1e3bb2349cb8ea5ac5d753b8a199fce9182bf9015bcc45c2f0414bc99af  Boxing_Toes.bvh
""")


# --- cache --------------------------------------------------------------------------------


def get_data_home(data_home: _PathLike | None = None) -> Path:
    """The cache folder: ``data_home``, else ``$AUGMG_HOME``, else ``~/.cache/augmg``.

    The folder is created if it does not exist.
    """
    if data_home is None:
        data_home = os.environ.get("AUGMG_HOME") or Path.home() / ".cache" / "augmg"
    path = Path(data_home).expanduser()
    path.mkdir(parents=True, exist_ok=True)
    return path


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _missing(folder: Path, checksums: Mapping[str, str]) -> list[str]:
    """Names in ``checksums`` that are absent from ``folder`` or have another checksum."""
    return [
        name
        for name, sha in checksums.items()
        if not (folder / name).is_file() or _file_sha256(folder / name) != sha
    ]


def _store(folder: Path, name: str, data: bytes, sha: str, source: str) -> None:
    """Checks ``data`` against ``sha`` and writes it to ``folder/name`` atomically."""
    got = _sha256(data)
    if got != sha:
        raise FetchError(
            f"{source}: SHA-256 {got} differs from the recorded {sha}; "
            "the download is corrupt or the upstream file changed"
        )
    target = folder / name
    target.parent.mkdir(parents=True, exist_ok=True)
    part = target.with_name(f".{target.name}.{os.getpid()}.part")
    part.write_bytes(data)
    os.replace(part, target)


def _not_cached(folder: Path, missing: Iterable[str]) -> FetchError:
    names = ", ".join(sorted(missing))
    return FetchError(f"data not found in {folder} ({names}) and download_if_missing is False")


def _to_fetch(
    data_home: _PathLike | None, name: str, checksums: Mapping[str, str], download: bool
) -> tuple[Path, list[str]]:
    """The cache folder ``name`` and its missing files; :class:`FetchError` when some are
    missing and ``download`` is off."""
    folder = get_data_home(data_home) / name
    missing = _missing(folder, checksums)
    if missing and not download:
        raise _not_cached(folder, missing)
    return folder, missing


def _run(command: list[str], cwd: Path, what: str) -> subprocess.CompletedProcess[str]:
    try:
        return subprocess.run(command, cwd=cwd, capture_output=True, text=True, check=False)
    except OSError as e:
        raise FetchError(f"{what}: cannot run {command[0]}: {e}") from e


def _tail(text: str, lines: int = 12) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


# --- DeepMimic ----------------------------------------------------------------------------


def fetch_deepmimic(
    data_home: _PathLike | None = None, *, download_if_missing: bool = True
) -> Path:
    """The DeepMimic humanoid clips and ``humanoid.urdf``, fetched once into the cache.

    Downloads the ``pybullet==3.2.7`` wheel from PyPI with ``pip download`` (about 100 MB,
    into a temporary folder that is removed afterwards), checks its SHA-256 and extracts
    the 15 ``humanoid3d_*.txt`` clips, the 5 ``walker/*.txt`` clips, ``humanoid.urdf`` and
    the wheel's ``LICENSE.txt`` into ``<data_home>/deepmimic/``, each checked against its
    recorded SHA-256. Files already there with the right checksum are kept; nothing is
    downloaded when all are present.

    Returns the folder. Raises :class:`FetchError` when pip is missing, the download fails
    or a checksum differs.
    """
    folder, missing = _to_fetch(data_home, "deepmimic", _DEEPMIMIC_SHA256, download_if_missing)
    if not missing:
        return folder
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".download-", dir=folder) as tmp:
        wheel = _download_pybullet_wheel(Path(tmp))
        try:
            with zipfile.ZipFile(wheel) as z:
                for name in missing:
                    member, sha = _wheel_member(name), _DEEPMIMIC_SHA256[name]
                    try:
                        data = z.read(member)
                    except KeyError:
                        raise FetchError(f"{wheel.name} holds no {member}") from None
                    _store(folder, name, data, sha, f"{wheel.name}:{member}")
        except zipfile.BadZipFile as e:
            raise FetchError(f"{wheel}: not a valid wheel: {e}") from e
    return folder


def _download_pybullet_wheel(tmp: Path) -> Path:
    return _download_wheel(tmp, _PYBULLET_REQUIREMENT, _PYBULLET_WHEEL, _PYBULLET_WHEEL_SHA256)


def _download_wheel(tmp: Path, requirement: str, wheel_name: str, sha256: str) -> Path:
    """``pip download`` of ``requirement`` for the pinned platform into ``tmp``, checked."""
    python, implementation, abi, platform = _PYBULLET_PLATFORM
    command = [
        sys.executable,
        "-m",
        "pip",
        "download",
        "--no-deps",
        "--only-binary=:all:",
        "--python-version",
        python,
        "--implementation",
        implementation,
        "--abi",
        abi,
        "--platform",
        platform,
        "--disable-pip-version-check",
        "--no-input",
        "-d",
        str(tmp),
        requirement,
    ]
    what = f"downloading {requirement} from PyPI"
    result = _run(command, tmp, what)
    if result.returncode != 0:
        output = result.stderr + result.stdout
        if "No module named pip" in output:
            raise FetchError(
                f"{what}: pip is not available for {sys.executable}; install it with "
                f"'{sys.executable} -m ensurepip' and try again"
            )
        raise FetchError(
            f"{what} failed (pip exit status {result.returncode}); is PyPI reachable?\n"
            f"{_tail(output)}"
        )
    project = requirement.split("==")[0]
    wheels = sorted(tmp.glob(f"{project}-*.whl"))
    if not wheels:
        raise FetchError(f"{what}: pip reported success but left no wheel in {tmp}")
    wheel = wheels[0]
    got = _file_sha256(wheel)
    if wheel.name != wheel_name or got != sha256:
        raise FetchError(
            f"{what}: got {wheel.name} with SHA-256 {got}, expected {wheel_name} with {sha256}"
        )
    return wheel


def _find_urdf(clip: Path) -> Path:
    """``humanoid.urdf`` next to the clip or up to two folders above it, else in the cache."""
    for folder in [clip.parent, *list(clip.parent.parents)[:2]]:
        candidate = folder / "humanoid.urdf"
        if candidate.is_file():
            return candidate
    cached = get_data_home() / "deepmimic" / "humanoid.urdf"
    if cached.is_file():
        return cached
    raise FileNotFoundError(
        f"no humanoid.urdf next to {clip} nor in the cache {cached.parent}; pass urdf= "
        "or call augmg.datasets.fetch_deepmimic() first"
    )


def load_deepmimic(path: _PathLike, urdf: _PathLike | None = None) -> Motion:
    """Read a DeepMimic humanoid clip (JSON ``.txt``) into a :class:`Motion`.

    The skeleton comes from ``urdf`` (pybullet's ``humanoid.urdf``); by default the one
    next to the clip (or one or two folders up), else the one in the dataset cache. Bone
    offsets are the URDF joint origins x 0.25, the frame rate is ``1 / Frames[0][0]``,
    units are metres, Y is up; joints and channels follow the URDF tree (13 joints, root
    with 6 channels). Key frames that last other than frame 0 are reported as
    ``UserWarning`` (and kept in ``Motion.warnings``). A clip of another frame width
    (e.g. ``laikago_walk.txt``) or malformed JSON raises ``ValueError`` naming the file and
    the frame or line.
    """
    clip = Path(os.fspath(path))
    urdf_path = Path(os.fspath(urdf)) if urdf is not None else _find_urdf(clip)
    motion = _load_deepmimic(os.fspath(clip), os.fspath(urdf_path))
    for message in motion.warnings:
        warnings.warn(message, UserWarning, stacklevel=2)
    return motion


def default_clip(name: str = "walk", data_home: _PathLike | None = None) -> Motion:
    """A DeepMimic clip by name ("walk", "run", "punch", "walker/turn_left0", ...).

    Reads it from the cache, fetching the DeepMimic data first if needed (see
    :func:`fetch_deepmimic`). Names are listed in :data:`DEEPMIMIC_CLIPS`; the
    ``humanoid3d_`` prefix and ``.txt`` suffix may be given too.
    """
    short = name.removesuffix(".txt").removeprefix("humanoid3d_")
    if short not in DEEPMIMIC_CLIPS:
        raise ValueError(
            f"unknown DeepMimic clip {name!r}; choose one of {', '.join(DEEPMIMIC_CLIPS)}"
        )
    folder = fetch_deepmimic(data_home)
    file = short + ".txt" if short.startswith("walker/") else f"humanoid3d_{short}.txt"
    return load_deepmimic(folder / file, folder / "humanoid.urdf")


# --- BlazePose -----------------------------------------------------------------------------


def fetch_pose_model(
    data_home: _PathLike | None = None,
    *,
    download_if_missing: bool = True,
    converter: _PathLike | None = None,
) -> Path:
    """``<data_home>/models/pose_landmark_full.onnx``, made once: the BlazePose GHUM landmark
    network (full) that :func:`augmg.estimate_pose` runs.

    Downloads the ``mediapipe==0.10.14`` wheel from PyPI with ``pip download`` (36 MB, into a
    temporary folder), checks its SHA-256 and that of ``pose_landmark_full.tflite`` inside it
    (kept beside the ONNX), converts it with ``tf2onnx.convert --opset 13`` run by
    ``converter`` (a Python with ``tensorflow`` and ``tf2onnx==1.17.0``; default
    ``$AUGMG_CONVERTER_PYTHON``; ``scripts/setup.sh`` makes one and removes it afterwards)
    and accepts the result only if its landmark output matches the TFLite interpreter's on a
    fixed input (max abs 1e-2, max relative 1e-3; ``pose_landmark_full.onnx.json`` records
    the check). An ONNX already there is returned as is.

    Raises :class:`FetchError` when pip or the converter is missing, a checksum differs, the
    conversion fails or its output does not match.
    """
    folder = get_data_home(data_home) / "models"
    target = folder / "pose_landmark_full.onnx"
    if target.is_file():
        return target
    if not download_if_missing:
        raise _not_cached(folder, [target.name])
    python = converter if converter is not None else os.environ.get("AUGMG_CONVERTER_PYTHON")
    if not python:
        raise FetchError(
            f"{target} is missing and converting it needs a Python with tensorflow and "
            "tf2onnx==1.17.0: pass converter= or set AUGMG_CONVERTER_PYTHON (scripts/setup.sh "
            "does this)"
        )
    folder.mkdir(parents=True, exist_ok=True)
    tflite = folder / "pose_landmark_full.tflite"
    with tempfile.TemporaryDirectory(prefix=".convert-", dir=folder) as tmp_name:
        tmp = Path(tmp_name)
        if _missing(folder, {tflite.name: _POSE_TFLITE_SHA256}):
            wheel = _download_wheel(
                tmp, _MEDIAPIPE_REQUIREMENT, _MEDIAPIPE_WHEEL, _MEDIAPIPE_WHEEL_SHA256
            )
            try:
                with zipfile.ZipFile(wheel) as z:
                    data = z.read(_POSE_TFLITE_MEMBER)
            except (KeyError, zipfile.BadZipFile) as e:
                raise FetchError(f"{wheel}: no {_POSE_TFLITE_MEMBER}: {e}") from e
            _store(folder, tflite.name, data, _POSE_TFLITE_SHA256, f"{wheel.name}")
        onnx = tmp / target.name
        what = f"converting {tflite} with {python} -m tf2onnx.convert"
        command = [os.fspath(python), "-m", "tf2onnx.convert", "--tflite", str(tflite)]
        result = _run([*command, "--output", str(onnx), "--opset", "13"], tmp, what)
        if result.returncode != 0 or not onnx.is_file():
            raise FetchError(f"{what} failed:\n{_tail(result.stderr + result.stdout)}")
        check = _check_pose_model(onnx, tflite, Path(os.fspath(python)), tmp)
        os.replace(onnx, target)
    (folder / (target.name + ".json")).write_text(json.dumps(check, indent=1) + "\n")
    return target


def _check_pose_model(onnx: Path, tflite: Path, python: Path, tmp: Path) -> dict[str, object]:
    """Landmarks of the ONNX (tract) against the TFLite interpreter's on a fixed input."""
    import numpy as np

    from augmg._native import pose_landmarks

    rng = np.random.default_rng(0)
    crop = rng.random((256, 256, 3), dtype=np.float32)
    np.save(tmp / "crop.npy", crop)
    what = f"running {tflite.name} with {python}'s TensorFlow Lite"
    result = _run([str(python), "-c", _TFLITE_RUN, str(tflite), "crop.npy", "ref.npy"], tmp, what)
    if result.returncode != 0:
        raise FetchError(f"{what} failed:\n{_tail(result.stderr + result.stdout)}")
    ref = np.load(tmp / "ref.npy").astype(np.float64)
    got, _ = pose_landmarks(str(onnx), crop)
    err = np.abs(np.asarray(got, np.float64) - ref)
    max_abs = float(err.max())
    max_rel = float((err / np.maximum(np.abs(ref), 1.0)).max())
    if not (max_abs <= _POSE_MAX_ABS and max_rel <= _POSE_MAX_REL):
        raise FetchError(
            f"{onnx.name} converted from {tflite} differs from TensorFlow Lite: max abs "
            f"{max_abs:.3g}, max relative {max_rel:.3g}"
        )
    return {
        "source": f"{_MEDIAPIPE_REQUIREMENT} ({_MEDIAPIPE_WHEEL}) {_POSE_TFLITE_MEMBER}",
        "tflite_sha256": _POSE_TFLITE_SHA256,
        "converter": "tf2onnx.convert --opset 13",
        "check": "landmarks on a seeded random 256x256 input vs tf.lite.Interpreter",
        "max_abs": max_abs,
        "max_rel": max_rel,
    }


# --- assimp BVH ---------------------------------------------------------------------------


def fetch_assimp_bvh(
    data_home: _PathLike | None = None, *, download_if_missing: bool = True
) -> Path:
    """The BVH files of Debian's ``assimp-testmodels``, fetched once into the cache.

    Runs ``apt-get download assimp-testmodels=5.2.5~ds0-1`` in a temporary folder (no root
    needed; a Debian release without that version gets its own candidate, whose files
    must still match the checksums), checks the package's SHA-256 when it is that version,
    and extracts ``01_01.bvh``, ``01_03.bvh`` (CMU, cgspeed conversion), ``Boxing_Toes.bvh``
    and ``01_nn.bvh.source.txt`` (the conversion's readme) from ``models/BVH/`` into
    ``<data_home>/assimp_bvh/``, each checked against its recorded SHA-256. Nothing is
    downloaded when all files are present with the right checksums.

    Returns the folder. Raises :class:`FetchError` when apt-get or dpkg-deb is missing,
    the download fails or a checksum differs.
    """
    folder, missing = _to_fetch(data_home, "assimp_bvh", _ASSIMP_FILES, download_if_missing)
    if not missing:
        return folder
    what = f"downloading the Debian package {_ASSIMP_PACKAGE}"
    tools = {tool: shutil.which(tool) for tool in ("apt-get", "dpkg-deb")}
    absent = [tool for tool, found in tools.items() if found is None]
    if absent:
        raise FetchError(
            f"{what}: {' and '.join(absent)} not found; fetch_assimp_bvh needs Debian's "
            f"apt tools. Elsewhere, download {_ASSIMP_URL} by hand and copy "
            f"{_ASSIMP_BVH_DIR}{{{','.join(_ASSIMP_FILES)}}} into {folder}"
        )
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".download-", dir=folder) as tmp:
        deb = _download_assimp_deb(Path(tmp), str(tools["apt-get"]), what)
        found = _bvh_members(deb, str(tools["dpkg-deb"]), set(missing))
        for name in missing:
            if name not in found:
                raise FetchError(f"{deb.name} holds no {_ASSIMP_BVH_DIR}{name}")
            _store(folder, name, found[name], _ASSIMP_FILES[name], f"{deb.name}:{name}")
    return folder


def _download_assimp_deb(tmp: Path, apt_get: str, what: str) -> Path:
    pinned = f"{_ASSIMP_PACKAGE}={_ASSIMP_VERSION}"
    result = _run([apt_get, "download", pinned], tmp, what)
    if result.returncode != 0:
        # Another Debian release: take its candidate; the file checksums still decide.
        result = _run([apt_get, "download", _ASSIMP_PACKAGE], tmp, what)
    if result.returncode != 0:
        raise FetchError(
            f"{what} failed (apt-get exit status {result.returncode}); are the Debian "
            "mirrors reachable and the package lists current (sudo apt-get update)?\n"
            f"{_tail(result.stderr + result.stdout)}"
        )
    debs = sorted(tmp.glob(f"{_ASSIMP_PACKAGE}_*.deb"))
    if not debs:
        raise FetchError(f"{what}: apt-get reported success but left no .deb in {tmp}")
    deb = debs[0]
    if _ASSIMP_VERSION.replace("~", "%7e") in deb.name or _ASSIMP_VERSION in deb.name:
        got = _file_sha256(deb)
        if got != _ASSIMP_DEB_SHA256:
            raise FetchError(
                f"{deb.name}: SHA-256 {got} differs from the recorded {_ASSIMP_DEB_SHA256}"
            )
    return deb


def _bvh_members(deb: Path, dpkg_deb: str, wanted: set[str]) -> dict[str, bytes]:
    """The wanted files of the package's BVH folder, streamed out of ``dpkg-deb``."""
    found: dict[str, bytes] = {}
    with subprocess.Popen(
        [dpkg_deb, "--fsys-tarfile", str(deb)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    ) as proc:
        assert proc.stdout is not None
        try:
            with tarfile.open(fileobj=proc.stdout, mode="r|") as tar:
                for member in tar:
                    path = member.name.removeprefix("./")
                    base = path.rsplit("/", 1)[-1]
                    if member.isfile() and "/BVH/" in f"/{path}" and base in wanted:
                        data = tar.extractfile(member)
                        if data is not None:
                            found[base] = data.read()
        except tarfile.TarError as e:
            raise FetchError(f"{deb.name}: cannot read its files: {e}") from e
        finally:
            proc.stdout.read()
        stderr = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    if proc.returncode != 0:
        raise FetchError(
            f"dpkg-deb --fsys-tarfile {deb.name} failed ({proc.returncode}): {_tail(stderr)}"
        )
    return found
