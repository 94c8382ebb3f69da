"""Weakly compressible SPH (Section 3.1 of the paper).

- :mod:`~sphvortex.sph.scheme`: the model, :data:`schemes` ``plain``,
  ``delta``, ``delta-plus``;
- :mod:`~sphvortex.sph.domain`: the box of the computation, :class:`Domain`;
- :mod:`~sphvortex.sph.pair_lists`: neighbour lists kept from step to step;
- :mod:`~sphvortex.sph.timestep`: the time step limit;
- :mod:`~sphvortex.sph.observation`: diagnostics, wall loads and output of the model;
- :mod:`~sphvortex.sph.eos`: equation of state (3-1) and its inverse;
- :mod:`~sphvortex.sph.particles`: particle arrays with global ids;
- :mod:`~sphvortex.sph.lattice`: initial lattice fills;
- :mod:`~sphvortex.sph.ghosts`: solid walls by fixed ghost particles (Marrone et al. 2011);
- :mod:`~sphvortex.sph.loads`: body loads helpers (confined added mass);
- :mod:`~sphvortex.sph.packing`: particle packing (Colagrossi et al. 2012);
- :mod:`~sphvortex.sph.volumes`: kernel-summation volumes and their spread;
- :mod:`~sphvortex.sph.equations`: the numba pair loops.
"""

from .domain import Domain
from .eos import QuadraticEOS, sound_speed
from .ghosts import GhostLayer, Motion, Wall
from .lattice import Lattice, box_lattice, fill
from .loads import added_mass_coefficient
from .packing import pack
from .particles import IdAllocator, Particles
from .scheme import WCSPH, Delta, DeltaPlus, Plain, schemes
from .timestep import stable_timestep

__all__ = [
    "WCSPH",
    "Delta",
    "DeltaPlus",
    "Domain",
    "GhostLayer",
    "IdAllocator",
    "Lattice",
    "Motion",
    "Particles",
    "Plain",
    "QuadraticEOS",
    "Wall",
    "added_mass_coefficient",
    "box_lattice",
    "fill",
    "pack",
    "schemes",
    "sound_speed",
    "stable_timestep",
]
