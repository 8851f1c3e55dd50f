#!/usr/bin/env bash
# Sets up (scripts/setup.sh), then runs the full demo (python -m tools.demo from the repository
# root; arguments go to it).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash scripts/setup.sh
exec .venv/bin/python -m tools.demo "$@"
