"""What every command of :mod:`virtualwheel.cli` shares: the options declared once, the
command-line values parsed (lists of numbers, quantities), and how a command ends on
an error (:data:`EXIT_CODES`, :func:`cli_command`).
"""

from __future__ import annotations

import functools
import sys

import click

from ..checkpoints import DEFAULT_INTERVAL_S
from ..compression import CompressionError
from ..config import ConfigError, RunConfig, load_config, with_overrides
from ..dem.backends import ENGINES
from ..dem.errors import DemError
from ..dem.lammps_engine import LammpsUnavailableError, is_root
from ..grains import GrainSizeError
from ..mix import UnmodelledBondError
from ..packing import PackingError, PackingSettings
from ..progress import PrintProgress, silent
from ..spec import MarkingError
from ..units import MM

EXIT_USAGE = 2
EXIT_SIMULATION = 3
EXIT_CODES: tuple[tuple[tuple[type[BaseException], ...], int], ...] = (
    ((DemError, PackingError, CompressionError), EXIT_SIMULATION),
    ((MarkingError, UnmodelledBondError, GrainSizeError, ConfigError, ValueError,
      LammpsUnavailableError, click.UsageError, OSError, KeyError), EXIT_USAGE),
)
"""Which errors end a command with which exit code, the first match deciding: a
simulation that cannot go on (3), a user's mistake or an unreadable file (2)."""
def numbers(text: str | None, name: str) -> tuple[float, ...] | None:
    """"0,25,50" -> (0.0, 25.0, 50.0); None stays None."""
    if text is None:
        return None
    out = []
    for part in filter(None, (p.strip().rstrip("%") for p in text.split(","))):
        try:
            out.append(float(part))
        except ValueError:
            raise click.BadParameter(f"{part!r} is not a number: expected e.g. 0,25,50",
                                     param_hint=name) from None
    return tuple(out)


def sized(text: str | None, name: str, n: int, what: str, unit: float = 1.0):
    """``n`` numbers of ``text`` times ``unit``; None stays None."""
    vals = numbers(text, name)
    if vals is not None and len(vals) != n:
        raise click.BadParameter(f"expected {what}", param_hint=name)
    return None if vals is None else tuple(v * unit for v in vals)


def whole(text: str | None, name: str) -> tuple[int, ...] | None:
    vals = numbers(text, name)
    if vals is not None and any(v != int(v) for v in vals):
        raise click.BadParameter("expected whole numbers, e.g. 20,46,80", param_hint=name)
    return None if vals is None else tuple(int(v) for v in vals)


def quantity(value: str | None, kind: str, name: str) -> float | None:
    """A command-line quantity ("400mm", "10 m/min") in SI, or None."""
    from ..quantities import parse_quantity

    return None if value is None else parse_quantity(value, kind, name)


def quantities(text: str | None, kind: str, name: str) -> tuple[float, ...] | None:
    """Comma-separated quantities ("3m/min,10m/min") in SI, or None."""
    if text is None:
        return None
    return tuple(quantity(p.strip(), kind, name) for p in text.split(",") if p.strip())


def cli_command(body):
    """A command body whose errors end in one line and their exit code (EXIT_CODES);
    with ``--debug`` the traceback instead."""
    @functools.wraps(body)
    def run(*args, **kwargs):
        try:
            return body(*args, **kwargs)
        except BaseException as exc:
            code = next((c for types, c in EXIT_CODES if isinstance(exc, types)), None)
            if code is None or kwargs.get("debug"):
                raise
            text = exc.format_message() if isinstance(exc, click.ClickException) else str(exc)
            click.echo(f"virtualwheel: error: {text}", err=True)
            sys.exit(code)
    return run


def common_options(out: str | None = "out", out_help: str = "Output folder.", config: bool = True,
            quiet: bool = True):
    """--config, --out, --quiet and --debug, declared once for every command."""
    def options(f):
        if config:
            f = click.option("--config", "config_file", default=None,
                             type=click.Path(dir_okay=False),
                             help="TOML file of settings (see virtualwheel config --show).")(f)
        if out is not False:
            f = click.option("--out", default=out, show_default=out is not None,
                             type=click.Path(file_okay=False), help=out_help)(f)
        if quiet:
            f = click.option("--quiet", is_flag=True, help="No progress lines.")(f)
        return click.option("--debug", is_flag=True, help="Show tracebacks.")(f)
    return options


def sample_options(f):
    f = click.option("--seed", default=None, type=int,
                     help="Random seed of the sample (default 0).")(f)
    f = click.option("--threads", default=None, type=click.IntRange(1, 256),
                     help="Engine threads (results depend on the thread count; default 1).")(f)
    return click.option("--n-edge", default=None, type=click.IntRange(3, 400),
                        help=f"Particles along a mould edge (default "
                             f"{PackingSettings.n_edge}).")(f)


def engine_options(f):
    f = click.option("--np", "ranks", default=1, show_default=True,
                     type=click.IntRange(1, 4096),
                     help="MPI ranks of the lammps engine (the command reruns under mpirun).")(f)
    return click.option("--engine", default=None, type=click.Choice(ENGINES),
                        help="Particle engine of the pour and press [default: embedded]; "
                             "lammps needs pip install 'virtualwheel[lammps]'.")(f)


