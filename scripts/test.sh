#!/usr/bin/env bash
# Install everything the tests need (idempotent), lint, check the import layers, then run the
# default test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/ruff check  # lint: ruff's defaults plus bugbear (pyproject.toml)
.venv/bin/ruff format --check  # the tree is formatted by ruff format
.venv/bin/lint-imports  # the layer contract in pyproject.toml: fails on a wrong-way import
exec .venv/bin/python -m pytest -q "$@"
