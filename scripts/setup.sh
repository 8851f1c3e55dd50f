#!/usr/bin/env bash
# Sets up everything AugMG needs on Debian 12, from scratch or incrementally:
#   1. Debian packages (bpy's headless X/GL/EGL libraries, FFmpeg and clang for the Rust core)
#   2. .venv (bpy 5.0.1 + tools), .venv-bpy45 (bpy 4.5 LTS) and .venv-bpy53 (bpy 5.3, Python
#      3.13), each from scripts/requirements-*.txt
#   3. the augmg wheels (maturin --zig, abi3-py311) for linux-x64 (manylinux_2_28, installed into
#      every venv), windows-x64, macos-arm64 and macos-x64
#   4. the BlazePose landmark model in ~/.cache/augmg/models (once: mediapipe wheel -> tf2onnx)
#   5. the Blender extension zips, one per platform (scripts/build_extension.sh)
# Safe to re-run: each step skips what is already in place.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

now() { date +%s; }
T0=$(now)
log() { printf '\n[setup +%ds] %s\n' "$(($(now) - T0))" "$*"; }

# --- 1. Debian packages -------------------------------------------------------------------
# bpy (5.0 and 4.5) links or dlopens these; a minimal Debian 12 lacks most of them.
# Derived from `ldd` over bpy/__init__.so and every .so under bpy/ (X11, GLVND, SM/ICE/Xt for
# USD/MaterialX), plus the names bpy dlopens (`strings bpy/__init__.so`: EGL, GLES, Wayland,
# libdecor), plus Mesa's EGL/DRI drivers for headless Workbench/EEVEE rendering.
APT_BPY=(
  libx11-6 libxext6 libxi6 libxfixes3 libxrender1 libxxf86vm1 libxt6 libsm6 libice6
  libxkbcommon0 libxkbcommon-x11-0
  libgl1 libglx0 libglx-mesa0 libopengl0 libegl1 libgles2 libegl-mesa0 libgl1-mesa-dri libgbm1
  libwayland-client0 libwayland-cursor0 libwayland-egl1 libdecor-0-0
  libgomp1
)
# Rust core: ffmpeg-next (bindgen needs libclang) against the system FFmpeg.
APT_BUILD=(
  pkg-config clang libclang-dev
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev libswresample-dev ffmpeg
)
APT_ALL=("${APT_BPY[@]}" "${APT_BUILD[@]}")

PY311=""
if python3.11 -c "import venv, ensurepip" >/dev/null 2>&1; then PY311="$(command -v python3.11)"; fi
if [[ -z "$PY311" ]]; then
  # Debian 12's own Python is 3.11.
  APT_ALL+=(python3.11 python3.11-venv)
fi

missing=()
for p in "${APT_ALL[@]}"; do
  status="$(dpkg -s "$p" 2>/dev/null || true)"
  [[ "$status" == *"Status: install ok installed"* ]] || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""
  if [[ "$(id -u)" != 0 ]]; then SUDO="sudo"; fi
  log "installing Debian packages: ${missing[*]}"
  $SUDO apt-get update -q
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  log "Debian packages: all ${#APT_ALL[@]} present"
fi
if [[ -z "$PY311" ]]; then PY311=/usr/bin/python3.11; fi

# --- Rust toolchain -----------------------------------------------------------------------
if ! command -v cargo >/dev/null; then
  echo "[setup] error: cargo not found; install a Rust toolchain (rustup) first" >&2
  exit 1
fi
if ! cargo clippy --version >/dev/null 2>&1 || ! cargo fmt --version >/dev/null 2>&1; then
  log "adding rustup components clippy, rustfmt"
  rustup component add clippy rustfmt \
    || echo "[setup] warning: 'rustup component add clippy rustfmt' failed; lint steps may fail" >&2
fi
# The cross wheels' Rust standard libraries (step 3); zig is their C toolchain and linker.
CROSS_TARGETS=(x86_64-pc-windows-gnu aarch64-apple-darwin x86_64-apple-darwin)
installed_targets="$(rustup target list --installed)"
missing_targets=()
for t in "${CROSS_TARGETS[@]}"; do
  grep -qx "$t" <<<"$installed_targets" || missing_targets+=("$t")
