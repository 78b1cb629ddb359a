"""Typed failures of the particle engine: each says what went wrong and what to change."""

__all__ = [
    "DemError",
    "ParticleEscapedError",
    "NeighbourBufferFullError",
    "NonFiniteStateError",
    "UnsafeTimeStepError",
]


class DemError(RuntimeError):
    """Base class of engine failures."""


class ParticleEscapedError(DemError):
    """A particle left the mould (or fell through a wall)."""


class NeighbourBufferFullError(DemError):
    """A particle has more neighbours than the list allows: the packing collapsed."""


class NonFiniteStateError(DemError):
    """A position, velocity or force became NaN or infinite."""


class UnsafeTimeStepError(DemError):
    """The time step is too large for the stiffness of the contacts."""
