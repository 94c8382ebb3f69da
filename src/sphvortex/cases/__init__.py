"""Registered cases; importing this package registers them all."""

from . import cylinder_pair, vm_cases, vortex_patches  # noqa: F401
from .base import Case, Figure, cases
from .body import BodyFlow  # noqa: F401
from .cylinder import Cylinder, ImpulsiveCylinder  # noqa: F401
from .meanfield_cases import MeanFieldConvergence  # noqa: F401
from .sph_bodies import MovingCylinder  # noqa: F401
from .sph_cases import TaylorGreen  # noqa: F401
from .sph_open import ChannelFlow  # noqa: F401
from .sph_packing import SPHPacking  # noqa: F401

__all__ = ["Case", "Figure", "cases"]
