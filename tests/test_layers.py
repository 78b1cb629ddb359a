"""The package's layers (docs/layout.md), checked by import-linter's contracts in
pyproject.toml: every import counts, deferred ones included."""

from pathlib import Path

from importlinter.cli import lint_imports

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def test_the_import_contracts_hold():
    assert lint_imports(config_filename=str(PYPROJECT), no_cache=True) == 0