def checkpoint_options(f):
    f = click.option("--checkpoint-every", "checkpoint_every", default=None,
                     type=click.FloatRange(min=0.0), metavar="SECONDS",
                     help="Wall seconds between checkpoints of the pour and press "
                          f"(0: at every check) [default: {DEFAULT_INTERVAL_S:g}, or the "
                          "config's run.checkpoint_every].")(f)
    return click.option("--resume", "resume_dir", default=None, metavar="DIR",
                        type=click.Path(file_okay=False),
                        help="Continue the killed run whose output folder is DIR, with the "
                             "settings it was started with.")(f)


def frame_options(f):
    f = click.option("--length-unit", default="m", show_default=True,
                     type=click.Choice(["m", "mm", "um"]),
                     help="Length unit of the dump or data file (LIGGGHTS' units si: m).")(f)
    return click.option("--frame", default=-1, show_default=True, type=int,
                        help="Which frame of a dump (0 the first, -1 the last).")(f)


def dump_options(f):
    return click.option("--from-dump", default=None, type=click.Path(dir_okay=False),
                        metavar="FILE", help="A LAMMPS/LIGGGHTS text dump or data file "
                        "(atom_style sphere) of a pressed bed; its box is the mould.")(
        frame_options(f))


def surface_file_options(f):
    """How a measured surface file is read, prepared and sized (measure, grind, compare)."""
    for option in (
            click.option("--spacing", default=None, type=float, metavar="MM",
                         help="Grid spacing of a CSV grid that does not say it."),
            click.option("--downsample", default=1, show_default=True,
                         type=click.IntRange(1), metavar="K", help="For a large measured "
                         "map: measure a copy averaged over K x K nodes."),
            click.option("--region", default=None, metavar="X0,Y0,X1,Y1",
                         help="For a large measured map: measure only this rectangle (mm "
                         "from its lower-left corner)."),
            click.option("--no-spike-filter", is_flag=True,
                         help="For a measured surface: keep spikes."),
            click.option("--crop", default=0.0, show_default=True,
                         type=click.FloatRange(min=0.0), metavar="MM",
                         help="For a measured surface: margin dropped on each side."),
            click.option("--level", default="plane", show_default=True,
                         type=click.Choice(["none", "plane", "poly2", "envelope"]),
                         help="For a measured surface: the form removed: a plane or "
                         "polynomial fitted to the bond, or the plane of the grains' tops "
                         "(envelope: for a dressed wheel)."),
            click.option("--grain-diameter", default=None, type=float, metavar="MM",
                         help="For a measured surface: the expected grain diameter in mm "
                         "instead."),
            click.option("--marking", default=None, help="For a measured surface: the "
                         "wheel's marking, whose grit gives the expected grain size "
                         "(default: the config's).")):
        f = option(f)
    return f


GRINDING_OPTIONS = (
    ("--wheel-diameter", "wheel_diameter", "length", "d_s, e.g. 400mm [default: 400 mm]."),
    ("--vs", "wheel_speed", "speed", "Wheel speed v_s, e.g. 30m/s [default: 30 m/s]."),
    ("--vw", "work_speed", "speed", "Work speed v_w, e.g. 10m/min [default: 10 m/min]."),
    ("--ae", "depth_of_cut", "length", "Depth of cut a_e, e.g. 10um [default: 10 µm]."),
    ("--length", "length", "length",
     "Workpiece length along the grinding direction [default: 10 mm]."),
    ("--width", "width", "length", "Workpiece width [default: 5 mm]."),
    ("--grid", "grid_spacing", "length", "Workpiece grid spacing [default: 2 µm]."),
    ("--workpiece-diameter", "workpiece_diameter", "length",
     "External cylindrical plunge grinding of a workpiece this thick (--ae its infeed per "
     "turn) [default: surface grinding]."),
    ("--min-chip", "min_chip_thickness", "length", "Minimum chip thickness: thinner chips "
     "are ploughed, not cut [default: 0, off]."),
)
"""grind's quantities: (option, GrindingSettings field, kind of quantity, help)."""
GRINDING_KEYS = {name for _, name, _, _ in GRINDING_OPTIONS}


def grinding_options(f):
    for flag, name, kind, text in reversed(GRINDING_OPTIONS):
        f = click.option(flag, name, default=None, help=text,
                         metavar="SPEED" if kind == "speed" else "LENGTH")(f)
    return f


def config_of(config_file: str | None, **options) -> RunConfig:
    """The configuration file's settings (or the defaults) with the options laid over."""
    cfg = load_config(config_file) if config_file else RunConfig()
    return with_overrides(cfg, where="--", **options)


def file_settings(cfg: RunConfig, o: dict):
    """(expected grain diameter m, preparation, CSV spacing m) of a measured surface
    file, from the options of :func:`surface_file_options`."""
    from ..measuring.preparation import PreprocessSettings

    if o["grain_diameter"] is not None and not o["grain_diameter"] > 0:
        raise ValueError(f"--grain-diameter {o['grain_diameter']:g} mm: must be positive")
    d = cfg.mix().grains.d_mean if o["grain_diameter"] is None else o["grain_diameter"] * MM
    prep = PreprocessSettings(
        crop=o["crop"] * MM, level=o["level"], downsample=o["downsample"],
        spike_mads=None if o["no_spike_filter"] else PreprocessSettings().spike_mads,
        region=sized(o["region"], "--region", 4, "four lengths in mm: X0,Y0,X1,Y1", MM))
    return d, prep, None if o["spacing"] is None else o["spacing"] * MM


def progress_of(quiet: bool):
    return silent if quiet or not is_root() else PrintProgress()
