"""The command line: ``virtualwheel press MARKING ...``.

A user's mistake (a bad marking, a bad option) ends with one line on stderr and
exit code 2; a simulation that cannot go on ends with one line and exit code 3.
``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace

import click

from . import __version__
from .compression import CompressionError, CompressionSettings
from .dem.engine import EngineSettings
from .dem.errors import DemError
from .grains import GrainSizeDistribution, GrainSizeError
from .mix import UnmodelledBondError, mix_of
from .packing import PackingError, PackingSettings
from .progress import PrintProgress, silent
from .spec import MarkingError, parse_marking
from .units import MM

EXIT_USAGE = 2
EXIT_SIMULATION = 3

USER_ERRORS = (MarkingError, UnmodelledBondError, GrainSizeError, ValueError)
SIM_ERRORS = (DemError, PackingError, CompressionError)


def _levels(text: str | None, name: str) -> tuple[float, ...]:
    if text is None or not text.strip():
        return ()
    out = []
    for part in text.split(","):
        part = part.strip().rstrip("%")
        try:
            out.append(float(part))
        except ValueError:
            raise click.BadParameter(f"{part!r} is not a number: expected e.g. 0,25,50",
                                     param_hint=name) from None
    return tuple(out)


def _fail(exc: BaseException, code: int, debug: bool) -> None:
    if debug:
        raise exc
    click.echo(f"virtualwheel: error: {exc}", err=True)
    sys.exit(code)


@click.group()
@click.version_option(__version__, prog_name="virtualwheel")
def main() -> None:
    """virtualwheel: simulate how a vitrified grinding wheel is made and measure it."""


@main.command("press", short_help="Pour and press a sample of a wheel marking.")
@click.argument("marking")
@click.option("--levels", default=None, metavar="P1,P2,...",
              help="Snapshot levels in % compression, e.g. 1,2,5.")
@click.option("--levels-of-max", default=None, metavar="P1,P2,...",
              help="Snapshot levels in % of the maximum feasible compression "
                   "(default 0,25,50,75,100 when --levels is not given).")
@click.option("--seed", default=0, show_default=True, type=int, help="Random seed of the sample.")
@click.option("--threads", default=1, show_default=True, type=click.IntRange(1, 256),
              help="Engine threads (results depend on the thread count).")
@click.option("--n-edge", default=PackingSettings.n_edge, show_default=True,
              type=click.IntRange(3, 400), help="Particles along a mould edge.")
@click.option("--grains", default=None, metavar="MEAN,SIGMA,MIN,MAX",
              help="Grain diameters in mm (truncated normal) instead of the grit's Table 2 row.")
@click.option("--out", default="out", show_default=True, type=click.Path(file_okay=False),
              help="Output folder.")
@click.option("--quiet", is_flag=True, help="No progress lines.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def press_cmd(marking, levels, levels_of_max, seed, threads, n_edge, grains, out, quiet, debug):
    """Pour and press a sample of MARKING (e.g. A46K5V) to its maximum feasible compression."""
    from .io.press_files import write_press_files
    from .pipeline import PressJob, run_press

    try:
        lv = _levels(levels, "--levels")
        lvm = _levels(levels_of_max, "--levels-of-max")
        if not lv and not lvm:
            lvm = (0.0, 25.0, 50.0, 75.0, 100.0)
        dist = None
        if grains is not None:
            vals = _levels(grains, "--grains")
            if len(vals) != 4:
                raise click.BadParameter("expected four sizes in mm: MEAN,SIGMA,MIN,MAX",
                                         param_hint="--grains")
            dist = GrainSizeDistribution(*(v * MM for v in vals), source="user (--grains)")
        job = PressJob(marking=marking, seed=seed, threads=threads, grains=dist,
                       packing=replace(PackingSettings(), n_edge=n_edge),
                       compression=CompressionSettings(levels_percent=lv, levels_of_max_percent=lvm))
        mix_of(parse_marking(marking), grains=dist)  # check the input before any work
        EngineSettings(skin=1.0, threads=threads)  # a thread count this machine has
    except USER_ERRORS as exc:
        _fail(exc, EXIT_USAGE, debug)
    progress = silent if quiet else PrintProgress()
    t0 = time.perf_counter()
    try:
        outcome = run_press(job, progress)
    except SIM_ERRORS as exc:
        _fail(exc, EXIT_SIMULATION, debug)
    except USER_ERRORS as exc:
        _fail(exc, EXIT_USAGE, debug)
    summary = write_press_files(outcome, out)
    r = summary["results"]
    click.echo(f"{outcome.spec.marking}: {r['particle_count']} particles in a "
               f"{r['mould_side_mm']:.3f} mm mould, poured packing fraction "
               f"{r['poured_packing_fraction']:.3f}")
    if r["max_feasible_compression_percent"] is not None:
        click.echo(f"maximum feasible compression {r['max_feasible_compression_percent']:.2f} % "
                   f"at {r['pressure_at_max_n_mm2']:.2f} N/mm² = {r['pressure_at_max_psi']:.0f} PSI")
    else:
        click.echo(f"stopped at {r['final_compression_percent']:.2f} % ({r['stop_reason']})")
    click.echo(f"{len(summary['snapshots'])} snapshots, results in {out}/ "
               f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":  # pragma: no cover
    main()
