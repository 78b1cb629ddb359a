"""The command line: ``virtualwheel press | run | fire | dress | measure | compare |
convert | study | report | config``.

A user's mistake (a bad marking, a bad option) ends with one line on stderr and
exit code 2; a simulation that cannot go on ends with one line and exit code 3.
``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import click

from . import __version__
from .checkpoints import DEFAULT_INTERVAL_S, Checkpoints
from .compression import CompressionError
from .config import (GrainSettings, RunConfig, dressing_depth, load_config, show_config,
                     with_overrides)
from .dem.backends import ENGINES, engine_factory
from .dem.errors import DemError
from .dem.lammps_engine import LammpsUnavailableError, finish_ranks, is_root
from .evaluation import SURFACE_DEPTHS
from .grains import GrainSizeError
from .io.atomic import write_text
from .mix import UnmodelledBondError
from .packing import PackingError, PackingSettings
from .progress import PrintProgress, silent
from .spec import MarkingError
from .units import MM

EXIT_USAGE = 2
EXIT_SIMULATION = 3

USER_ERRORS = (MarkingError, UnmodelledBondError, GrainSizeError, ValueError,
               LammpsUnavailableError, click.UsageError)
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
    # a click error raised in a command body: its message with the option it names
    text = exc.format_message() if isinstance(exc, click.ClickException) else str(exc)
    click.echo(f"virtualwheel: error: {text}", err=True)
    sys.exit(code)


MPI_CHILD = "VIRTUALWHEEL_MPI_CHILD"
"""Set in the ranks of a command relaunched under mpirun, so that they do not relaunch."""


def _engine_options(f):
    f = click.option("--np", "ranks", default=1, show_default=True,
                     type=click.IntRange(1, 4096),
                     help="MPI ranks of the lammps engine (the command reruns under mpirun).")(f)
    f = click.option("--engine", default=None, type=click.Choice(ENGINES),
                     help="Particle engine of the pour and press [default: embedded]; lammps "
                          "needs pip install 'virtualwheel[lammps]'.")(f)
    return f


def _check_engine(engine: str, ranks: int) -> None:
    """A clear error before any work: --np without lammps, or lammps not installed."""
    if ranks > 1 and engine != "lammps":
        raise ValueError("--np needs --engine lammps (the embedded engine uses --threads)")
    engine_factory(engine)


def _relaunch_under_mpi(ranks: int) -> None:
    """Run this very command again as ``ranks`` MPI ranks and exit with its status; in
    a rank (or with one rank) do nothing. Every rank runs the same stages, LAMMPS
    shares the particles among them, rank 0 writes the files."""
    if ranks == 1 or os.environ.get(MPI_CHILD):
        return
    mpirun = Path(sys.prefix) / "bin" / "mpirun"
    if not mpirun.exists():
        raise LammpsUnavailableError(f"--np needs MPI's mpirun in {mpirun.parent}: pip install "
                                     "'virtualwheel[lammps]'")
    lib = str(Path(sys.prefix) / "lib")
    env = dict(os.environ, **{MPI_CHILD: "1"},
               LD_LIBRARY_PATH=os.pathsep.join(filter(None, [lib, os.environ.get(
                   "LD_LIBRARY_PATH")])))
    cmd = [str(mpirun), "-np", str(ranks), sys.executable, "-m", "virtualwheel.cli",
           *sys.argv[1:]]
    sys.exit(subprocess.run(cmd, env=env, check=False).returncode)


@click.group()
@click.version_option(__version__, prog_name="virtualwheel")
def main() -> None:
    """virtualwheel: simulate how a vitrified grinding wheel is made and measure it."""


CHECKPOINT_DIR = "checkpoint"
"""Folder of a run's checkpoint inside its output folder (removed when the run ends)."""
JOB_FILE = "job.json"
"""Which command the checkpoint beside it belongs to, for --resume."""
RUN_CONFIG_FILE = "run.toml"
"""The run's whole configuration, beside its checkpoint (``config --show`` format): what
--resume continues with, for every command that checkpoints."""


def _checkpoint_options(f):
    f = click.option("--checkpoint-every", "checkpoint_every", default=None,
                     type=click.FloatRange(min=0.0), metavar="SECONDS",
                     help="Wall seconds between checkpoints of the pour and press "
                          f"(0: at every check) [default: "
                          f"{DEFAULT_INTERVAL_S:g}, or the config's run.checkpoint_every].")(f)
    f = click.option("--resume", "resume_dir", default=None, metavar="DIR",
                     type=click.Path(file_okay=False),
                     help="Continue the killed run whose output folder is DIR, with the "
                          "settings it was started with.")(f)
    return f


def _resumed_config(resume_dir: str, command: str) -> RunConfig:
    """The configuration a killed ``command`` run was started with, from its folder."""
    folder = Path(resume_dir) / CHECKPOINT_DIR
    path = folder / JOB_FILE
    if not path.exists():
        raise ValueError(f"{path}: no checkpoint to resume in {resume_dir} (the run "
                         "finished, was never started there, or saved none)")
    try:
        job = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: unreadable ({exc})") from None
    if not isinstance(job, dict) or job.get("command") != command:
        raise ValueError(f"{path}: a checkpoint of 'virtualwheel "
                         f"{job.get('command') if isinstance(job, dict) else '?'}', "
                         f"not of '{command}'")
    return load_config(folder / RUN_CONFIG_FILE)


def _no_options_with_resume(**given) -> None:
    """--resume takes every setting from the run's folder: a usage error for any other."""
    named = [("MARKING" if k == "MARKING" else f"--{k.replace('_', '-')}")
             for k, v in given.items() if v is not None]
    if named:
        raise click.UsageError(f"--resume takes the run's settings from DIR: give "
                               f"{', '.join(named)} only to a new run")


