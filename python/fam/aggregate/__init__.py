"""Fractal-like aggregates of identical spheres for FAM impacts (docs/aggregates.md).

Modules
-------
tunable         tunable particle-cluster aggregation at prescribed D_f, k_f (Filippov 2000)
bd              the paper's Brownian-dynamics particle-cluster aggregation (control sphere)
fractal         D_f estimators (R_g-N over sub-clusters, pair correlation, box counting)
generate        one entry point for both methods (:func:`generate_aggregate`)
datafile_build  aggregate -> LAMMPS data file contents (bonds, topology, capacities)
population      populations of aggregates + manifest.json
spatial_hash    grid hash for overlap queries during growth
cli             ``fam generate``, ``fam population``, ``fam fractal``
"""

from .generate import METHODS, Aggregate, generate_aggregate
from .tunable import default_kf, tunable_aggregate

__all__ = ["METHODS", "Aggregate", "generate_aggregate", "default_kf", "tunable_aggregate"]
