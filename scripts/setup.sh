#!/usr/bin/env bash
# Create .venv (if missing) and install myomorph with the extras named in $MYOMORPH_EXTRAS.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip >/dev/null 2>&1 || true
.venv/bin/python -m pip install -q -e ".[${MYOMORPH_EXTRAS:-dev,rl,ray,video}]"