def _checkpoints_for(out: str, digest: str, every: float, cfg: RunConfig, command: str,
                     new: bool):
    """The run's checkpoints in ``out``. A ``new`` run refuses a folder that holds a
    killed run's checkpoint and saves its configuration there, for ``--resume``.
    Under MPI every rank takes the checkpoints' state (LAMMPS' restart file is written
    by all together), rank 0 alone writes."""
    ckpt = Checkpoints(Path(out) / CHECKPOINT_DIR, digest, every, writes=is_root())
    if new:
        if ckpt.path.exists():
            raise ValueError(f"{ckpt.path} holds the state of a killed run: continue it with "
                             f"--resume {out}, or delete {ckpt.folder}")
        if not is_root():
            return ckpt
        write_text(ckpt.folder / RUN_CONFIG_FILE, show_config(cfg))
        write_text(ckpt.folder / JOB_FILE, json.dumps({"command": command}))
    return ckpt


def _finish_checkpoints(ckpt) -> None:
    """The run ended: its checkpoint, settings and folder go."""
    if ckpt is not None:
        ckpt.clear(JOB_FILE, RUN_CONFIG_FILE)


@main.command("press", short_help="Pour and press a sample of a wheel marking.")
@click.argument("marking", required=False)
@click.option("--levels", default=None, metavar="P1,P2,...",
              help="Snapshot levels in % compression, e.g. 1,2,5.")
@click.option("--levels-of-max", default=None, metavar="P1,P2,...",
              help="Snapshot levels in % of the maximum feasible compression "
                   "(default 0,25,50,75,100 when neither these nor the config's are given).")
@click.option("--seed", default=None, type=int, help="Random seed of the sample (default 0).")
@click.option("--threads", default=None, type=click.IntRange(1, 256),
              help="Engine threads (results depend on the thread count; default 1).")
@click.option("--n-edge", default=None, type=click.IntRange(3, 400),
              help=f"Particles along a mould edge (default {PackingSettings.n_edge}).")
@click.option("--grains", default=None, metavar="MEAN,SIGMA,MIN,MAX",
              help="Grain diameters in mm (truncated normal) instead of the grit's Table 2 row.")
@click.option("--config", "config_file", default=None, type=click.Path(dir_okay=False),
              help="TOML file of settings (see virtualwheel config --show).")
@click.option("--out", default="out", show_default=True, type=click.Path(file_okay=False),
              help="Output folder.")
@_engine_options
@_checkpoint_options
@click.option("--quiet", is_flag=True, help="No progress lines.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def press_cmd(marking, levels, levels_of_max, seed, threads, n_edge, grains, config_file, out,
              engine, ranks, resume_dir, checkpoint_every, quiet, debug):
    """Pour and press a sample of MARKING (e.g. A46K5V; default: the config's) to its maximum
    feasible compression. The run saves checkpoints; a killed one continues with
    --resume DIR."""
    from .outputs.press_files import write_press_files
    from .pipeline import job_digest, press_job, run_press

    try:
        if resume_dir is not None:
            _no_options_with_resume(MARKING=marking, levels=levels, levels_of_max=levels_of_max,
                                    seed=seed, threads=threads, n_edge=n_edge, grains=grains,
                                    config=config_file, engine=engine)
            cfg = _resumed_config(resume_dir, "press")
            out = resume_dir
        else:
            cfg = _with_options(_config(config_file), marking=marking, seed=seed,
                                threads=threads, n_edge=n_edge, engine=engine)
            cfg = _with_press_options(cfg, levels, levels_of_max, grains)
        job = press_job(cfg)
        _check_engine(cfg.run.engine, ranks)
        _relaunch_under_mpi(ranks)
        ckpt = _checkpoints_for(out, job_digest(job), cfg.run.checkpoint_every
                                if checkpoint_every is None else checkpoint_every,
                                cfg, "press", new=resume_dir is None)
    except USER_ERRORS as exc:
        _fail(exc, EXIT_USAGE, debug)
    progress = silent if quiet or not is_root() else PrintProgress()
    t0 = time.perf_counter()
    try:
        outcome = run_press(job, progress, ckpt)
    except SIM_ERRORS as exc:
        _fail(exc, EXIT_SIMULATION, debug)
    except USER_ERRORS as exc:
        _fail(exc, EXIT_USAGE, debug)
    if not is_root():
        finish_ranks()
        return
    summary = write_press_files(outcome, out)
    _finish_checkpoints(ckpt)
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
    finish_ranks()


DEFAULT_PRESS_LEVELS_OF_MAX = (0.0, 25.0, 50.0, 75.0, 100.0)
"""The snapshots of ``press`` where neither the options nor the config name levels."""


def _with_press_options(cfg: RunConfig, levels, levels_of_max, grains) -> RunConfig:
    """The press's own options laid over the configuration: snapshot levels, grains."""
    lv = _levels(levels, "--levels")
    lvm = _levels(levels_of_max, "--levels-of-max")
    comp = cfg.compression
    if lv or lvm:
        comp = replace(comp, levels_percent=lv, levels_of_max_percent=lvm)
    elif not (comp.levels_percent or comp.levels_of_max_percent):
        comp = replace(comp, levels_of_max_percent=DEFAULT_PRESS_LEVELS_OF_MAX)
    out = replace(cfg, compression=comp)
    if grains is not None:
        vals = _levels(grains, "--grains")
        if len(vals) != 4:
            raise click.BadParameter("expected four sizes in mm: MEAN,SIGMA,MIN,MAX",
                                     param_hint="--grains")
        out = replace(out, grains=GrainSettings(*(v * MM for v in vals)))
        out.mix()  # the distribution checked before any work
    return out


def _config(config_file: str | None) -> RunConfig:
    return load_config(config_file) if config_file else RunConfig()


