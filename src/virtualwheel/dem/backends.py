"""The particle engines a run can use, by name: ``embedded`` (this package's numba
engine, dem.engine) and ``lammps`` (LAMMPS through its Python module, under MPI
with ``--np``; dem.lammps_engine, an optional extra)."""

from __future__ import annotations

from .engine import EngineFactory, Simulation

__all__ = ["ENGINES", "engine_factory"]

ENGINES = ("embedded", "lammps")


def engine_factory(name: str) -> EngineFactory:
    """The class that makes simulations of engine ``name``."""
    if name == "embedded":
        return Simulation
    if name == "lammps":
        from .lammps_engine import LammpsSimulation, _load_lammps  # noqa: PLC0415 (optional)

        _load_lammps()  # a clear error now if it is not installed
        return LammpsSimulation
    raise ValueError(f"engine {name!r}: expected one of {', '.join(ENGINES)}")
