#!/usr/bin/env bash
# Install everything the tests need (idempotent), check the import layers, then run the default
# test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/lint-imports  # the layer contract in pyproject.toml: fails on a wrong-way import
exec .venv/bin/python -m pytest -q "$@"
