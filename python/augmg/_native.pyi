"""Type stubs for the Rust extension module ``augmg._native``."""

from collections.abc import Callable
from os import PathLike
from typing import Any, final

import numpy as np
import numpy.typing as npt

_F64 = npt.NDArray[np.float64]
_EndSite = tuple[int, tuple[float, float, float]]

WORKING_FPS: float
"""The working frame rate every stage decodes and models at (20 fps)."""
WORKING_SIZE: tuple[int, int]
"""The working frame size (width, height) = (160, 120)."""

class BvhError(ValueError):
    """A malformed BVH file; the message names the file and line."""

@final
class Motion:
    """A skeleton animated over frames at a fixed rate (immutable)."""

    @property
    def name(self) -> str: ...
    @property
    def fps(self) -> float: ...
    @property
    def frame_count(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def parents(self) -> list[int]: ...
    @property
    def warnings(self) -> list[str]: ...
    def __len__(self) -> int: ...
    def offsets(self) -> _F64:
        """Rest offsets from the parent, (J, 3)."""
    def end_sites(self) -> list[_EndSite]:
        """End sites as (joint index, offset) pairs."""
    def channels(self) -> list[list[str]]:
        """BVH channel names per joint."""
    def local_translations(self) -> _F64:
        """Translation from the parent (offset + position channels), (F, J, 3)."""
    def local_rotations(self) -> _F64:
        """Unit quaternions (w, x, y, z) local to the parent, (F, J, 4)."""
    def world_positions(self) -> _F64:
        """World joint positions, (F, J, 3), in the motion's own axes and units."""
    def world_rotations(self) -> _F64:
        """World joint rotations (w, x, y, z), (F, J, 4)."""
    def rest_height(self) -> float:
        """Extent of the rest pose (joints and end sites) along Y."""
    def resample(self, fps: float) -> Motion:
        """The motion at another frame rate (lerp translations, slerp rotations)."""
    def looped(self, cycles: int, last_is_first: bool = True) -> Motion:
        """The clip played ``cycles`` times, each cycle placed where the last ended."""
    def slice(self, start: int, end: int) -> Motion:
        """Frames start..end as a new motion."""
    def converted(self, basis: _F64, scale: float) -> Motion:
        """Other axes and units: p -> scale * basis @ p, R -> basis R basis^T."""
    def to_bvh(self, path: str | PathLike[str]) -> None:
        """Write the motion as BVH."""
    @staticmethod
    def from_arrays(
        joint_names: list[str],
        parents: list[int],
        offsets: _F64,
        local_translations: _F64,
        local_rotations: _F64,
        fps: float,
        name: str = "",
        channels: list[list[str]] | None = None,
        end_sites: list[_EndSite] | None = None,
    ) -> Motion:
        """Build a motion from arrays (see the Motion docs for shapes)."""

def load_bvh(path: str | PathLike[str]) -> Motion: ...
def load_deepmimic(path: str | PathLike[str], urdf: str | PathLike[str]) -> Motion: ...

RETARGET_ROLES: list[str]

def retarget_roles(
    motion: Motion, overrides: dict[str, str] | None = None
) -> list[tuple[str, str | None]]: ...

@final
class Retarget:
    def __new__(
        cls,
        source: Motion,
        target: Motion,
        source_map: dict[str, str] | None = None,
        target_map: dict[str, str] | None = None,
        reference_frame: int | None = None,
    ) -> Retarget: ...
    def apply(self, motion: Motion, foot_lock: bool = True) -> Motion: ...
    def mapping(self) -> list[tuple[str, str]]: ...
    @property
    def scale(self) -> float: ...

class Cancelled(Exception):
    """A long computation stopped because its Progress was cancelled."""

@final
class Progress:
    """Progress of a long computation; ``cancel()`` stops it."""

    def __init__(self) -> None: ...
    @property
    def fraction(self) -> float: ...
    @property
    def cancelled(self) -> bool: ...
    def cancel(self) -> None: ...
    def add_work(self, units: int) -> None:
        """Adds ``units`` of work to the total (work driven from Python)."""
    def advance(self, units: int) -> None:
        """Marks ``units`` of that work done."""

def graph_build_plan(
    clips: list[Motion],
    labels: list[list[str]],
    window: int = 10,
    fps: float = 30.0,
    weights: list[float] | None = None,
    min_self_gap: int | None = None,
) -> tuple[bytes, int]:
    """A build split into parts: (plan bytes, number of parts)."""

def graph_build_part(plan: bytes, clip: int) -> bytes:
    """Part ``clip`` of a planned build, as bytes."""

def graph_select(
    clips: list[Motion],
    labels: list[list[str]],
    window: int = 10,
    threshold: float | str | None = None,
    fps: float = 30.0,
    weights: list[float] | None = None,
    pair_thresholds: dict[tuple[str, str], float | str] | None = None,
    min_self_gap: int | None = None,
    progress: Progress | None = None,
    candidates: str | None = None,
    per_window: int | None = None,
) -> tuple[list[tuple[int, int, int, int, float]], float]:
    """The transitions a build keeps before pruning, and the threshold's value."""

def distance_matrix(
    a: Motion, b: Motion, window: int = 10, weights: list[float] | None = None
) -> _F64: ...

@final
class AugmentCandidate:
    """A two-part transition A -> w -> B (immutable): a search candidate (``id`` None) or an
    augmented transition of a graph. With window k, the first blend mixes A frames
    i-k+1..i with w frames z0-k..z0-1, w plays z0..z2-1 (through the reference z), the
    second blend mixes w frames z2..z2+k-1 with B frames j..j+k-1. Frames index the graph's
    resampled clips."""

    @property
    def id(self) -> int | None: ...
    @property
    def from_label(self) -> str: ...
    @property
    def to_label(self) -> str: ...
    @property
    def reference(self) -> tuple[int, int]:
        """(clip, z): the reference point w_z."""
    @property
    def enter(self) -> tuple[int, int]:
        """(clip, z0): enhancement node where the path is fully in w."""
    @property
    def leave(self) -> tuple[int, int]:
        """(clip, z2): enhancement node where the path starts leaving w."""
    @property
    def departure(self) -> tuple[int, int]:
        """(clip_a, i): the A frame the first distance entry ends on."""
    @property
    def arrival(self) -> tuple[int, int]:
        """(clip_b, j): the B frame the second distance entry starts on."""
    @property
    def costs(self) -> dict[str, float]:
        """enter = D(A_i -> w_z0), leave = D(w_z2 -> B_j), responsiveness, match_cost
        (the 2D match cost), total (the enhanced distance)."""
    @property
    def total(self) -> float: ...
    @property
    def frames(self) -> int:
        """Frames the transition plays: 2k + z2 - z0."""
    @property
    def reference_offset(self) -> int:
        """Frame of the transition (from its first) that plays the reference pose: k + z - z0."""

@final
class MotionGraph:
    @staticmethod
    def build(
        clips: list[Motion],
        labels: list[list[str]],
        window: int = 10,
        threshold: float | str | None = None,
        fps: float = 30.0,
        weights: list[float] | None = None,
        pair_thresholds: dict[tuple[str, str], float | str] | None = None,
        min_self_gap: int | None = None,
        progress: Progress | None = None,
        candidates: str | None = None,
        per_window: int | None = None,
    ) -> MotionGraph: ...
    @staticmethod
    def from_parts(
        plan: bytes,
        parts: list[bytes],
        window: int = 10,
        threshold: float | str | None = None,
        weights: list[float] | None = None,
        pair_thresholds: dict[tuple[str, str], float | str] | None = None,
        min_self_gap: int | None = None,
        per_window: int | None = None,
    ) -> MotionGraph: ...
    def transitions(self) -> list[tuple[int, int, int, int, float]]: ...
    def transition_quality(self) -> list[dict[str, float]]: ...
    def walk(
        self,
        segments: list[tuple[str, float]],
        seed: int = 0,
        mismatch_cost: float = 1.0,
        transition_cost: float = 0.5,
        augmented: str = "cost",
        foot_lock: bool = True,
    ) -> dict[str, Any]:
        """``augmented``: "cost" (an augmented edge costs like its two blends), "prefer"
        (no transition cost) or "force" (plain edges making an A -> B change that an
        augmented transition makes are removed)."""
    def augment_candidates(
        self,
        names: list[str],
        xy: npt.NDArray[np.float64],
        scores: npt.NDArray[np.float64],
        from_label: str,
        to_label: str,
        viewpoint: str | None = None,
        camera: npt.NDArray[np.float64] | None = None,
        candidates: int = 10,
        max_enter: int = 15,
        max_leave: int = 15,
        responsiveness: float = 0.5,
        match_weight: float = 2.0,
        format: str | None = None,
        z: npt.NDArray[np.float64] | None = None,
        mapping: dict[str, str] | None = None,
        length_weight: float = 0.25,
        from_frames: tuple[int, int, int] | None = None,
        to_frames: tuple[int, int, int] | None = None,
        context: list[tuple[float, list[str], _F64, _F64, str | None, _F64 | None]] = ...,
    ) -> list[AugmentCandidate]:
        """Reference points from the 2D match, scored by the enhanced distance (offsets in
        frames); cheapest total first. See ``augmg.MotionGraph.augment_candidates``."""
    def enhanced_candidates(
        self,
        references: list[tuple[int, int, float]],
        from_label: str,
        to_label: str,
        max_enter: int = 15,
        max_leave: int = 15,
        responsiveness: float = 0.5,
        match_weight: float = 2.0,
        from_frames: tuple[int, int, int] | None = None,
        to_frames: tuple[int, int, int] | None = None,
    ) -> list[AugmentCandidate]:
        """The enhanced distance for given references [(clip, frame, match_cost)]."""
    def add_augmented(self, candidate: AugmentCandidate) -> int:
        """Adds a candidate in place; returns its id (ids are never reused)."""
    def augmented(self) -> list[AugmentCandidate]:
        """Augmented transitions with their ids, in the order added."""
    def discard_augmented(self, id: int) -> None:
        """Removes augmented transition ``id`` (ValueError if there is none)."""
    def candidate_clip(self, candidate: AugmentCandidate, lead: int = 10) -> tuple[Motion, int]:
        """The candidate played with ``lead`` frames of A before and B after, and the frame
        where its first blend starts."""
    def augmented_clip(self, id: int, lead: int = 10) -> tuple[Motion, int]:
        """``candidate_clip`` of augmented transition ``id``."""
    def transition_clip(self, index: int, lead: int = 10) -> tuple[Motion, int]:
        """Plain transition ``index`` with ``lead`` frames around it, and its blend start."""
    def cheapest_transition(self, from_label: str, to_label: str) -> int | None:
        """Index of the cheapest plain transition with this label pair, if any."""
    def candidate_quality(self, candidate: AugmentCandidate) -> dict[str, float]:
        """distance (enhanced total), foot_skate, contact_frames, root_velocity_jump."""
    def random_walk(
        self, seconds: float, seed: int = 0, foot_lock: bool = True
    ) -> dict[str, Any]: ...
    def summary(self) -> dict[str, Any]: ...
    def histogram(self) -> tuple[list[float], list[int], list[int]]: ...
    @property
    def labels(self) -> list[str]: ...
    @property
    def clip_names(self) -> list[str]: ...
    @property
    def fps(self) -> float: ...
    @property
    def window(self) -> int: ...
    @property
    def weights(self) -> list[float]: ...
    def clip(self, index: int) -> Motion: ...
    def clip_labels(self, index: int) -> list[str]: ...
    def to_dot(self) -> str: ...
    def save(self, path: str | PathLike[str]) -> None: ...
    @staticmethod
    def load(path: str | PathLike[str]) -> MotionGraph: ...

# --- video (rust/augmg-py/src/video.rs) ---

class VideoError(ValueError):
    """A video or image sequence that cannot be decoded; the message names the file and frame."""

def load_video(
    path: str | PathLike[str],
    size: tuple[int, int] | None = ...,
    fps: float | None = ...,
    gray: bool = True,
    fit: str = "letterbox",
    sequence_fps: float = 25.0,
    backend: str = "auto",
    decoder: Callable[[str, int], Any] | None = None,
) -> tuple[npt.NDArray[np.uint8], dict[str, Any]]:
    """Frames (F, H, W) or (F, H, W, 3) uint8 and a dict of facts (fps, source, placement);
    with ``backend="external"``, ``decoder(path, channels)`` opens containers (see
    ``augmg._pyav.Stream``)."""

def video_frames_rgb(
    path: str | PathLike[str],
    indices: list[int],
    backend: str = "auto",
    decoder: Callable[[str, int], Any] | None = None,
) -> npt.NDArray[np.uint8]:
    """Frames at native size as RGB, (K, H, W, 3) uint8."""

def video_backends() -> dict[str, Any]:
    """Which container decoders this build has."""

# --- PNG files (rust/augmg-py/src/images.rs) ---

def read_png(path: str | PathLike[str]) -> npt.NDArray[np.uint8]:
    """A PNG as (H, W, 3) uint8 RGB (alpha dropped, gray expanded)."""

def write_png(path: str | PathLike[str], pixels: npt.NDArray[np.uint8]) -> None:
    """Writes (H, W, 3) or (H, W, 4) uint8 as an 8-bit RGB or RGBA PNG (filter type 0 on every
    row, one IDAT chunk)."""

# --- features (rust/augmg-py/src/features.rs) ---

_U8 = npt.NDArray[np.uint8]
_U32 = npt.NDArray[np.uint32]
_F32 = npt.NDArray[np.float32]

def silhouette(
    a: _U8, b: _U8, threshold: int = 15, open_radius: int = 1, close_radius: int = 1
) -> _U8:
    """Binary silhouette (1 = moving) of two (H, W) frames by thresholded differencing."""

def person_view(
    frames: _U8,
    size: int = 112,
    margin: float = 1.25,
    appearance: str = "silhouette",
    threshold: int = 20,
) -> tuple[_U8, _F32]:
    """The performer found and followed in gray frames (F, H, W): the (F, size, size)
    person-centred view and the box per frame (F, 4: centre x, centre y, width, height)."""

def optical_flow(
    a: _F32,
    b: _F32,
    levels: int = 3,
    window_radius: int = 2,
    iterations: int = 5,
    regularization: float = 0.01,
    presmooth: bool = True,
) -> _F32:
    """Dense flow (H, W, 2) as (dx, dy) from frame a to frame b (pyramidal Lucas-Kanade)."""

def salient_points(
    magnitude: _F32,
    mask: _U8,
    t: int = 0,
    count: int = 10,
    min_distance: float = 6.0,
    min_magnitude: float = 0.25,
) -> tuple[_U32, _F32]:
    """Top-count masked pixels by magnitude, kept apart: points (N, 3) as (t, y, x), magnitudes."""

def sift3d(
    volume: _F32,
    points: npt.NDArray[np.int64],
    radius: int = 8,
    sigma: float | None = None,
    theta_bins: int = 8,
    phi_bins: int = 4,
    grid: int = 2,
    reorient: bool = True,
    clip: float | None = None,
) -> _F32:
    """3D SIFT descriptors (N, grid^3 * theta_bins * phi_bins) of (t, y, x) points in (T, H, W)."""

def extract_features(
    frames: _U8,
    threshold: int = 15,
    open_radius: int = 1,
    close_radius: int = 1,
    central_difference: bool = False,
    flow_levels: int = 3,
    flow_window_radius: int = 2,
    flow_iterations: int = 5,
    flow_regularization: float = 0.01,
    count: int = 10,
    min_distance: float = 6.0,
    min_magnitude: float = 0.25,
    radius: int = 8,
    sigma: float | None = None,
    theta_bins: int = 8,
    phi_bins: int = 4,
    grid: int = 2,
    reorient: bool = True,
    clip: float | None = None,
) -> tuple[_U32, _F32, _F32]:
    """Feature pass over (T, H, W) frames: points (N, 3) (t, y, x), descriptors, magnitudes."""

def word_histograms(
    frames: _U32, words: _U32, n_frames: int, vocab_size: int, window: int = 2
) -> _F32:
    """Word counts over frames n-window..n+window for every frame, (n_frames, vocab_size)."""

@final
class Vocabulary:
    """A hierarchical k-means vocabulary tree; words are its leaves."""

    @staticmethod
    def train(
        data: _F32,
        branching: int = 10,
        depth: int = 3,
        seed: int = 0,
        max_iter: int = 100,
        tol: float = 1e-4,
        n_init: int = 1,
    ) -> Vocabulary: ...
    def words(self, data: _F32) -> _U32:
        """Word of each descriptor row, by descending the tree."""
    def inertia(self, data: _F32) -> float:
        """Sum of squared distances of descriptors to their words' centres."""
    @property
    def centers(self) -> _F32: ...
    @property
    def dim(self) -> int: ...
    def __len__(self) -> int: ...
    def to_bytes(self) -> bytes: ...
    @staticmethod
    def from_bytes(data: bytes) -> Vocabulary: ...
    def save(self, path: str | PathLike[str]) -> None: ...
    @staticmethod
    def load(path: str | PathLike[str]) -> Vocabulary: ...

@final
class WordGrouping:
    """Related words from word co-occurrence; makes grouping histograms."""

    @staticmethod
    def fit(histograms: _F32, threshold: float = 0.9) -> WordGrouping: ...
    def transform(self, histograms: _F32) -> _F32:
        """Each word's count plus the counts of its related words."""
    @property
    def related(self) -> list[list[int]]: ...
    @property
    def threshold(self) -> float: ...
    def to_bytes(self) -> bytes: ...
    @staticmethod
    def from_bytes(data: bytes) -> WordGrouping: ...

# --- learning (rust/augmg-py/src/learn.rs) ---

def kmeans(
    data: _F32, k: int, seed: int = 0, max_iter: int = 300, tol: float = 1e-4, n_init: int = 1
) -> tuple[_F32, _U32, float, int]:
    """Flat k-means: (centers, labels, inertia, iterations)."""

def smooth_labels(labels: _U32, window: int = ...) -> _U32:
    """Majority vote of per-frame labels over a window."""

@final
class Pca:
    """Principal component analysis."""

    @staticmethod
    def fit(data: _F32, n_components: int | None = None, variance: float = 0.95) -> Pca: ...
    def transform(self, data: _F32) -> _F32: ...
    @property
    def components(self) -> _F64: ...
    @property
    def explained_variance(self) -> _F64: ...
    @property
    def explained_variance_ratio(self) -> _F64: ...
    @property
    def mean(self) -> _F64: ...
    def to_bytes(self) -> bytes: ...
    @staticmethod
    def from_bytes(data: bytes) -> Pca: ...

@final
class Svm:
    """Multi-class RBF SVM: 'ova_ovo' (thesis), 'ovo' (as scikit-learn SVC) or 'ova'."""

    @staticmethod
    def train(
        x: _F32,
        y: _U32,
        c: float = 1.0,
        gamma: float | str | None = None,
        strategy: str = "ova_ovo",
        tol: float = 1e-3,
        cache_mb: int = 200,
    ) -> Svm: ...
    def predict(self, x: _F32) -> _U32: ...
    def predict_scores(self, x: _F32) -> tuple[_U32, _F64]:
        """Labels and (N, classes) scores: one-vs-all decision values (votes for 'ovo')."""
    @property
    def classes(self) -> list[int]: ...
    @property
    def gamma(self) -> float: ...
    @property
    def strategy(self) -> str: ...
    @property
    def support_vector_count(self) -> int: ...
    def to_bytes(self) -> bytes: ...
    @staticmethod
    def from_bytes(data: bytes) -> Svm: ...
    def save(self, path: str | PathLike[str]) -> None: ...
    @staticmethod
    def load(path: str | PathLike[str]) -> Svm: ...

# --- pose (rust/augmg-py/src/pose.rs) -------------------------------------------------------

_Box = tuple[float, float, float, float]

BODY_JOINTS: tuple[str, ...]
"""The 15 joints of the 10-part body model."""
BODY_EXTRAS: tuple[str, ...]
"""Optional extra body joints."""
BODY_PARTS: tuple[tuple[str, str, str], ...]
"""The 10 parts as (name, proximal joint, distal joint)."""
VIEWPOINTS: tuple[str, ...]
"""Viewpoint classes: front, back, left, right."""

def look_at(
    eye: tuple[float, float, float],
    target: tuple[float, float, float],
    focal: float,
    size: tuple[float, float],
    up: tuple[float, float, float] = ...,
) -> _F64:
    """A 3x4 pinhole projection looking from eye at target (image y down)."""

def project(camera: _F64, points: _F64) -> _F64:
    """World points (N, 3) to pixels (N, 2); points behind the camera are NaN."""

def pose_model_load(path: str | PathLike[str]) -> None:
    """Loads and optimises a BlazePose landmark model once (cached per path)."""

def pose_landmarks(
    path: str | PathLike[str], crop: npt.NDArray[np.float32]
) -> tuple[npt.NDArray[np.float32], float]:
    """Identity (195,) and the person presence for a (256, 256, 3) RGB 0..1 crop."""

def estimate_pose(
    model: str | PathLike[str],
    image: npt.NDArray[np.uint8],
    box: _Box | None = None,
    refine_passes: int = 2,
    box_scale: float = 1.25,
) -> dict[str, Any]:
    """Keypoints dict plus crop, passes, chosen and box."""

def motion_box(
    prev: npt.NDArray[np.uint8],
    cur: npt.NDArray[np.uint8],
    next: npt.NDArray[np.uint8],
    threshold: int = 12,
    dilate: int = 3,
    min_fraction: float = 0.0005,
) -> _Box | None: ...
def read_keypoints(
    path: str | PathLike[str],
    format: str | None = None,
    image_size: tuple[int, int] | None = None,
) -> list[dict[str, Any]]: ...
def body_keypoints(
    names: list[str],
    xy: _F64,
    scores: _F64,
    format: str | None = None,
    overrides: dict[str, str] | None = None,
    z: _F64 | None = None,
    presence: _F64 | None = None,
) -> dict[str, Any]: ...
def estimate_viewpoint(
    names: list[str],
    xy: _F64,
    scores: _F64,
    format: str | None = None,
    z: _F64 | None = None,
) -> dict[str, Any]: ...
def body_positions(motion: Motion, mapping: dict[str, str] | None = None) -> tuple[list[str], _F64]:
    """Body-model joint names and world positions (F, J, 3), end sites included."""

def match_pose(
    names: list[str],
    xy: _F64,
    scores: _F64,
    clips: list[Motion],
    viewpoint: str | None = None,
    camera: _F64 | None = None,
    top: int = 10,
    format: str | None = None,
    z: _F64 | None = None,
    mapping: dict[str, str] | None = None,
    length_weight: float = 0.25,
    context: list[tuple[float, list[str], _F64, _F64, str | None, _F64 | None]] = ...,
    yaw_step: float = 15.0,
    pitches: list[float] = ...,
    swap_sides: bool = True,
    swap_penalty: float = 0.01,
    part_cap: float = 2.0,
    cost: str = "positions",
    position_cap: float = 0.3,
    place_weight: float = 0.1,
    motion_weight: float = 0.3,
) -> list[tuple[int, int, float, float, float, bool]]:
    """[(clip index, frame, cost, yaw, pitch, swapped)] of the best-matching projected mocap
    frames (a search over cameras when neither viewpoint nor camera is given)."""

# --- behaviour model (rust/augmg-py/src/behaviour.rs) ---

@final
class Hmm:
    """Discrete HMM: scaled forward-backward, Baum-Welch, log-space Viterbi, sampling."""

    def __new__(cls, startprob: _F64, transmat: _F64, emissionprob: _F64) -> Hmm: ...
    def fit(
        self,
        sequences: list[Any],
        n_iter: int = 10,
        tol: float = 1e-2,
        params: str = "ste",
    ) -> Hmm:
        """Baum-Welch from this model over integer sequences; returns the fitted model."""
    def log_likelihood(self, sequences: list[Any]) -> float: ...
    def viterbi(self, sequence: Any) -> tuple[float, npt.NDArray[np.int64]]: ...
    def posteriors(self, sequence: Any) -> _F64: ...
    def sample(
        self, n: int, seed: int = 0
    ) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]: ...
    @property
    def startprob(self) -> _F64: ...
    @property
    def transmat(self) -> _F64: ...
    @property
    def emissionprob(self) -> _F64: ...
    @property
    def history(self) -> list[float]: ...
    @property
    def converged(self) -> bool: ...

