"""The package's layers (docs/layout.md), checked by import-linter's contracts in
pyproject.toml: every import counts, deferred ones included."""

from pathlib import Path

from importlinter.cli import lint_imports

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def test_the_import_contracts_hold():
    assert lint_imports(config_filename=str(PYPROJECT), no_cache=True) == 0


def _named_in_contracts() -> set[str]:
    import tomllib

    config = tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))["tool"]["importlinter"]
    names = set()
    for c in config["contracts"]:
        for container in c.get("containers", ()):
            names |= {f"{container}.{m.strip()}" for layer in c["layers"]
                      for m in layer.split("|")}
        names |= set(c.get("source_modules", ())) | set(c.get("forbidden_modules", ()))
    return names


def test_every_module_stands_in_a_contract():
    """A new module cannot sit outside the layers: each of the package's modules is
    named in a contract, itself or through a package above it."""
    import pkgutil

    import virtualwheel

    named = _named_in_contracts()
    modules = [m.name for m in pkgutil.walk_packages(virtualwheel.__path__, "virtualwheel.")]
    outside = [m for m in modules
               if not any(m == n or m.startswith(n + ".") for n in named)]
    assert not outside, outside


COMMAND_BODY_LINES = 25
"""The most lines a command body may have (docstring and imports left out): the
command line stays options and short bodies, the work below it in the library."""


def test_every_command_body_is_short():
    import ast
    import importlib.util

    path = Path(importlib.util.find_spec("virtualwheel.cli").origin)
    long = {}
    for f in ast.parse(path.read_text()).body:
        if isinstance(f, ast.FunctionDef) and f.name.endswith("_cmd"):
            body = [s for s in f.body if not isinstance(s, (ast.Import, ast.ImportFrom))
                    and not (isinstance(s, ast.Expr) and isinstance(s.value, ast.Constant))]
            lines = f.end_lineno - body[0].lineno + 1
            if lines > COMMAND_BODY_LINES:
                long[f.name] = lines
    assert not long, long
