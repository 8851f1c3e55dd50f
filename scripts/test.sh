#!/usr/bin/env bash
# The project's one test command: sets up (scripts/setup.sh), then lints and tests Rust and Python.
# Extra arguments go to both pytest runs, e.g. `scripts/test.sh -k bvh`.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

T0=$(date +%s)
step() { printf '\n======== [+%d s] %s ========\n' "$(($(date +%s) - T0))" "$*"; }
trap 'rc=$?; if ((rc)); then printf "\n======== FAILED (exit %d) after %d s ========\n" "$rc" "$(($(date +%s) - T0))"; fi' EXIT

step "setup (scripts/setup.sh)"
bash scripts/setup.sh

# Every wheel in dist/ (linux-x64, windows-x64, macos-arm64, macos-x64): binary format and
# architecture match the platform tag, the import table names only that platform's system
# libraries (and python3.dll, never python3XY.dll or libpython), PyInit__native is exported.
step "wheels: scripts/check_wheels.py (format, architecture, import tables of dist/*.whl)"
.venv/bin/python scripts/check_wheels.py

export PATH="$ROOT/.venv/bin:$PATH"

step "cargo fmt --all --check"
cargo fmt --all --check

step "cargo clippy --workspace --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

# The bindings crate has no Rust tests (pytest tests it through the wheel); testing only the
# core spares a second optimised build of pyo3 and numpy.
step "cargo test -p augmg-core --profile ci"
cargo test -p augmg-core --profile ci

lint_dirs=()
for d in python addon tools tests bench examples scripts; do
  [[ -d "$d" ]] && lint_dirs+=("$d")
done
step "ruff check ${lint_dirs[*]}"
.venv/bin/ruff check "${lint_dirs[@]}"

step "stubtest: python/augmg/_native.pyi against the installed augmg._native"
MYPYPATH=python .venv/bin/python -m mypy.stubtest augmg._native \
  --mypy-config-file pyproject.toml --allowlist scripts/stubtest_allowlist.txt

step "main job: python -m tools.demo (the README's scripts/demo.sh), headless"
out="$(mktemp -d)"
.venv/bin/python -m tools.demo --out "$out/full"
ls "$out"/full/demo.blend "$out"/full/check/check_*.png >/dev/null
# tests/test_demo.py checks what the main job made (its report, .blend and check frames).
export AUGMG_DEMO_REPORT="$out/full/report.json"

# Two workers (pytest-xdist), a test module per worker at a time: module fixtures stay shared.
workers=(-n 2 --dist loadfile)
step "pytest tests (bpy 5.0.1, .venv)"
.venv/bin/python -m pytest -q "${workers[@]}" tests "$@"

# The other Blender versions run what users run in them: the extension (every tests/test_addon_*
# module). extension_tests VENV LABEL "$@".
extension_tests() {
  local venv="$1" label="$2" rc=0
  shift 2
  step "pytest tests/test_addon_*.py -m blender ($label, $venv)"
  "$venv/bin/python" -m pytest -q "${workers[@]}" tests/test_addon_*.py -m blender "$@" || rc=$?
  # With a user's filter (e.g. -k bvh) no Blender-marked test may match: that is not a failure.
  # Without extra arguments (CI) "no tests collected" (exit 5) fails like any other error.
  if ((rc == 5 && $# > 0)); then
    echo "(no Blender-marked test matched the extra arguments)"
  elif ((rc)); then
    exit "$rc"
  fi
}
extension_tests .venv-bpy45 "bpy 4.5 LTS" "$@"
if [[ -x .venv-bpy53/bin/python ]]; then
  extension_tests .venv-bpy53 "bpy 5.3, Python 3.13" "$@"
else
  # setup.sh made no 5.3 venv (no Python 3.13 on this machine): say so where it shows.
  step "NOT RUN: the extension tests on bpy 5.3 (no Python 3.13, see scripts/setup.sh)"
fi

step "examples: import demo, graph walk, style, augment, headless"
.venv/bin/python examples/demo.py --out "$out/demo"
.venv/bin/python examples/graph_walk.py --out "$out/walk.blend"
.venv/bin/python examples/style_generate.py --out "$out/style"
.venv/bin/python examples/augment_transition.py --out "$out/augment.blend"
ls "$out"/demo/check_*.png "$out"/augment.blend "$out"/augment_candidates.png >/dev/null
rm -rf "$out"

step "all checks passed in $(($(date +%s) - T0)) s"