def _with_options(cfg: RunConfig, *, compression=None, compression_of_max=None,
                  **options) -> RunConfig:
    """The configuration with the command line's options laid over it."""
    return with_overrides(cfg, compression_percent=compression,
                          compression_of_max_percent=compression_of_max, where="--", **options)


def _stage_options(f=None, *, out: str | None = "out", out_help: str = "Output folder."):
    def options(f):
        f = click.option("--config", "config_file", default=None,
                         type=click.Path(dir_okay=False),
                         help="TOML file of settings (see virtualwheel config --show).")(f)
        f = click.option("--out", default=out, show_default=out is not None,
                         type=click.Path(file_okay=False), help=out_help)(f)
        f = click.option("--quiet", is_flag=True, help="No progress lines.")(f)
        f = click.option("--debug", is_flag=True, help="Show tracebacks.")(f)
        return f

    return options if f is None else options(f)


def _frame_options(f):
    f = click.option("--length-unit", default="m", show_default=True,
                     type=click.Choice(["m", "mm", "um"]),
                     help="Length unit of the dump or data file (LIGGGHTS' units si: m).")(f)
    f = click.option("--frame", default=-1, show_default=True, type=int,
                     help="Which frame of a dump (0 the first, -1 the last).")(f)
    return f


def _dump_options(f):
    f = _frame_options(f)
    f = click.option("--from-dump", default=None, type=click.Path(dir_okay=False),
                     metavar="FILE", help="A LAMMPS/LIGGGHTS text dump or data file "
                     "(atom_style sphere) of a pressed bed; its box is the mould.")(f)
    return f


def _imported(path: str, frame: int, length_unit: str, cfg: RunConfig):
    """The snapshot of a dumped or saved bed; grain radii by the recipe's shell factor."""
    from .states.frames import frame_to_snapshot
    from .io.lammps_files import read_particles

    return frame_to_snapshot(read_particles(path, frame), cfg.mix().recipe.shell_factor, length_unit,
                             label=Path(path).stem)


def _echo_summary(summary: dict, out: str, seconds: float) -> None:
    from .outputs.wheel_files import print_table

    click.echo(print_table(summary))
    click.echo(f"results in {out}/ ({seconds:.0f} s)")


@main.command("run", short_help="Make one sample from its marking to its measured surface.")
@click.argument("marking", required=False)
@click.option("--compression", type=float, default=None, metavar="P",
              help="Fire the bed at P % compression.")
@click.option("--compression-of-max", type=float, default=None, metavar="P",
              help="Fire the bed at P % of the maximum feasible compression (default 100).")
@click.option("--dressing", default=None, metavar="10%|0.1mm",
              help="Dressing depth, in % of the mean grain diameter or absolute.")
@click.option("--seed", default=None, type=int, help="Random seed of the sample (default 0).")
@click.option("--threads", default=None, type=click.IntRange(1, 256), help="Engine threads.")
@click.option("--n-edge", default=None, type=click.IntRange(3, 400),
              help="Particles along a mould edge (default 25).")
@_engine_options
@_dump_options
@_checkpoint_options
@_stage_options
def run_cmd(marking, compression, compression_of_max, dressing, seed, threads, n_edge,
            engine, ranks, from_dump, frame, length_unit, resume_dir, checkpoint_every,
            config_file, out, quiet, debug):
    """Pour, press, fire, dress and measure a sample of MARKING (default: the config's).
    With --from-dump, fire, dress and measure a bed pressed elsewhere (LAMMPS,
    LIGGGHTS) instead; MARKING then gives the grit, bond and recipe. The pour and
    press save checkpoints; a killed run continues with --resume DIR."""
    from .outputs.press_files import write_press_files
    from .outputs.wheel_files import write_wheel_files
    from .pipeline import finish_wheel, job_digest, press_job_of, run_wheel

    t0 = time.perf_counter()
    ckpt = None
    try:
        if resume_dir is not None:
            _no_options_with_resume(MARKING=marking, config=config_file, from_dump=from_dump,
                                    seed=seed, threads=threads, n_edge=n_edge,
                                    compression=compression, engine=engine,
                                    compression_of_max=compression_of_max, dressing=dressing)
            cfg = _resumed_config(resume_dir, "run")
            out = resume_dir
        else:
            cfg = _with_options(_config(config_file), marking=marking, seed=seed,
                                threads=threads, n_edge=n_edge, compression=compression,
                                compression_of_max=compression_of_max, dressing=dressing,
                                engine=engine)
        snap = _imported(from_dump, frame, length_unit, cfg) if from_dump else None
        if snap is None:
            _check_engine(cfg.run.engine, ranks)
            _relaunch_under_mpi(ranks)
            every = cfg.run.checkpoint_every if checkpoint_every is None else checkpoint_every
            ckpt = _checkpoints_for(out, job_digest(press_job_of(cfg)), every, cfg, "run",
                                    new=resume_dir is None)
    except USER_ERRORS as exc:
        _fail(exc, EXIT_USAGE, debug)
    progress = silent if quiet or not is_root() else PrintProgress()
    if snap is not None:
        try:
            outcome = finish_wheel(snap, cfg, progress)
            summary = write_wheel_files(outcome, cfg, out, extra={"source": str(from_dump)})
        except SIM_ERRORS + USER_ERRORS as exc:
            _fail(exc, EXIT_USAGE, debug)
        _echo_summary(summary, out, time.perf_counter() - t0)
        return
    try:
        outcome = run_wheel(cfg, progress, ckpt)
        if not is_root():
            finish_ranks()
            return
        press_summary = write_press_files(outcome.press, f"{out}/press")
        r = press_summary["results"]
        summary = write_wheel_files(outcome, cfg, out, extra={"press": {
            "max_feasible_compression_percent": r["max_feasible_compression_percent"],
            "pressure_at_max_n_mm2": r["pressure_at_max_n_mm2"],
            "pressure_at_max_psi": r["pressure_at_max_psi"],
            "poured_packing_fraction": r["poured_packing_fraction"],
            "stop_reason": r["stop_reason"], "files": "press/"}})
        _finish_checkpoints(ckpt)
    except SIM_ERRORS as exc:
        _fail(exc, EXIT_SIMULATION, debug)
    except USER_ERRORS as exc:
        _fail(exc, EXIT_USAGE, debug)
    _echo_summary(summary, out, time.perf_counter() - t0)
    finish_ranks()