@final
class BehaviourModel:
    """Explicit-duration HSMM over actions (see augmg.behaviour)."""

    @staticmethod
    def fit(
        sequences: list[list[str]],
        confusion: dict[str, dict[str, float]] | None = None,
        fps: float = ...,
        max_seconds: float = 10.0,
        max_iter: int = 300,
        tol: float = 1e-6,
        labels: list[str] | None = None,
        min_seconds: float = 0.5,
        readings: tuple[dict[str, dict[str, float]], dict[str, dict[str, float]]] | None = None,
    ) -> BehaviourModel: ...
    @property
    def labels(self) -> list[str]: ...
    @property
    def observed(self) -> list[str]: ...
    @property
    def fps(self) -> float: ...
    @property
    def plain(self) -> bool: ...
    @property
    def iterations(self) -> int: ...
    @property
    def converged(self) -> bool: ...
    @property
    def history(self) -> list[float]: ...
    def transition_matrix(self) -> _F64: ...
    def start_probabilities(self) -> _F64: ...
    def durations(self) -> _F64: ...
    def mean_durations(self) -> _F64: ...
    def emission_matrix(self) -> _F64: ...
    def sample(
        self, start: str | None = None, seconds: float = 30.0, seed: int = 0
    ) -> list[tuple[str, int]]: ...
    def decode(self, labels: list[str]) -> list[str]: ...
    def log_likelihood(self, sequences: list[list[str]]) -> float: ...
    def to_json(self) -> str: ...
    @staticmethod
    def from_json(text: str) -> BehaviourModel: ...
    def save(self, path: str | PathLike[str]) -> None: ...
    @staticmethod
    def load(path: str | PathLike[str]) -> BehaviourModel: ...

