"""Inverse kinematics: the particle filter of sections 3-4 and the Jacobian baseline.

* :class:`ParticleFilterIK` -- the filter, one method per stage of section 4;
* :func:`solve_ik` -- one call for one target or many;
* :class:`IKResult` -- what a solve returns;
* :mod:`pfik.ik.jacobian` -- the pseudo-inverse with a null-space secondary
  task of section 2.1, kept to compare with;
* :mod:`pfik.ik.resampling` -- filterpy's resampling schemes, guarded and seeded.

Lengths are in scene units and angles in radians.

Examples
--------
>>> from pfik.ik import solve_ik
>>> solve_ik([1.0, 0.8, 0.6], (1.2, 0.9), tolerance=1e-6, rng=0).success
True
"""

from pfik.ik import jacobian
from pfik.ik.jacobian import solve_jacobian
from pfik.ik.particle_filter import ParticleFilterIK
from pfik.ik.resampling import SCHEMES, Resampler, effective_sample_size, resample
from pfik.ik.result import REASONS, IKResult, IterationRecord
from pfik.ik.solve import solve_ik

__all__ = [
    "REASONS",
    "SCHEMES",
    "IKResult",
    "IterationRecord",
    "ParticleFilterIK",
    "Resampler",
    "effective_sample_size",
    "jacobian",
    "resample",
    "solve_ik",
    "solve_jacobian",
]