def _load_stage(path: str, want: str):
    """The fired or dressed state from a file of that stage or an earlier one."""
    from .states.snapshot import load_snapshot
    from .states.stages import load_dressed, load_fired, load_stage

    stage = load_stage(path)
    if stage == "pressed":
        return stage, load_snapshot(path)[0]
    if stage == "fired" or want == "fired":
        return "fired", load_fired(path)
    return "dressed", load_dressed(path)


@main.command("fire", short_help="Fire a saved snapshot: necks grow, particles shrink.")
@click.argument("snapshot", type=click.Path(dir_okay=False), required=False)
@click.option("--marking", default=None, help="The wheel's marking, for a bed from a dump "
              "(its recipe gives the grain radii; default: the config's).")
@_dump_options
@_stage_options
def fire_cmd(snapshot, marking, from_dump, frame, length_unit, config_file, out, quiet, debug):
    """Fire SNAPSHOT (a .npz of virtualwheel press), or with --from-dump a bed pressed by
    LAMMPS or LIGGGHTS, and write DIR/fired.npz and necks.vtp."""
    from .firing import fire
    from .states.stages import save_fired
    from .io.tables import write_json
    from .io.vtk import write_vtp
    from .schema import firing_record

    try:
        if (snapshot is None) == (from_dump is None):
            raise click.UsageError("give a SNAPSHOT or --from-dump FILE (one of them)")
        cfg = _config(config_file)
        if from_dump:
            cfg = _with_options(cfg, marking=marking)
            snap = _imported(from_dump, frame, length_unit, cfg)
            snapshot = from_dump
        else:
            stage, snap = _load_stage(snapshot, "fired")
            if stage != "pressed":
                raise click.UsageError(f"{snapshot} is already {stage}")
        fired = fire(snap, cfg.firing)
    except USER_ERRORS + (click.UsageError,) as exc:
        _fail(exc, EXIT_USAGE, debug)
    Path(out).mkdir(parents=True, exist_ok=True)
    save_fired(Path(out) / "fired.npz", fired, {"source": str(snapshot)})
    write_vtp(Path(out) / "necks.vtp", snap.positions, None, fired.necks,
              {"neck_radius": fired.neck_radii, "initial_neck_radius": fired.initial_neck_radii})
    info = {"source": str(snapshot), "particles": fired.count, **firing_record(fired),
            "mean_bonding_strength_n": float(fired.bonding_force.mean())}
    write_json(Path(out) / "fire.json", info)
    click.echo(f"fired {fired.count} particles, {len(fired.necks)} necks grown x"
               f"{fired.growth_factor:.4f}; mean bonding strength "
               f"{info['mean_bonding_strength_n']:.2f} N; mass balance "
               f"{fired.mass_balance_residual:.1e}; {out}/fired.npz")


@main.command("dress", short_help="Dress a fired (or pressed) snapshot.")
@click.argument("snapshot", type=click.Path(dir_okay=False))
@click.option("--dressing", default=None, metavar="10%|0.1mm",
              help="Dressing depth, in % of the mean grain diameter or absolute.")
@_stage_options
def dress_cmd(snapshot, dressing, config_file, out, quiet, debug):
    """Dress SNAPSHOT (fired, or pressed: then fired first) and write DIR/dressed.npz."""
    from .dressing import dress
    from .firing import fire
    from .states.stages import save_dressed
    from .io.tables import write_json
    from .schema import dressing_record

    try:
        cfg = _config(config_file)
        if dressing is not None:
            cfg = replace(cfg, dressing=replace(cfg.dressing, **dressing_depth(dressing,
                                                                               "--dressing")))
        stage, state = _load_stage(snapshot, "fired")
        fired = fire(state, cfg.firing) if stage == "pressed" else state
        dressed = dress(fired, cfg.dressing)
    except USER_ERRORS as exc:
        _fail(exc, EXIT_USAGE, debug)
    Path(out).mkdir(parents=True, exist_ok=True)
    save_dressed(Path(out) / "dressed.npz", dressed, {"source": str(snapshot)})
    info = {"source": str(snapshot), **dressing_record(dressed)}
    write_json(Path(out) / "dress.json", info)
    click.echo(f"dressed {dressed.depth / MM:.4f} mm (F_t {dressed.dresser_force:.2f} N): "
               f"{info['particles_cut']} cut, {info['particles_pulled_out']} pulled out, "
               f"{info['particles_removed']} removed, {info['particles_loose']} loose; "
               f"{out}/dressed.npz")


def _surface_file_options(f):
    """How a measured surface file is read, prepared and sized (measure, compare)."""
    f = click.option("--spacing", default=None, type=float, metavar="MM",
                     help="Grid spacing of a CSV grid that does not say it.")(f)
    f = click.option("--downsample", default=1, show_default=True, type=click.IntRange(1),
                     metavar="K", help="For a large measured map: measure a copy averaged "
                     "over K x K nodes.")(f)
    f = click.option("--region", default=None, metavar="X0,Y0,X1,Y1",
                     help="For a large measured map: measure only this rectangle (mm from "
                     "its lower-left corner).")(f)
    f = click.option("--no-spike-filter", is_flag=True,
                     help="For a measured surface: keep spikes.")(f)
    f = click.option("--crop", default=0.0, show_default=True, type=click.FloatRange(min=0.0),
                     metavar="MM", help="For a measured surface: margin dropped on each side.")(f)
    f = click.option("--level", default="plane", show_default=True,
                     type=click.Choice(["none", "plane", "poly2", "envelope"]),
                     help="For a measured surface: the form removed: a plane or "
                     "polynomial fitted to the bond, or the plane of the grains' tops "
                     "(envelope: for a dressed wheel).")(f)
    f = click.option("--grain-diameter", default=None, type=float, metavar="MM",
                     help="For a measured surface: the expected grain diameter in mm "
                     "instead.")(f)
    f = click.option("--marking", default=None, help="For a measured surface: the wheel's "
                     "marking, whose grit gives the expected grain size (default: the "
                     "config's).")(f)
    return f


