"""The Python API: what ``virtualwheel`` exports, that importing it does nothing, and the
README's quick start as written."""

import contextlib
import io
import re
import subprocess
import sys
from pathlib import Path

import pytest

import virtualwheel as vw
from virtualwheel import schema

README = Path(__file__).resolve().parents[1] / "README.md"


def _quick_start() -> str:
    text = README.read_text(encoding="utf-8")
    section = text.split("## Python quick start", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1, "the quick start holds one python block"
    return blocks[0]


def test_every_exported_name_resolves():
    for name in vw.__all__:
        assert getattr(vw, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute 'presss'"):
        vw.presss  # noqa: B018


def test_import_does_no_work():
    # no stage, no numba (nor its kernel-cache check), no matplotlib, no pandas
    code = ("import sys, virtualwheel; "
            "print(sorted(m for m in sys.modules if m.startswith(('virtualwheel.', 'numba', "
            "'matplotlib', 'pandas'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]", out


@pytest.fixture(scope="module")
def quick_start():
    """The README's quick start, run as written; its namespace and what it printed."""
    ns: dict = {}
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(_quick_start(), str(README), "exec"), ns)  # noqa: S102
    return ns, printed.getvalue()


def test_the_quick_start_runs_and_prints_its_measures(quick_start):
    ns, printed = quick_start
    wheel = ns["wheel"]
    assert isinstance(wheel, vw.WheelOutcome)
    lines = printed.splitlines()
    count = wheel.measures.alternative.grains_per_area * 1e-4
    assert float(lines[0]) == pytest.approx(count, rel=1e-12)
    assert lines[-1].endswith("grains after a 30 % dressing")
    assert int(lines[-1].split()[0]) == vw.measure(ns["deeper"]).alternative.grain_count


def test_to_frame_and_to_dict_hold_the_same_numbers(quick_start):
    wheel = quick_start[0]["wheel"]
    d, t = wheel.to_dict(), wheel.to_frame()
    assert list(t.surface_depth_definition) == ["standard", "alternative", "alternative_35"]
    for _, row in t.iterrows():
        layer = d[row.surface_depth_definition]
        for f in schema.LAYER_FIELDS:
            assert row[f.key] == pytest.approx(layer[f.key], rel=0, nan_ok=True), f.key
    for section in ("compression", "firing", "dressing", "body", "areal"):
        for key, value in d[section].items():
            if isinstance(value, (int, float)):
                assert t[key].iloc[0] == pytest.approx(value, rel=0, nan_ok=True), key
    press = wheel.press.to_dict()
    assert press["max_feasible_compression_percent"] == pytest.approx(
        d["compression"]["compression_percent"], rel=0)  # fired at 100 % of the maximum
    curve = wheel.press.to_frame()
    assert curve.pressure_psi.iloc[-1] > 0 and curve.compression_percent.is_monotonic_increasing


def test_bad_input_raises_one_line():
    with pytest.raises(ValueError, match=r"^marking 'Q46K5V': 'Q' is not an abrasive"):
        vw.run("Q46K5V")
    with pytest.raises(ValueError, match="not both"):
        vw.run("A46K5V", compression_percent=3.0, compression_of_max_percent=50.0)


def _readme_commands() -> list[list[str]]:
    """Every ``virtualwheel`` command line in the README's code blocks, comments cut."""
    import shlex

    text = README.read_text(encoding="utf-8")
    lines = [ln for block in re.findall(r"```[a-z]*\n(.*?)```", text, flags=re.S)
             for ln in block.splitlines()]
    out = []
    for ln in lines:
        ln = ln.removeprefix("$ ").split("  #")[0].strip()
        if ln.startswith("virtualwheel "):
            out.append(shlex.split(ln)[1:])
    return out


def test_every_readme_command_is_a_valid_command_line():
    import click

    from virtualwheel.cli import main

    commands = _readme_commands()
    assert len(commands) >= 8
    parent = click.Context(main, info_name="virtualwheel")
    for name, *rest in commands:
        cmd = main.get_command(parent, name)
        assert cmd is not None, name
        cmd.make_context(name, rest, parent=parent)  # parses and checks every option


def test_the_readme_errors_are_what_the_commands_print(tmp_path, monkeypatch):
    # the README's examples of bad input, run as shown; my.toml holds the bad unit it names
    import shlex

    from click.testing import CliRunner

    from virtualwheel.cli import EXIT_USAGE, main

    text = README.read_text(encoding="utf-8")
    shown = re.findall(r"^\$ virtualwheel (.*)\n(virtualwheel: error: .*)$", text, flags=re.M)
    assert len(shown) >= 2
    monkeypatch.chdir(tmp_path)
    (tmp_path / "my.toml").write_text('[firing]\ntime = "3 m/s"\n')
    for command, error in shown:
        res = CliRunner().invoke(main, shlex.split(command))
        assert res.exit_code == EXIT_USAGE, (command, res.output)
        assert res.output.strip() == error, (command, res.output)


def test_the_type_stub_names_every_export_from_its_module():
    """__init__.pyi, what editors and type checkers read, imports exactly the lazily
    loaded names of _EXPORTS, each from the module that defines it."""
    import ast

    stub = Path(vw.__file__).with_suffix(".pyi")
    tree = ast.parse(stub.read_text(encoding="utf-8"))
    stubbed = {a.asname or a.name: n.module for n in tree.body
               if isinstance(n, ast.ImportFrom) and n.module != "__future__" for a in n.names}
    assert stubbed == vw._EXPORTS
    assert (Path(vw.__file__).parent / "py.typed").exists()


def test_the_errors_a_caller_catches_are_exported():
    assert issubclass(vw.MarkingError, ValueError) and issubclass(vw.ConfigError, ValueError)
    with pytest.raises(vw.MarkingError):
        vw.parse_marking("not a marking")
    for name in ("PackingError", "CompressionError", "DemError", "SnapshotFormatError",
                 "GrainSizeError", "UnmodelledBondError", "LammpsUnavailableError"):
        assert issubclass(getattr(vw, name), Exception), name
