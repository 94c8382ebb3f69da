"""sphvortex: particle methods for fluids.

Weakly compressible SPH, the hybrid viscous vortex method and the mean-field
particle models of Colagrossi, Graziani & Pulvirenti, "Particles for fluids:
SPH versus vortex methods", MEMOCS 2 (2014).

The public surface is this module: ``import sphvortex as sv``.
"""

# first, before numpy loads its BLAS (see the module)
from . import _blas_threads  # noqa: F401
from ._version import __version__
from .api import run
from .cases import Case, Figure, cases
from .config import Param, resolve
from .core import rng, schedules
from .core.integrators import Integrator, integrators
from .core.kernels import Kernel, get_kernel, kernels
from .core.model import Model
from .errors import ConfigError, SimulationError, SphVortexError
from .io.rundir import RunDir
from .simulation import Simulation

__all__ = [
    "Case",
    "ConfigError",
    "Figure",
    "Integrator",
    "Kernel",
    "Model",
    "Param",
    "RunDir",
    "Simulation",
    "SimulationError",
    "SphVortexError",
    "__version__",
    "cases",
    "get_kernel",
    "integrators",
    "kernels",
    "resolve",
    "rng",
    "run",
    "schedules",
]
