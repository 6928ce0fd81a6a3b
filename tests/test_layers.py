"""The import layers of pyproject.toml's import-linter contract hold (docs/architecture.md)."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_no_module_imports_a_layer_above_its_own():
    cli = pytest.importorskip("importlinter.cli")
    assert cli.lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True, no_logo=True) == 0


def test_the_contract_catches_a_wrong_way_import(tmp_path):
    """A morphology importing envs inside a function (a lazy import) breaks the contract."""
    pytest.importorskip("importlinter.cli")
    import os
    import shutil
    import subprocess
    import sys

    shutil.copytree(ROOT / "src" / "myomorph", tmp_path / "myomorph")
    bad = tmp_path / "myomorph" / "morphologies" / "torque.py"
    bad.write_text(
        bad.read_text() + "\n\ndef _wrong():\n    from myomorph.envs import make_env\n\n    return make_env\n"
    )
    code = (
        "import sys; from importlinter.cli import lint_imports; "
        f"sys.exit(lint_imports(config_filename={str(ROOT / 'pyproject.toml')!r}, no_cache=True, no_logo=True))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        env={**os.environ, "PYTHONPATH": str(tmp_path)},
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert out.returncode == 1, out.stdout + out.stderr
    assert "myomorph.morphologies.torque -> myomorph.envs" in out.stdout
