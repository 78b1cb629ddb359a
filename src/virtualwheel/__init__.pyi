"""Type stub of the lazily loaded public API: every name of ``_EXPORTS`` from its
module (tests/test_api.py keeps the two the same)."""

from __future__ import annotations

from .compression import (
    CompressionError as CompressionError,
    CompressionResult as CompressionResult,
    CompressionSettings as CompressionSettings,
    ReadingStop as ReadingStop,
    press as press,
)
from .config import (
    ConfigError as ConfigError,
    RunConfig as RunConfig,
    load_config as load_config,
    with_overrides as with_overrides,
)
from .core_readings import CORE_CRITERIA as CORE_CRITERIA
from .dem.errors import DemError as DemError
from .dem.lammps_engine import LammpsUnavailableError as LammpsUnavailableError
from .dressing import (
    DressedBody as DressedBody,
    DressingSettings as DressingSettings,
    dress as dress,
)
from .firing import FiredBody as FiredBody, FiringSettings as FiringSettings, fire as fire
from .grains import (
    GrainSizeDistribution as GrainSizeDistribution,
    GrainSizeError as GrainSizeError,
    Recipe as Recipe,
)
from .grinding.kinematics import GrindingSettings as GrindingSettings
from .grinding.stage import GrindingResult as GrindingResult, grind_patches as grind_patches
from .grinding.wheel import (
    patch_of_dressed as patch_of_dressed,
    patch_of_measured as patch_of_measured,
)
from .measuring.height_map import MeasuredSurface as MeasuredSurface
from .measuring.measured_surface import (
    SurfaceMeasures as SurfaceMeasures,
    measure_surface as measure_surface,
)
from .measuring.wheel import (
    MeasureSettings as MeasureSettings,
    WheelMeasures as WheelMeasures,
    measure as measure,
)
from .mix import (
    Mix as Mix,
    MouldSettings as MouldSettings,
    UnmodelledBondError as UnmodelledBondError,
    mix_of as mix_of,
)
from .packing import (
    PackingError as PackingError,
    PackingResult as PackingResult,
    PackingSettings as PackingSettings,
    pour as pour,
)
from .pipeline import (
    GroundOutcome as GroundOutcome,
    PressJob as PressJob,
    PressOutcome as PressOutcome,
    SurfaceOutcome as SurfaceOutcome,
    WheelOutcome as WheelOutcome,
    measure_state as measure_state,
    run as run,
    run_press as run_press,
)
from .schema import measured_summary as measured_summary
from .spec import (
    MarkingError as MarkingError,
    WheelSpec as WheelSpec,
    parse_marking as parse_marking,
)
from .states.snapshot import (
    Snapshot as Snapshot,
    SnapshotFormatError as SnapshotFormatError,
    load_snapshot as load_snapshot,
    save_snapshot as save_snapshot,
)
from .states.stages import (
    dressed_state as dressed_state,
    fired_state as fired_state,
    load_dressed as load_dressed,
    load_fired as load_fired,
    load_state as load_state,
)
from .states.topography import read_surface as read_surface

__version__: str
__all__: list[str]