def _file_settings(cfg: RunConfig, grain_diameter, level, crop, no_spike_filter,
                   region=None, downsample=1):
    """(expected grain diameter m, preparation) of a measured surface file."""
    from .preprocess import PreprocessSettings

    if grain_diameter is not None:
        if not grain_diameter > 0:
            raise ValueError(f"--grain-diameter {grain_diameter:g} mm: must be positive")
        d = grain_diameter * MM
    else:
        d = cfg.mix().grains.d_mean
    box = None
    if region is not None:
        box = tuple(v * MM for v in _levels(region, "--region"))
        if len(box) != 4:
            raise click.BadParameter("expected four lengths in mm: X0,Y0,X1,Y1",
                                     param_hint="--region")
    prep = PreprocessSettings(crop=crop * MM, level=level,
                              spike_mads=None if no_spike_filter else
                              PreprocessSettings().spike_mads, region=box,
                              downsample=downsample)
    return d, prep


@main.command("measure", short_help="Measure a simulated snapshot or a measured surface.")
@click.argument("snapshot", type=click.Path(dir_okay=False))
@_surface_file_options
@_stage_options
def measure_cmd(snapshot, marking, grain_diameter, level, crop, no_spike_filter, spacing,
                region, downsample, config_file, out, quiet, debug):
    """Measure SNAPSHOT and write the summary, tables, surfaces and maps into DIR.

    SNAPSHOT is a simulated state (.npz: dressed; a pressed or fired one is first fired
    and dressed by the configuration) or a measured surface (.x3p, .csv, .xyz, and
    with the 'measured' extra .sur, .gwy, .vk4/6/7): prepared (levelled, spikes
    removed, holes filled), its grains found, and the same measures computed."""
    from .states.topography import FORMATS

    if Path(snapshot).suffix.lower() in FORMATS:
        _measure_file(snapshot, marking, grain_diameter, level, crop, no_spike_filter, spacing,
                      config_file, out, debug, region, downsample)
        return
    from .dressing import dress
    from .evaluation import measure
    from .firing import fire
    from .outputs.wheel_files import write_wheel_files
    from .pipeline import WheelOutcome

    t0 = time.perf_counter()
    try:
        cfg = _config(config_file)
        stage, state = _load_stage(snapshot, "dressed")
        fired = fire(state, cfg.firing) if stage == "pressed" else None
        dressed = state if stage == "dressed" else dress(fired or state, cfg.dressing)
        cfg = replace(cfg, firing=dressed.fired.settings, dressing=dressed.settings)
        m = measure(dressed, cfg.measures)
        outcome = WheelOutcome(snapshot=dressed.fired.snapshot, fired=dressed.fired,
                               dressed=dressed, measures=m,
                               wall_seconds={"total": time.perf_counter() - t0})
        summary = write_wheel_files(outcome, cfg, out, extra={"source": str(snapshot)})
    except USER_ERRORS as exc:
        _fail(exc, EXIT_USAGE, debug)
    _echo_summary(summary, out, time.perf_counter() - t0)


def _measure_file(path, marking, grain_diameter, level, crop, no_spike_filter, spacing,
                  config_file, out, debug, region=None, downsample=1) -> None:
    """``measure`` on a measured surface file."""
    from .outputs.measured_files import write_measured_files
    from .states.topography import read_surface
    from .measured import measure_surface

    t0 = time.perf_counter()
    try:
        cfg = _with_options(_config(config_file), marking=marking)
        d, prep = _file_settings(cfg, grain_diameter, level, crop, no_spike_filter, region,
                                 downsample)
        surface = read_surface(path, None if spacing is None else spacing * MM)
        m = measure_surface(surface, d, cfg.measures, prep)
        summary = write_measured_files(m, out)
    except USER_ERRORS as exc:
        _fail(exc, EXIT_USAGE, debug)
    for st in m.steps:
        click.echo(f"{st.name}: {st.detail}")
    for name in SURFACE_DEPTHS:
        lay = summary[name]
        click.echo(f"{name:14s} depth {lay['surface_depth_mm']:.4f} mm: "
                   f"{lay['static_grain_count_per_cm2']:.1f} grains/cm², mean protrusion "
                   f"{lay['mean_protrusion_mm']:.4f} mm, mean pore volume "
                   f"{lay['mean_pore_volume_mm3']:.3e} mm³")
    a = summary["areal"]
    click.echo(f"Sa / Sq / Sz {a['Sa_um']:.2f} / {a['Sq_um']:.2f} / {a['Sz_um']:.1f} um; "
               f"{summary['grains_found']} grains found; results in {out}/ "
               f"({time.perf_counter() - t0:.1f} s)")


def _quantity_option(value, kind: str, name: str):
    """A command-line quantity ("400mm", "10 m/min") in SI, or None."""
    from .quantities import parse_quantity

    return None if value is None else parse_quantity(value, kind, name)


@main.command("grind", short_help="Grind a workpiece with the wheel of a sample or a surface.")
@click.argument("source", type=click.Path())
@click.option("--wheel-diameter", default=None, metavar="LENGTH",
              help="d_s, e.g. 400mm [default: the config's, 400 mm].")
