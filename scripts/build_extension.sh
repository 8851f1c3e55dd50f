#!/usr/bin/env bash
# Builds the Blender extension zips dist/augmg-<version>-<platform>.zip (linux_x64, windows_x64,
# macos_arm64, macos_x64) from addon/ and the freshly built wheels in dist/ (run
# scripts/setup.sh first), then validates each zip.
# Uses Blender's own extension CLI from the bpy module in .venv; no Blender binary is needed:
# `build --split-platforms` writes one zip per platform of the manifest, each holding only the
# wheels of its platform and a manifest whose [build.generated] names that platform.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

PY="$ROOT/.venv/bin/python"
MANIFEST=addon/blender_manifest.toml
shopt -s nullglob
clis=("$ROOT"/.venv/lib/python3.11/site-packages/bpy/*/scripts/addons_core/bl_pkg/cli/blender_ext.py)
wheels=(dist/augmg-*.whl)
# The other bundled wheels (PyAV per platform), downloaded by scripts/setup.sh.
WHEEL_CACHE="${AUGMG_HOME:-$HOME/.cache/augmg}/wheels"
deps=("$WHEEL_CACHE"/av-*.whl)
shopt -u nullglob
if [[ ${#clis[@]} -lt 1 ]]; then
  echo "[extension] error: blender_ext.py not found in .venv's bpy; run scripts/setup.sh" >&2
  exit 1
fi
CLI="${clis[0]}"

# The manifest names every wheel file and platform; catch a version/tag drift here, not at
# install time: each wheel in dist/ must be listed and each listed wheel must be in dist/.
listed="$("$PY" -c 'import sys, tomllib; print(*tomllib.load(open(sys.argv[1], "rb"))["wheels"], sep="\n")' "$MANIFEST")"
if [[ ${#wheels[@]} -ne 4 ]]; then
  echo "[extension] error: expected 4 dist/augmg-*.whl (one per platform), found ${#wheels[@]}" >&2
  exit 1
fi
for w in "${wheels[@]}"; do
  if ! grep -qxF "./wheels/$(basename "$w")" <<<"$listed"; then
    echo "[extension] error: $MANIFEST does not list ./wheels/$(basename "$w")" >&2
    exit 1
  fi
done
bundle=("${wheels[@]}")
while read -r entry; do
  name="$(basename "$entry")"
  if [[ -f "dist/$name" ]]; then
    continue
  elif [[ -f "$WHEEL_CACHE/$name" ]]; then
    bundle+=("$WHEEL_CACHE/$name")
  else
    echo "[extension] error: $MANIFEST lists $entry, which is neither in dist/ nor in $WHEEL_CACHE (run scripts/setup.sh)" >&2
    exit 1
  fi
done <<<"$listed"
if [[ ${#bundle[@]} -ne 8 ]]; then
  echo "[extension] error: expected 8 wheels to bundle (augmg and PyAV per platform), found ${#bundle[@]} (cache: ${#deps[@]} PyAV wheels)" >&2
  exit 1
fi

echo "[extension] bundling ${bundle[*]} into addon/wheels/"
mkdir -p addon/wheels
rm -f addon/wheels/*.whl
cp "${bundle[@]}" addon/wheels/

rm -f dist/augmg-*.zip
echo "[extension] building one extension zip per platform (--split-platforms)"
"$PY" "$CLI" build --source-dir addon --output-dir dist --split-platforms
platforms="$("$PY" -c 'import sys, tomllib; print(*tomllib.load(open(sys.argv[1], "rb"))["platforms"])' "$MANIFEST")"
version="$("$PY" -c 'import sys, tomllib; print(tomllib.load(open(sys.argv[1], "rb"))["version"])' "$MANIFEST")"
for p in $platforms; do
  zip="dist/augmg-$version-${p//-/_}.zip"
  if [[ ! -f "$zip" ]]; then
    echo "[extension] error: Blender's build made no $zip" >&2
    exit 1
  fi
  echo "[extension] validating $zip"
  "$PY" "$CLI" validate "$zip"
done