def confusion_counts(
    classes: int, truth: list[int | None], predicted: list[int]
) -> npt.NDArray[np.uint64]:
    """(classes, classes) counts of true (None: skipped) against predicted class indices."""

@final
class ActionRecognizer:
    """A trained frame-wise action recogniser (thesis ch. 4)."""

    @staticmethod
    def train(
        videos: list[npt.NDArray[np.uint8]],
        labels: list[list[str | None]],
        params: dict[str, Any] | None = None,
        progress: Progress | None = None,
    ) -> ActionRecognizer: ...
    def predict(
        self, video: npt.NDArray[np.uint8]
    ) -> tuple[npt.NDArray[np.uint32], npt.NDArray[np.uint32], npt.NDArray[np.float64]]: ...
    def evaluate(
        self,
        videos: list[npt.NDArray[np.uint8]],
        labels: list[list[str | None]],
        progress: Progress | None = None,
    ) -> tuple[npt.NDArray[np.uint64], npt.NDArray[np.uint64]]: ...
    def features(self, video: npt.NDArray[np.uint8]) -> npt.NDArray[np.float32]: ...
    @property
    def labels(self) -> list[str]: ...
    @property
    def fps(self) -> float: ...
    @property
    def size(self) -> tuple[int, int]: ...
    @property
    def vocabulary_size(self) -> int: ...
    @property
    def feature_dim(self) -> int: ...
    @property
    def support_vector_count(self) -> int: ...
    @property
    def grouping_pairs(self) -> int: ...
    def to_bytes(self) -> bytes: ...
    @staticmethod
    def from_bytes(data: bytes) -> ActionRecognizer: ...
    def save(self, path: str) -> None: ...
    @staticmethod
    def load(path: str) -> ActionRecognizer: ...