@click.option("--vs", "wheel_speed", default=None, metavar="SPEED",
              help="Wheel speed v_s, e.g. 30m/s [default: 30 m/s].")
@click.option("--vw", "work_speed", default=None, metavar="SPEED",
              help="Work speed v_w, e.g. 10m/min [default: 10 m/min].")
@click.option("--ae", "depth_of_cut", default=None, metavar="LENGTH",
              help="Depth of cut a_e, e.g. 10um [default: 10 µm].")
@click.option("--mode", default=None, type=click.Choice(["up", "down"]),
              help="Up-cut (conventional) or down-cut grinding [default: up].")
@click.option("--length", "work_length", default=None, metavar="LENGTH",
              help="Workpiece length along the grinding direction [default: 10 mm].")
@click.option("--width", "work_width", default=None, metavar="LENGTH",
              help="Workpiece width [default: 5 mm].")
@click.option("--grid", "grid_spacing", default=None, metavar="LENGTH",
              help="Workpiece grid spacing [default: 2 µm].")
@click.option("--workpiece-diameter", "workpiece_diameter", default=None, metavar="LENGTH",
              help="External cylindrical plunge grinding of a workpiece this thick (--ae "
                   "its infeed per turn) [default: surface grinding].")
@click.option("--min-chip", "min_chip", default=None, metavar="LENGTH",
              help="Minimum chip thickness: thinner chips are ploughed, not cut "
                   "[default: 0, off].")
@click.option("--pile-up", "pile_up", default=None, type=click.FloatRange(0.0, 1.0),
              help="Pile-up ratio: the share of each groove that flows into ridges beside "
                   "it (side flow; one thread) [default: 0, off].")
@click.option("--seed", default=0, show_default=True, type=int,
              help="Seed of the copies' shifts and turns round the wheel.")
@_surface_file_options
@_stage_options(out=None, out_help="Output folder [default: SOURCE/grinding for a run's "
                                   "folder, else grinding].")
def grind_cmd(source, wheel_diameter, wheel_speed, work_speed, depth_of_cut, mode, work_length,
              work_width, grid_spacing, workpiece_diameter, min_chip, pile_up, seed, marking,
              grain_diameter, level, crop,
              no_spike_filter, spacing, region, downsample, config_file, out, quiet, debug):
    """Grind a workpiece with the wheel whose surface SOURCE is: the output folder of
    `virtualwheel run` (its dressed.npz), a state file (.npz; pressed or fired ones are
    fired and dressed by the configuration first) or a measured surface file (its
    grains found as `measure` finds them). Writes summary.json, workpiece.x3p,
    grinding.png, grains.csv and chips.csv into DIR (by default a run folder's
    grinding/, so that the run's own files stay)."""
    import numpy as np

    from .config import settings_table
    from .grinding.stage import grind_patches
    from .grinding.wheel import patch_of_dressed, patch_of_measured
    from .outputs.grind_files import write_grind_files
    from .states.topography import FORMATS

    t0 = time.perf_counter()
    try:
        cfg = _with_options(_config(config_file), marking=marking)
        changes = {k: v for k, v in (
            ("wheel_diameter", _quantity_option(wheel_diameter, "length", "--wheel-diameter")),
            ("wheel_speed", _quantity_option(wheel_speed, "speed", "--vs")),
            ("work_speed", _quantity_option(work_speed, "speed", "--vw")),
            ("depth_of_cut", _quantity_option(depth_of_cut, "length", "--ae")),
            ("length", _quantity_option(work_length, "length", "--length")),
            ("width", _quantity_option(work_width, "length", "--width")),
            ("grid_spacing", _quantity_option(grid_spacing, "length", "--grid")),
            ("min_chip_thickness", _quantity_option(min_chip, "length", "--min-chip")),
            ("pile_up_ratio", pile_up),
            ("workpiece_diameter", _quantity_option(workpiece_diameter, "length",
                                                    "--workpiece-diameter")),
            ("mode", mode)) if v is not None}
        cfg = replace(cfg, grinding=replace(cfg.grinding, **changes))
        path = Path(source)
        if out is None:
            out = str(path / "grinding") if path.is_dir() else "grinding"
        if path.is_dir():
            path = path / "dressed.npz"
            if not path.is_file():
                raise ValueError(f"{source}: no dressed.npz (not an output folder of "
                                 "virtualwheel run, or one written before it kept the state)")
        if path.suffix.lower() in FORMATS:
            from .measured import measure_surface
            from .states.topography import read_surface

            d, prep = _file_settings(cfg, grain_diameter, level, crop, no_spike_filter, region,
                                     downsample)
            surface = read_surface(path, None if spacing is None else spacing * MM)
            patch = patch_of_measured(measure_surface(surface, d, cfg.measures, prep))
        else:
            from .dressing import dress
            from .firing import fire

            stage, state = _load_stage(str(path), "dressed")
            fired = fire(state, cfg.firing) if stage == "pressed" else None
            dressed = state if stage == "dressed" else dress(fired or state, cfg.dressing)
            patch = patch_of_dressed(dressed)
        result = grind_patches([patch], cfg.grinding, np.random.default_rng(seed))
        summary = write_grind_files(result, settings_table(cfg)["grinding"], str(source), out)
    except USER_ERRORS as exc:
        _fail(exc, EXIT_USAGE, debug)
    r = summary["grinding"]
    click.echo(f"Ra {r['Ra_um']:.3f} µm, Rz {r['Rz_um']:.2f} µm across (cut-off "
               f"{r['cutoff_mm']:g} mm, {r['profiles']} profiles); Sa {r['workpiece_Sa_um']:.3f} "
               f"µm; {r['active_grains']} grains cut in {r['cutting_passes']} passes, "
               f"{r['kinematic_cutting_edges_per_mm2']:.2f} kinematic edges/mm²; chips mean "
               f"{r['mean_chip_thickness_um']:.3f} µm, max {r['max_chip_thickness_um']:.3f} µm; "
               f"h_eq {r['equivalent_chip_thickness_um']:.4f} µm")
    if not quiet:
        click.echo(f"results in {out}/ ({time.perf_counter() - t0:.0f} s)")


