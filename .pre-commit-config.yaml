# `pre-commit install` (after scripts/setup.sh) runs these before every commit. Local hooks: they
# use the project's own .venv, so they need no download and match what scripts/test.sh checks.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: .venv/bin/ruff format --force-exclude
        language: system
        types: [python]
      - id: lint-imports
        name: import layers (lint-imports)
        entry: .venv/bin/lint-imports
        language: system
        pass_filenames: false
        types: [python]
