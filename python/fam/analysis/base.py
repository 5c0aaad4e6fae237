"""MDAnalysis analysis class for fragments of an impacted aggregate.

:class:`FragmentAnalysis` follows the MDAnalysis life cycle (``_prepare``,
``_single_frame``, ``_conclude``; ``run(verbose=True)`` shows MDAnalysis's progress bar) and
fills ``results``.  The physics is in :func:`fam.analysis.fragments.analyze_state`.
"""

from __future__ import annotations

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase

from fam.analysis.fragments import State, analyze_state
from fam.analysis.readers import state_from_universe

_SCALARS = ("n_particles", "n_fragments", "largest_fragment", "rg_mean", "n_bonds", "zeta",
            "n_wall_bonds", "n_wall_bonded", "n_rebound", "n_deposited")
_INITIAL = ("rg_ratio", "zeta_ratio", "bonds_broken", "bonds_formed")


class FragmentAnalysis(AnalysisBase):
    """Fragments, R_g and coordination number of an aggregate, frame by frame.

    Bonds come from the Universe's topology (a data file's ``Bonds`` section); each frame's
    positions and velocities are analysed with that bond set.  For a single data file (one
    frame) this is the state after the impact.

    Parameters
    ----------
    universe : MDAnalysis.Universe
        FAM layout (open with :func:`fam.analysis.readers.open_universe`, which keeps nm and
        nm/ns).
    initial : MDAnalysis.Universe or State, optional
        State before the impact; enables ``rg_ratio``, ``zeta_ratio``, ``regime`` and the
        bond changes.
    sphere_radius : float, optional
        FracVAL sphere term for R_g (nm); default: sphere centres only (SPEC.md).
    verbose : bool
        Progress bar (MDAnalysis's) during ``run``.

    Attributes
    ----------
    results.frames : list of dict
        Output of :func:`~fam.analysis.fragments.analyze_state` per frame.
    results.n_fragments, results.rg_mean (nm), results.zeta, ... : numpy arrays
        One value per frame for every scalar observable (``rg_ratio`` etc. with ``initial``).
    results.regime : list of str
        Regime per frame (with ``initial``).

    Examples
    --------
    >>> from fam.analysis.readers import open_universe
    >>> fa = FragmentAnalysis(open_universe("final.data"),
    ...                       initial=open_universe("initial.data")).run()
    >>> fa.results.frames[0]["regime"]                              # doctest: +SKIP
    'restructured'
    """

    def __init__(self, universe, initial=None, sphere_radius=None, **kwargs):
        super().__init__(universe.trajectory, **kwargs)
        self._u = universe
        if initial is not None and not isinstance(initial, State):
            initial = state_from_universe(initial)
        self._initial = initial
        self._sphere_radius = sphere_radius

    @classmethod
    def get_supported_backends(cls):
        return ("serial",)

    def _prepare(self):
        self.results.frames = []

    def _single_frame(self):
        state = state_from_universe(self._u)
        self.results.frames.append(
            analyze_state(state, self._initial, sphere_radius=self._sphere_radius))

    def _conclude(self):
        frames = self.results.frames
        keys = _SCALARS + (_INITIAL if self._initial is not None else ())
        for k in keys:
            self.results[k] = np.array([np.nan if f.get(k) is None else f[k] for f in frames])
        if self._initial is not None:
            self.results.regime = [f["regime"] for f in frames]