@main.command("compare", short_help="Two surfaces side by side: every measure, and the curves.")
@click.argument("first", metavar="A", type=click.Path())
@click.argument("second", metavar="B", type=click.Path())
@_surface_file_options
@_stage_options
def compare_cmd(first, second, marking, grain_diameter, level, crop, no_spike_filter, spacing,
                region, downsample, config_file, out, quiet, debug):
    """Compare surfaces A and B, simulated or measured: each an output folder of `run`
    or `measure`, or a surface file (.x3p, .csv, .xyz, ...; measured as `measure FILE`
    does). Prints the table of every measure with B - A, and writes compare.csv,
    compare.json and compare.png (height distributions, Abbott-Firestone curves and
    grain counts against depth) into DIR.

    A surface file's expected grain size: --grain-diameter, else --marking, else the
    grain diameter of the other surface if that is a folder, else the config's marking."""
    from .compare import compare_surfaces, is_surface_file, surface_from_file, surface_from_output
    from .outputs.compare_files import comparison_text, write_comparison

    try:
        cfg = _with_options(_config(config_file), marking=marking)
        d, prep = _file_settings(cfg, grain_diameter, level, crop, no_spike_filter, region,
                                 downsample)
        paths = (first, second)
        folders = {p: surface_from_output(p) for p in paths if Path(p).is_dir()}
        if grain_diameter is None and marking is None and folders:
            d = next(iter(folders.values())).grain_diameter
        surfaces = []
        for p in paths:
            if p in folders:
                surfaces.append(folders[p])
                continue
            if not is_surface_file(p):
                raise ValueError(f"{p}: neither an output folder of run or measure nor a "
                                 "surface file")
            surfaces.append(surface_from_file(p, d, cfg.measures, prep,
                                              None if spacing is None else spacing * MM))
        a, b = surfaces
        rows = compare_surfaces(a, b)
        write_comparison(rows, a, b, out)
    except USER_ERRORS as exc:
        _fail(exc, EXIT_USAGE, debug)
    click.echo(comparison_text(rows, a, b))
    if not quiet:
        click.echo(f"compare.csv, compare.json, compare.png in {out}/")


CONVERT_TARGETS = (".npz", ".dump", ".data")


@main.command("convert", short_help="Convert a bed: snapshot <-> LAMMPS/LIGGGHTS dump or data.")
@click.argument("source", type=click.Path(dir_okay=False))
@click.argument("target", type=click.Path(dir_okay=False))
@click.option("--marking", default=None, help="The wheel's marking: its recipe gives the grain "
              "radii of a dumped bed, its density the data file's (default: the config's).")
@click.option("--config", "config_file", default=None, type=click.Path(dir_okay=False),
              help="TOML file of settings.")
@_frame_options
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def convert_cmd(source, target, marking, config_file, frame, length_unit, debug):
    """Convert SOURCE (a snapshot .npz, a text dump or a data file) into TARGET, by its
    suffix: .npz (snapshot), .dump (text dump: id type x y z radius grain_radius
    contacts, SI) or .data (data file, atom_style sphere, SI)."""
    from .states.frames import snapshot_to_frame
    from .io.lammps_files import write_data, write_dump
    from .states.snapshot import load_snapshot, save_snapshot

    try:
        suffix = Path(target).suffix.lower()
        if suffix not in CONVERT_TARGETS:
            raise click.UsageError(f"target {target!r}: expected a name ending in "
                                   f"{', '.join(CONVERT_TARGETS)}")
        cfg = _with_options(_config(config_file), marking=marking)
        if Path(source).suffix.lower() == ".npz":
            snap = load_snapshot(source)[0]
        else:
            snap = _imported(source, frame, length_unit, cfg)
        if suffix == ".npz":
            save_snapshot(target, snap, {"source": str(source)})
        elif suffix == ".dump":
            write_dump(target, [snapshot_to_frame(snap)])
        else:
            write_data(target, snapshot_to_frame(snap), cfg.mix().particle_density)
    except USER_ERRORS + (click.UsageError,) as exc:
        _fail(exc, EXIT_USAGE, debug)
    click.echo(f"{snap.count} particles: {source} -> {target}")


def _int_list(text: str | None, name: str) -> tuple[int, ...] | None:
    if text is None:
        return None
    vals = _levels(text, name)
    if any(v != int(v) for v in vals):
        raise click.BadParameter("expected whole numbers, e.g. 20,46,80", param_hint=name)
    return tuple(int(v) for v in vals)


def _quantity_list(text: str | None, kind: str, name: str) -> tuple[float, ...] | None:
    """Comma-separated quantities ("3m/min,10m/min") in SI, or None."""
    if text is None:
        return None
    return tuple(_quantity_option(p.strip(), kind, name) for p in text.split(",") if p.strip())


@main.command("study", short_help="Run a parameter study (grits x levels x dressings x seeds).")
@click.option("--preset", type=click.Choice(["paper", "quick"]), default=None,
              help="paper: the paper's whole study; quick: a small one for trying it out.")
@click.option("--config", "config_file", default=None, type=click.Path(dir_okay=False),
              help="TOML file with a [study] section and any run settings.")
@click.option("--grits", default=None, metavar="G1,G2,...", help="Grits, e.g. 20,46,80.")
@click.option("--levels-of-max", default=None, metavar="P1,P2,...",
              help="Compression levels in % of the maximum feasible compression.")
@click.option("--dressing", default=None, metavar="10%,0.1mm",
              help="Dressing depths at every level, comma-separated.")