TRACK_JOINTS: list[str]

def estimate_joint_track_rgb(
    model: str,
    frames: npt.NDArray[np.uint8],
    boxes: npt.NDArray[np.float64],
    refine_passes: int = 2,
    box_scale: float = 1.25,
    progress: Progress | None = None,
) -> npt.NDArray[np.float64]: ...

@final
class PoseRecognizer:
    """A trained pose recogniser: actions from 2D joint tracks."""

    @staticmethod
    def train(
        tracks: list[npt.NDArray[np.float64]],
        labels: list[list[str | None]],
        params: dict[str, Any] | None = None,
        progress: Progress | None = None,
    ) -> PoseRecognizer: ...
    @staticmethod
    def train_mocap(
        motions: list[Motion],
        labels: list[list[str | None]],
        params: dict[str, Any] | None = None,
        progress: Progress | None = None,
    ) -> PoseRecognizer: ...
    @staticmethod
    def mocap_tracks(
        motions: list[Motion],
        labels: list[list[str | None]],
        params: dict[str, Any] | None = None,
    ) -> tuple[list[npt.NDArray[np.float64]], list[list[str | None]]]: ...
    def predict(
        self, track: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.uint32], npt.NDArray[np.uint32], npt.NDArray[np.float64]]: ...
    def evaluate(
        self,
        tracks: list[npt.NDArray[np.float64]],
        labels: list[list[str | None]],
        progress: Progress | None = None,
    ) -> tuple[npt.NDArray[np.uint64], npt.NDArray[np.uint64]]: ...
    def features(self, track: npt.NDArray[np.float64]) -> npt.NDArray[np.float32]: ...
    @property
    def labels(self) -> list[str]: ...
    @property
    def fps(self) -> float: ...
    @property
    def feature_dim(self) -> int: ...
    @property
    def support_vector_count(self) -> int: ...
    @property
    def offsets(self) -> list[int]: ...
    def to_bytes(self) -> bytes: ...
    @staticmethod
    def from_bytes(data: bytes) -> PoseRecognizer: ...
    def save(self, path: str) -> None: ...
    @staticmethod
    def load(path: str) -> PoseRecognizer: ...
