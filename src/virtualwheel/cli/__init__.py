"""The command line: ``virtualwheel press | run | fire | dress | measure | grind |
compare | convert | study | report | config``.

Short command bodies over the library: the run folders' checkpoints (:mod:`..runs`),
the states (:mod:`..states.stages`), the pipeline and the writers of :mod:`..outputs`;
the options they share, and how a command ends on an error, in :mod:`.options`. A
user's mistake (a bad marking, a bad option) ends with one line on stderr and exit
code 2; a simulation that cannot go on ends with one line and exit code 3
(:data:`EXIT_CODES`). ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import time
from pathlib import Path

import click

from .. import __version__
from ..config import RunConfig, load_config, show_config, with_overrides
from ..dem.backends import ENGINES, engine_factory
from ..dem.lammps_engine import finish_ranks, is_root
from ..units import MM
from .options import (EXIT_CODES, EXIT_SIMULATION, EXIT_USAGE, GRINDING_KEYS, GRINDING_OPTIONS,
                      checkpoint_options, cli_command, common_options, config_of, dump_options,
                      engine_options, file_settings, frame_options, grinding_options, numbers,
                      progress_of, quantities, quantity, sample_options, sized,
                      surface_file_options, whole)

__all__ = ["main", "EXIT_CODES", "EXIT_SIMULATION", "EXIT_USAGE"]

DEFAULT_PRESS_LEVELS_OF_MAX = (0.0, 25.0, 50.0, 75.0, 100.0)
"""The snapshots of ``press`` where neither the options nor the config name levels."""
CONVERT_TARGETS = (".npz", ".dump", ".data")


def _start_run(command: str, cfg_of, resume_dir, out, ranks, every, given: dict):
    """(config, press job, out, checkpoints) of a run that checkpoints: a new one from its
    options (``cfg_of()``), or the killed one in ``resume_dir``; relaunched under MPI
    when asked. ``press`` presses to its snapshot levels, ``run`` to its one level."""
    from ..pipeline import job_digest, press_job, press_job_of
    from ..runs import open_checkpoints, relaunch_under_mpi, resumed_config

    if resume_dir is not None:
        named = [("MARKING" if k == "marking" else f"--{k.replace('_', '-')}")
                 for k, v in given.items() if v is not None]
        if named:
            raise click.UsageError(f"--resume takes the run's settings from DIR: give "
                                   f"{', '.join(named)} only to a new run")
        cfg, out = resumed_config(resume_dir, command), resume_dir
    else:
        cfg = cfg_of()
    if ranks > 1 and cfg.run.engine != "lammps":
        raise ValueError("--np needs --engine lammps (the embedded engine uses --threads)")
    engine_factory(cfg.run.engine)  # a clear error before any work if it is missing
    relaunch_under_mpi(ranks)
    job = press_job(cfg) if command == "press" else press_job_of(cfg)
    ckpt = open_checkpoints(out, job_digest(job), cfg.run.checkpoint_every
                            if every is None else every, cfg, command, new=resume_dir is None)
    return cfg, job, out, ckpt


@click.group()
@click.version_option(__version__, prog_name="virtualwheel")
def main() -> None:
    """virtualwheel: simulate how a vitrified grinding wheel is made and measure it."""


@main.command("press", short_help="Pour and press a sample of a wheel marking.")
@click.argument("marking", required=False)
@click.option("--levels", default=None, metavar="P1,P2,...",
              help="Snapshot levels in % compression, e.g. 1,2,5.")
@click.option("--levels-of-max", default=None, metavar="P1,P2,...",
              help="Snapshot levels in % of the maximum feasible compression "
                   "(default 0,25,50,75,100 when neither these nor the config's are given).")
@sample_options
@click.option("--grains", default=None, metavar="MEAN,SIGMA,MIN,MAX",
              help="Grain diameters in mm (truncated normal) instead of the grit's Table 2 row.")
@engine_options
@checkpoint_options
@common_options()
@cli_command
def press_cmd(marking, levels, levels_of_max, seed, threads, n_edge, grains, config_file, out,
              engine, ranks, resume_dir, checkpoint_every, quiet, debug):
    """Pour and press a sample of MARKING (e.g. A46K5V; default: the config's) to its maximum
    feasible compression. The run saves checkpoints; a killed one continues with
    --resume DIR."""
    from ..outputs.press_files import press_text, write_press_files
    from ..pipeline import run_press
    from ..runs import finish_checkpoints

    def new() -> RunConfig:
        cfg = config_of(config_file, marking=marking, seed=seed, threads=threads, n_edge=n_edge,
                        engine=engine, levels_percent=numbers(levels, "--levels"),
                        levels_of_max_percent=numbers(levels_of_max, "--levels-of-max"),
                        grains=sized(grains, "--grains", 4, "four sizes in mm: "
                                     "MEAN,SIGMA,MIN,MAX", MM))
        c = cfg.compression
        return cfg if c.levels_percent or c.levels_of_max_percent else with_overrides(
            cfg, levels_of_max_percent=DEFAULT_PRESS_LEVELS_OF_MAX)
    t0 = time.perf_counter()
    cfg, job, out, ckpt = _start_run("press", new, resume_dir, out, ranks, checkpoint_every, dict(
        marking=marking, levels=levels, levels_of_max=levels_of_max, seed=seed, threads=threads,
        n_edge=n_edge, grains=grains, config=config_file, engine=engine))
    outcome = run_press(job, progress_of(quiet), ckpt)
    if is_root():
        summary = write_press_files(outcome, out)
        finish_checkpoints(ckpt)
        click.echo(f"{press_text(outcome)}\n{len(summary['snapshots'])} snapshots, results "
                   f"in {out}/ ({time.perf_counter() - t0:.0f} s)")
    finish_ranks()


def _imported(path: str, frame: int, length_unit: str, cfg: RunConfig):
    """The snapshot of a dumped or saved bed; grain radii by the recipe's shell factor."""
    from ..io.lammps_files import read_particles
    from ..states.frames import frame_to_snapshot

    return frame_to_snapshot(read_particles(path, frame), cfg.mix().recipe.shell_factor,
                             length_unit, label=Path(path).stem)


def _echo_summary(summary: dict, out: str, seconds: float) -> None:
    from ..outputs.wheel_files import print_table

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
@sample_options
@engine_options
@dump_options
@checkpoint_options
@common_options()
@cli_command
def run_cmd(marking, compression, compression_of_max, dressing, seed, threads, n_edge,
            engine, ranks, from_dump, frame, length_unit, resume_dir, checkpoint_every,
            config_file, out, quiet, debug):
    """Pour, press, fire, dress and measure a sample of MARKING (default: the config's).
    With --from-dump, fire, dress and measure a bed pressed elsewhere (LAMMPS,
    LIGGGHTS) instead; MARKING then gives the grit, bond and recipe. The pour and
    press save checkpoints; a killed run continues with --resume DIR."""
    from ..outputs.wheel_files import write_run_files, write_wheel_files
    from ..pipeline import finish_wheel, run_wheel
    from ..runs import finish_checkpoints

    t0 = time.perf_counter()
    options = dict(marking=marking, seed=seed, threads=threads, n_edge=n_edge, engine=engine,
                   compression_percent=compression, dressing=dressing,
                   compression_of_max_percent=compression_of_max)
    if from_dump:
        cfg = config_of(config_file, **options)
        outcome = finish_wheel(_imported(from_dump, frame, length_unit, cfg), cfg,
                               progress_of(quiet))
        summary = write_wheel_files(outcome, cfg, out, extra={"source": str(from_dump)})
        return _echo_summary(summary, out, time.perf_counter() - t0)
    cfg, _, out, ckpt = _start_run("run", lambda: config_of(config_file, **options), resume_dir,
                                   out, ranks, checkpoint_every,
                                   {**options, "config": config_file})
    outcome = run_wheel(cfg, progress_of(quiet), ckpt)
    if is_root():
        summary = write_run_files(outcome, cfg, out)
        finish_checkpoints(ckpt)
        _echo_summary(summary, out, time.perf_counter() - t0)
    finish_ranks()


@main.command("fire", short_help="Fire a saved snapshot: necks grow, particles shrink.")
@click.argument("snapshot", type=click.Path(dir_okay=False), required=False)
@click.option("--marking", default=None, help="The wheel's marking, for a bed from a dump "
              "(its recipe gives the grain radii; default: the config's).")
@dump_options
@common_options()
@cli_command
def fire_cmd(snapshot, marking, from_dump, frame, length_unit, config_file, out, quiet, debug):
    """Fire SNAPSHOT (a .npz of virtualwheel press), or with --from-dump a bed pressed by
    LAMMPS or LIGGGHTS, and write DIR/fired.npz, necks.vtp and fire.json."""
    from ..firing import fire
    from ..outputs.stage_files import fired_text, write_fired_files
    from ..states.stages import load_stage
    from ..states.snapshot import load_snapshot

    if (snapshot is None) == (from_dump is None):
        raise click.UsageError("give a SNAPSHOT or --from-dump FILE (one of them)")
    cfg = config_of(config_file, marking=marking)
    if from_dump:
        snap = _imported(from_dump, frame, length_unit, cfg)
    elif (stage := load_stage(snapshot)) != "pressed":
        raise click.UsageError(f"{snapshot} is already {stage}")
    else:
        snap = load_snapshot(snapshot)[0]
    info = write_fired_files(fire(snap, cfg.firing), str(snapshot or from_dump), out)
    click.echo(fired_text(info, out))


@main.command("dress", short_help="Dress a fired (or pressed) snapshot.")
@click.argument("snapshot", type=click.Path(dir_okay=False))
@click.option("--dressing", default=None, metavar="10%|0.1mm",
              help="Dressing depth, in % of the mean grain diameter or absolute.")
@common_options()
@cli_command
def dress_cmd(snapshot, dressing, config_file, out, quiet, debug):
    """Dress SNAPSHOT (fired, or pressed: then fired first) and write DIR/dressed.npz and
    dress.json."""
    from ..dressing import dress
    from ..outputs.stage_files import dressed_text, write_dressed_files
    from ..states.stages import fired_state

    cfg = config_of(config_file, dressing=dressing)
    dressed = dress(fired_state(snapshot, cfg.firing), cfg.dressing)
    click.echo(dressed_text(write_dressed_files(dressed, str(snapshot), out), out))


@main.command("measure", short_help="Measure a simulated snapshot or a measured surface.")
@click.argument("snapshot", type=click.Path(dir_okay=False))
@surface_file_options
@common_options()
@cli_command
def measure_cmd(snapshot, config_file, out, quiet, debug, **file_options):
    """Measure SNAPSHOT and write the summary, tables, surfaces and maps into DIR.

    SNAPSHOT is a simulated state (.npz: dressed; a pressed or fired one is first fired
    and dressed by the configuration) or a measured surface (.x3p, .csv, .xyz, and
    with the 'measured' extra .sur, .gwy, .vk4/6/7): prepared (levelled, spikes
    removed, holes filled), its grains found, and the same measures computed."""
    from dataclasses import replace

    from ..states.topography import FORMATS

    t0 = time.perf_counter()
    cfg = config_of(config_file, marking=file_options["marking"])
    if Path(snapshot).suffix.lower() in FORMATS:
        from ..measuring.measured_surface import measure_surface
        from ..outputs.measured_files import measured_text, write_measured_files
        from ..states.topography import read_surface

        d, prep, spacing = file_settings(cfg, file_options)
        m = measure_surface(read_surface(snapshot, spacing), d, cfg.measures, prep)
        write_measured_files(m, out)
        return click.echo(f"{measured_text(m)}; results in {out}/ "
                          f"({time.perf_counter() - t0:.1f} s)")
    from ..outputs.wheel_files import write_wheel_files
    from ..pipeline import measure_state

    outcome = measure_state(snapshot, cfg)
    cfg = replace(cfg, firing=outcome.fired.settings, dressing=outcome.dressed.settings)
    summary = write_wheel_files(outcome, cfg, out, extra={"source": str(snapshot)})
    _echo_summary(summary, out, time.perf_counter() - t0)


@main.command("grind", short_help="Grind a workpiece with the wheel of a sample or a surface.")
@click.argument("source", type=click.Path())
@grinding_options
@click.option("--mode", default=None, type=click.Choice(["up", "down"]),
              help="Up-cut (conventional) or down-cut grinding [default: up].")
@click.option("--pile-up", "pile_up", default=None, type=click.FloatRange(0.0, 1.0),
              help="Pile-up ratio: the share of each groove that flows into ridges beside "
                   "it (side flow; one thread) [default: 0, off].")
@click.option("--seed", default=0, show_default=True, type=int,
              help="Seed of the copies' shifts and turns round the wheel.")
@surface_file_options
@common_options(out=None, out_help="Output folder [default: SOURCE/grinding for a run's "
                                  "folder, else grinding].")
@cli_command
def grind_cmd(source, mode, pile_up, seed, config_file, out, quiet, debug, **options):
    """Grind a workpiece with the wheel whose surface SOURCE is: the output folder of
    `virtualwheel run` (its dressed.npz), a state file (.npz; pressed or fired ones are
    fired and dressed by the configuration first) or a measured surface file (its
    grains found as `measure` finds them). Writes summary.json, workpiece.x3p,
    grinding.png, grains.csv and chips.csv into DIR (by default a run folder's
    grinding/, so that the run's own files stay)."""
    import numpy as np

    from ..config import settings_table
    from ..grinding.stage import grind_patches
    from ..pipeline import wheel_patch_of
    from ..outputs.grind_files import grind_text, write_grind_files

    t0 = time.perf_counter()
    changes = {name: quantity(options[name], kind, flag)
               for flag, name, kind, _ in GRINDING_OPTIONS if options[name] is not None}
    changes.update({k: v for k, v in (("mode", mode), ("pile_up_ratio", pile_up))
                    if v is not None})
    file_options = {k: options[k] for k in options if k not in GRINDING_KEYS}
    cfg = config_of(config_file, marking=file_options["marking"], grinding=changes)
    out = out or (str(Path(source) / "grinding") if Path(source).is_dir() else "grinding")
    patch = wheel_patch_of(source, cfg, *file_settings(cfg, file_options))
    result = grind_patches([patch], cfg.grinding, np.random.default_rng(seed))
    write_grind_files(result, settings_table(cfg)["grinding"], str(source), out)
    click.echo(grind_text(result))
    if not quiet:
        click.echo(f"results in {out}/ ({time.perf_counter() - t0:.0f} s)")


@main.command("compare", short_help="Two surfaces side by side: every measure, and the curves.")
@click.argument("first", metavar="A", type=click.Path())
@click.argument("second", metavar="B", type=click.Path())
@surface_file_options
@common_options()
@cli_command
def compare_cmd(first, second, config_file, out, quiet, debug, **file_options):
    """Compare surfaces A and B, simulated or measured: each an output folder of `run`
    or `measure`, or a surface file (.x3p, .csv, .xyz, ...; measured as `measure FILE`
    does). Prints the table of every measure with B - A, and writes compare.csv,
    compare.json and compare.png (height distributions, Abbott-Firestone curves and
    grain counts against depth) into DIR.

    A surface file's expected grain size: --grain-diameter, else --marking, else the
    grain diameter of the other surface if that is a folder, else the config's marking."""
    from ..measuring.compare import compare_surfaces, surfaces_of
    from ..outputs.compare_files import comparison_text, write_comparison

    cfg = config_of(config_file, marking=file_options["marking"])
    d, prep, spacing = file_settings(cfg, file_options)
    guess = file_options["grain_diameter"] is None and file_options["marking"] is None
    a, b = surfaces_of((first, second), d, cfg.measures, prep, spacing, diameter_of_folder=guess)
    rows = compare_surfaces(a, b)
    write_comparison(rows, a, b, out)
    click.echo(comparison_text(rows, a, b))
    if not quiet:
        click.echo(f"compare.csv, compare.json, compare.png in {out}/")


@main.command("convert", short_help="Convert a bed: snapshot <-> LAMMPS/LIGGGHTS dump or data.")
@click.argument("source", type=click.Path(dir_okay=False))
@click.argument("target", type=click.Path(dir_okay=False))
@click.option("--marking", default=None, help="The wheel's marking: its recipe gives the grain "
              "radii of a dumped bed, its density the data file's (default: the config's).")
@frame_options
@common_options(out=False, quiet=False)
@cli_command
def convert_cmd(source, target, marking, config_file, frame, length_unit, debug):
    """Convert SOURCE (a snapshot .npz, a text dump or a data file) into TARGET, by its
    suffix: .npz (snapshot), .dump (text dump: id type x y z radius grain_radius
    contacts, SI) or .data (data file, atom_style sphere, SI)."""
    from ..io.lammps_files import write_data, write_dump
    from ..states.frames import snapshot_to_frame
    from ..states.snapshot import load_snapshot, save_snapshot

    suffix = Path(target).suffix.lower()
    if suffix not in CONVERT_TARGETS:
        raise click.UsageError(f"target {target!r}: expected a name ending in "
                               f"{', '.join(CONVERT_TARGETS)}")
    cfg = config_of(config_file, marking=marking)
    snap = load_snapshot(source)[0] if Path(source).suffix.lower() == ".npz" else \
        _imported(source, frame, length_unit, cfg)
    if suffix == ".npz":
        save_snapshot(target, snap, {"source": str(source)})
    elif suffix == ".dump":
        write_dump(target, [snapshot_to_frame(snap)])
    else:
        write_data(target, snapshot_to_frame(snap), cfg.mix().particle_density)
    click.echo(f"{snap.count} particles: {source} -> {target}")


@main.command("study", short_help="Run a parameter study (grits x levels x dressings x seeds).")
@click.option("--preset", type=click.Choice(["paper", "quick"]), default=None,
              help="paper: the paper's whole study; quick: a small one for trying it out.")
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
@common_options(out="study",
                out_help="Output folder (also the cache: a rerun skips what is done).")
@cli_command
def study_cmd(preset, config_file, grits, levels_of_max, dressing, seeds, work_speeds,
              depths_of_cut, n_edge, scheduler, threads, workers, engine, out, quiet, debug):
    """Run a study on Dask; writes results.parquet, figures and report.html into --out."""
    from ..report.html import study_text, write_report
    from ..study.runner import run_study
    from ..study.spec import StudySpec, load_study
    from ..study.spec import preset as make_preset

    spec = make_preset(preset) if preset else StudySpec()
    spec = (load_study(config_file, spec) if config_file else spec).with_options(
        grits=whole(grits, "--grits"), seeds=whole(seeds, "--seeds"),
        levels_of_max=numbers(levels_of_max, "--levels-of-max"),
        dressings=None if dressing is None else tuple(filter(None, map(
            str.strip, dressing.split(",")))),
        work_speeds=quantities(work_speeds, "speed", "--work-speeds"),
        depths_of_cut=quantities(depths_of_cut, "length", "--depths-of-cut"),
        threads=threads, n_edge=n_edge, engine=engine)
    if engine is not None:
        engine_factory(engine)
    t0 = time.perf_counter()
    say = (lambda line: None) if quiet else (lambda line: click.echo(line, err=True))
    say(f"study: {len(spec.presses())} presses, {len(spec.points())} points, into {out}/")
    result = run_study(spec, out, scheduler=scheduler, workers=workers, progress=say)
    report, drawn, _ = write_report(out)
    click.echo(study_text(result, out, report, drawn, time.perf_counter() - t0))


@main.command("report", short_help="Redraw the figures and report.html of a finished study.")
@click.argument("study_dir", type=click.Path(file_okay=False))
@common_options(out=False, config=False, quiet=False)
@cli_command
def report_cmd(study_dir, debug):
    """Redraw every figure and report.html of the study in STUDY_DIR from its tables."""
    from ..report.html import write_report

    report, drawn, skipped = write_report(study_dir)
    click.echo(f"{len(drawn)} figures ({', '.join(drawn)}) and {report}"
               + (f"; not drawn for want of data: {', '.join(skipped)}" if skipped else ""))


@main.command("config", short_help="Show the default settings as a TOML file, or check one.")
@click.option("--show", is_flag=True, help="Print every setting with its default, commented.")
@click.option("--check", "check_file", default=None, type=click.Path(dir_okay=False),
              help="Read a TOML file and report whether it is valid.")
@common_options(out=False, config=False, quiet=False)
@cli_command
def config_cmd(show, check_file, debug):
    """Print the defaults (--show) or check a configuration file (--check FILE)."""
    if check_file:
        load_config(check_file)
        click.echo(f"{check_file}: valid")
    if show or not check_file:
        click.echo(show_config(), nl=False)