@click.option("--seeds", default=None, metavar="S1,S2,...", help="Random seeds.")
@click.option("--work-speeds", default=None, metavar="3m/min,10m/min",
              help="Grind every dressed sample of the maximum level at these v_w.")
@click.option("--depths-of-cut", default=None, metavar="5um,10um",
              help="Grind every dressed sample of the maximum level at these a_e.")
@click.option("--n-edge", default=None, type=click.IntRange(3, 400),
              help="Particles along a mould edge.")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
              help="An existing Dask scheduler (default: a LocalCluster on this machine).")
@click.option("--threads", default=None, type=click.IntRange(1, 256),
              help="Engine threads per press (default: 2, or 1 on one core).")
@click.option("--workers", default=None, type=click.IntRange(1, 1024),
              help="LocalCluster worker processes (default: cores // threads).")
@click.option("--engine", default=None, type=click.Choice(ENGINES),
              help="Particle engine of the presses [default: embedded]; lammps runs each "
                   "press on one MPI rank in its worker.")
@click.option("--out", default="study", show_default=True, type=click.Path(file_okay=False),
              help="Output folder (also the cache: a rerun skips what is done).")
@click.option("--quiet", is_flag=True, help="No progress lines.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def study_cmd(preset, config_file, grits, levels_of_max, dressing, seeds, work_speeds,
              depths_of_cut, n_edge, scheduler, threads, workers, engine, out, quiet, debug):
    """Run a study on Dask; writes results.parquet, figures and report.html into --out."""
    from .report.html import write_report
    from .study.runner import run_study
    from .study.spec import StudySpec, load_study
    from .study.spec import preset as make_preset

    try:
        spec = make_preset(preset) if preset else StudySpec()
        if config_file:
            spec = load_study(config_file, spec)
        changes = {}
        if grits is not None:
            changes["grits"] = _int_list(grits, "--grits")
        if seeds is not None:
            changes["seeds"] = _int_list(seeds, "--seeds")
        if levels_of_max is not None:
            changes["levels_of_max"] = _levels(levels_of_max, "--levels-of-max")
        if dressing is not None:
            changes["dressings"] = tuple(p.strip() for p in dressing.split(",") if p.strip())
        if work_speeds is not None:
            changes["work_speeds"] = _quantity_list(work_speeds, "speed", "--work-speeds")
        if depths_of_cut is not None:
            changes["depths_of_cut"] = _quantity_list(depths_of_cut, "length", "--depths-of-cut")
        base = spec.base
        if n_edge is not None:
            base = replace(base, packing=replace(base.packing, n_edge=n_edge))
        if engine is not None:
            base = replace(base, run=replace(base.run, engine=engine))
            _check_engine(engine, 1)
        changes["base"] = base
        if threads is not None:
            changes["threads"] = threads
        spec = replace(spec, **changes)
        for g in spec.grits:
            spec.config(g, spec.seeds[0]).mix()  # every grit's marking checked before any work
    except USER_ERRORS as exc:
        _fail(exc, EXIT_USAGE, debug)
    t0 = time.perf_counter()
    say = (lambda line: None) if quiet else (lambda line: click.echo(line, err=True))
    n_points = len(spec.points())
    say(f"study: {len(spec.presses())} presses, {n_points} points, into {out}/")
    try:
        result = run_study(spec, out, scheduler=scheduler, workers=workers, progress=say)
        report, drawn, skipped = write_report(out)
    except SIM_ERRORS as exc:
        _fail(exc, EXIT_SIMULATION, debug)
    except USER_ERRORS + (OSError,) as exc:
        _fail(exc, EXIT_USAGE, debug)
    click.echo(f"{len(result.table)} rows in {out}/results.parquet ({result.computed} points "
               f"computed, {result.cached} from the cache); {len(drawn)} figures and "
               f"{report} ({time.perf_counter() - t0:.0f} s)")
    if len(result.grinding):
        click.echo(f"{len(result.grinding)} ground workpieces in {out}/grinding.parquet")
    _echo_findings(result.table, out)


def _echo_findings(table, out) -> None:
    from collections import Counter

    from .report.findings import VERDICTS, check_findings

    found = check_findings(table)
    for f in found:
        click.echo(f"  {f.verdict:<11} {f.statement}")
    counts = Counter(f.verdict for f in found)
    click.echo("the paper's findings: " + ", ".join(f"{counts[v]} {v}" for v in VERDICTS
                                                    if counts[v])
               + f" (evidence in {out}/findings.csv)")


@main.command("report", short_help="Redraw the figures and report.html of a finished study.")
@click.argument("study_dir", type=click.Path(file_okay=False))
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def report_cmd(study_dir, debug):
    """Redraw every figure and report.html of the study in STUDY_DIR from its tables."""
    from .report.html import write_report

    try:
        report, drawn, skipped = write_report(study_dir)
    except (OSError, ValueError, KeyError) as exc:
        _fail(exc, EXIT_USAGE, debug)
    click.echo(f"{len(drawn)} figures ({', '.join(drawn)}) and {report}"
               + (f"; not drawn for want of data: {', '.join(skipped)}" if skipped else ""))


@main.command("config", short_help="Show the default settings as a TOML file, or check one.")
@click.option("--show", is_flag=True, help="Print every setting with its default, commented.")
@click.option("--check", "check_file", default=None, type=click.Path(dir_okay=False),
              help="Read a TOML file and report whether it is valid.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def config_cmd(show, check_file, debug):
    """Print the defaults (--show) or check a configuration file (--check FILE)."""
    if check_file:
        try:
            load_config(check_file)
        except USER_ERRORS as exc:
            _fail(exc, EXIT_USAGE, debug)
        click.echo(f"{check_file}: valid")
    if show or not check_file:
        click.echo(show_config(), nl=False)


if __name__ == "__main__":  # pragma: no cover
    main()


if __name__ == "__main__":  # mpirun runs the ranks as python -m virtualwheel.cli
    main()