done
if ((${#missing_targets[@]})); then
  log "adding rustup targets ${missing_targets[*]}"
  rustup target add "${missing_targets[@]}"
fi

# --- 2. Python venvs ----------------------------------------------------------------------
# make_venv DIR REQUIREMENTS [PYTHON]: create DIR with PYTHON (default Python 3.11) if missing or
# of another version, then pip-install REQUIREMENTS unless DIR/.augmg-stamp already holds the
# hash of that file.
make_venv() {
  local dir="$1" req="$2" py="${3:-$PY311}" stamp="$1/.augmg-stamp" want version
  want="$(sha256sum <"$req" | cut -d" " -f1)"
  version="$("$py" -c 'import sys; print(*sys.version_info[:2], sep=".")')"
  if [[ -x "$dir/bin/python" ]] && ! "$dir/bin/python" -c "import sys; assert '%d.%d' % sys.version_info[:2] == '$version'" 2>/dev/null; then
    log "$dir is broken or not Python $version: recreating"
    rm -rf "$dir"
  fi
  if [[ ! -x "$dir/bin/python" ]]; then
    log "creating $dir with $py"
    "$py" -m venv "$dir"
  fi
  if [[ -f "$stamp" && "$(cat "$stamp")" == "$want" ]]; then
    log "$dir: requirements up to date ($req)"
    return
  fi
  log "$dir: installing $req"
  "$dir/bin/python" -m pip install -q --disable-pip-version-check -r "$req"
  echo "$want" >"$stamp"
}
make_venv .venv scripts/requirements-dev.txt
make_venv .venv-bpy45 scripts/requirements-bpy45.txt
# bpy 5.3 needs Python 3.13: Debian 12 has none, the machine image has one under pyenv.
PY313=""
for candidate in "$(command -v python3.13 || true)" "$HOME"/.pyenv/versions/3.13*/bin/python3.13; do
  if [[ -x "$candidate" ]] && "$candidate" -c "import venv, ensurepip" >/dev/null 2>&1; then
    PY313="$candidate"
    break
  fi
done
venvs=(.venv .venv-bpy45)
if [[ -n "$PY313" ]]; then
  make_venv .venv-bpy53 scripts/requirements-bpy53.txt "$PY313"
  venvs+=(.venv-bpy53)
else
  echo "[setup] WARNING: no Python 3.13 found: the bpy 5.3 venv (.venv-bpy53) is not made" >&2
fi

# --- 3. Wheels -----------------------------------------------------------------------------
# --zig links against an old glibc so the wheel really is manylinux_2_28 (plain
# `--compatibility manylinux_2_28` fails on this glibc); zig comes from the ziglang pip package.
# The same zig cross-links the abi3 wheels for Windows (x86_64-pc-windows-gnu: imports only
# python3.dll, the UCRT and system DLLs) and macOS (arm64, x86_64: only libSystem, libiconv,
# libcharset; no SDK). Like the Linux wheel they have no linked FFmpeg (augmg-py's `ffmpeg`
# feature is off). All share Cargo's target dir (target/<triple>/<profile>), so a re-run only
# rebuilds what changed. scripts/check_wheels.py checks each wheel's binary and import table.
export PATH="$ROOT/.venv/bin:$PATH"
# AUGMG_WHEEL_PROFILE: the Cargo profile of the wheels: `ci` (the default: optimised like
# release, without link-time optimisation) or `release` (thin LTO, for publishing).
profile="${AUGMG_WHEEL_PROFILE:-ci}"
mkdir -p dist
rm -f dist/augmg-*.whl
log "building wheel linux-x64 (maturin --profile $profile --zig)"
maturin build --profile "$profile" --zig -o dist --interpreter "$ROOT/.venv/bin/python"
# Windows: with --zig, maturin (1.16) writes target/maturin/<module-name>.def exporting
# PyInit_<module-name>, i.e. `PyInit_augmg._native` for our dotted name, a symbol that does not
# exist, so the link fails. A directory in that file's place makes maturin skip it (it warns
# "Failed to write .def file"), and scripts/windows_exports.def, given to the linker instead,
# exports exactly PyInit__native (without any .def zig would export every global symbol).
# check_wheels.py checks the export table.
target_dir="${CARGO_TARGET_DIR:-$ROOT/target}"
maturin_def="$target_dir/maturin/augmg._native.def"
if [[ ! -d "$maturin_def" ]]; then
  rm -f "$maturin_def"
  mkdir -p "$maturin_def"
fi
for t in "${CROSS_TARGETS[@]}"; do
  log "building wheel $t (maturin --profile $profile --zig --target $t)"
  CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUSTFLAGS="-C link-arg=$ROOT/scripts/windows_exports.def" \
    maturin build --profile "$profile" --zig --target "$t" -o dist
done
# One wheel per platform; only the Linux one is installed here.
shopt -s nullglob
for pattern in manylinux_2_28_x86_64 win_amd64 "macosx_*_arm64" "macosx_*_x86_64"; do
  found=(dist/augmg-*-$pattern.whl)
  if [[ ${#found[@]} -ne 1 ]]; then
    echo "[setup] error: expected one dist/augmg-*-$pattern.whl, found: ${found[*]:-none}" >&2
    exit 1
  fi
done
shopt -u nullglob
all_wheels=(dist/augmg-*.whl)
if [[ ${#all_wheels[@]} -ne 4 ]]; then
  echo "[setup] error: expected 4 wheels in dist/, found: ${all_wheels[*]}" >&2
  exit 1
fi
linux_wheel="$(echo dist/augmg-*-manylinux_2_28_x86_64.whl)"
for v in "${venvs[@]}"; do
  log "installing $linux_wheel into $v"
  "$v/bin/python" -m pip install -q --disable-pip-version-check --force-reinstall --no-deps "$linux_wheel"
done

# The wheels the extension bundles beside augmg's (PyAV, one per platform), downloaded once
# into the cache with the hashes of scripts/requirements-extension.txt; build_extension.sh
# copies them into addon/wheels/.
WHEEL_CACHE="${AUGMG_HOME:-$HOME/.cache/augmg}/wheels"
mkdir -p "$WHEEL_CACHE"
for tag in win_amd64 macosx_14_0_arm64 macosx_11_0_x86_64 manylinux_2_28_x86_64; do
  case "$tag" in
    macosx_14_0_arm64) file=av-18.1.1-cp311-abi3-macosx_14_0_arm64.whl ;;
    macosx_11_0_x86_64) file=av-18.1.1-cp311-abi3-macosx_11_0_x86_64.whl ;;
    *) file="av-18.1.1-cp311-abi3-$tag.whl" ;;
  esac
  if [[ ! -f "$WHEEL_CACHE/$file" ]]; then
    log "downloading $file into $WHEEL_CACHE"
    .venv/bin/python -m pip download -q --disable-pip-version-check --no-deps \
      --only-binary=:all: --platform "$tag" --python-version 3.11 --implementation cp \
      --abi abi3 --require-hashes -r scripts/requirements-extension.txt -d "$WHEEL_CACHE"
  fi
  if [[ ! -f "$WHEEL_CACHE/$file" ]]; then
    echo "[setup] error: pip did not download $file into $WHEEL_CACHE" >&2
    exit 1
  fi
done

# --- 4. BlazePose landmark model ------------------------------------------------------------
# augmg.datasets.fetch_pose_model: the mediapipe wheel's .tflite from PyPI, converted once with
# tf2onnx in a throwaway venv (TensorFlow is 600 MB) and checked against TFLite's output.
if ! .venv/bin/python -c "from augmg.datasets import fetch_pose_model as f; f(download_if_missing=False)" 2>/dev/null; then
  log "making the BlazePose landmark model (mediapipe 0.10.14 wheel, tf2onnx 1.17.0)"
  conv="$ROOT/.venv-convert"
  rm -rf "$conv"
  "$PY311" -m venv "$conv"
  "$conv/bin/python" -m pip install -q --disable-pip-version-check -r scripts/requirements-convert.txt
  .venv/bin/python -c "from augmg.datasets import fetch_pose_model as f; print(f(converter='$conv/bin/python'))"
  rm -rf "$conv"
fi

# --- 5. Blender extension -----------------------------------------------------------------
bash "$ROOT/scripts/build_extension.sh"

log "done in $(($(now) - T0)) s"
