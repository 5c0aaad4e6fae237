"""Impact campaigns: config, in-process driver, MPI task farm, SQLite results store.

* :mod:`fam.campaign.config` -- cases x velocities x aggregates x orientations, seeds, keys;
* :mod:`fam.campaign.driver` -- one impact through ``inputs/impact.in`` in-process;
* :mod:`fam.campaign.mpi` -- serial or ``mpirun -np K`` master/worker execution;
* :mod:`fam.campaign.store` -- the resumable SQLite store (CSV / Parquet export);
* :mod:`fam.campaign.stats` -- per-(case, U) means and standard deviations.
"""

from fam.campaign.config import CampaignConfig, Task, orientation_seed  # noqa: F401
from fam.campaign.store import ResultStore  # noqa: F401
