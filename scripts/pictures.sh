#!/usr/bin/env bash
# Regenerates the README's pictures: runs the demo (scripts/demo.sh; arguments go to it) into
# out/demo unless OUT names a finished run, then copies one picture of each kind into
# docs/pictures/: a captioned check frame, the contact sheet over the action timeline, the
# motion graph with the walk's path, the transition and confusion heat maps, and the MP4
# preview (linked from the README).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

OUT="${OUT:-}"
if [[ -z "$OUT" ]]; then
  OUT=out/demo
  bash scripts/demo.sh --out "$OUT" "$@"
fi
if [[ ! -f "$OUT/report.json" ]]; then
  echo "[pictures] error: $OUT/report.json not found: the demo did not finish there" >&2
  exit 1
fi
mkdir -p docs/pictures
checks=("$OUT"/check/check_*.png)
cp "${checks[1]:-${checks[0]}}" docs/pictures/check_frame.png
for name in contact_sheet.png graph.png transitions.png preview.mp4; do
  cp "$OUT/pictures/$name" "docs/pictures/$name"
done
ls -l docs/pictures
