"""The settings of the impact decks: one typed table per deck.

Every ``-var NAME value`` the FAM deck ``inputs/impact.in`` understands is a
:class:`Setting` of :data:`SETTINGS`, with its type, default, allowed range, unit and role;
the DEM-JKR deck ``inputs/impact_jkr.in`` (docs/validation.md) has :data:`JKR_SETTINGS`:
the FAM deck's settings it shares (same definitions, a few with the JKR deck's own default
or meaning) plus its contact-model settings. These tables are the one home of that
knowledge: the campaign config validation (:func:`validate`, per ``model``), the variables
tables of ``docs/impact.md`` and ``docs/validation.md`` (:func:`markdown_table`, generated
by ``fam params --settings-table [--model jkr]``) and the tests of the decks' own checks
all read them.

Roles
-----
``axis``
    set by a campaign's grid (``U``, ``case``, ``seed``, ``agg``) or its top-level keys
    (``angle``); a campaign's ``deck`` / ``case_deck`` / ``velocity_deck`` may not set it.
``physics``
    changes the simulated model or protocol (a different impact).
``numerics``
    changes only how accurately or how fast the same impact is computed (step, multiple
    time stepping, end-test thresholds); results agree within the tested tolerances.
``output``
    where and what the deck writes; never changes a result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from fam.user_input import in_range, range_text

AXIS, PHYSICS, NUMERICS, OUTPUT = "axis", "physics", "numerics", "output"
_DOC = {"fam": "docs/impact.md", "jkr": "docs/validation.md"}


@dataclass(frozen=True)
class Setting:
    """One deck variable.

    Attributes
    ----------
    name : str        LAMMPS variable name (``-var name value``)
    kind : str        ``float``, ``int``, ``choice``, ``path`` or ``text``
    default : str     the deck's default, as the deck spells it
    role : str        ``axis``, ``physics``, ``numerics`` or ``output`` (module doc)
    doc : str         one line for the docs
    unit : str        unit of the value ('' for none)
    lo, hi : float    allowed range (None: unbounded)
    lo_open, hi_open : bool   whether ``lo`` / ``hi`` themselves are excluded
    choices : tuple   allowed words of a ``choice``
    """

    name: str
    kind: str
    default: str
    role: str
    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple = ()

    def range_text(self) -> str:
        """The allowed values in words, e.g. ``(0, 1]`` or ``worst, network``."""
        if self.kind == "choice":
            return ", ".join(self.choices)
        if self.lo is None and self.hi is None:
            return "any" if self.kind in ("float", "int") else ""
        return range_text(self.lo, self.hi, self.lo_open, self.hi_open)

    def check(self, value) -> str:
        """Return the value as the deck receives it (a string); ValueError naming the setting."""
        text = str(value).strip()
        where = f"deck setting '{self.name}'"
        if self.kind == "choice":
            if text not in self.choices:
                raise ValueError(f"{where} must be one of {', '.join(self.choices)}, got {text!r}")
            return text
        if self.kind in ("path", "text"):
            if not text:
                raise ValueError(f"{where} must not be empty")
            return text
        try:
            num = float(text)
        except ValueError:
            raise ValueError(f"{where} must be a number ({self.unit or 'no unit'}), "
                             f"got {text!r}") from None
        if not math.isfinite(num):
            raise ValueError(f"{where} must be finite, got {text!r}")
        if self.kind == "int" and num != int(num):
            raise ValueError(f"{where} must be an integer, got {text!r}")
        if not in_range(num, self.lo, self.hi, self.lo_open, self.hi_open):
            raise ValueError(f"{where} must be in {self.range_text()}"
                             f"{' ' + self.unit if self.unit else ''}, got {text}")
        return str(int(num)) if self.kind == "int" else text


def _s(*args, **kw) -> Setting:
    return Setting(*args, **kw)


SETTINGS: tuple[Setting, ...] = (
    # ---- the impact: set by a campaign's grid
    _s("U", "float", "10", AXIS, "impact speed", "m/s", lo=0, lo_open=True),
    _s("case", "int", "10", AXIS, "Table 1 case (inputs/cases/caseN.in)", "", lo=1),
    _s("agg", "path", "inputs/aggregates/default.data", AXIS, "aggregate data file"),
    _s("seed", "int", "1", AXIS, "orientation seed (and lateral phase of the wall lattice)",
       "", lo=0),
    _s("angle", "float", "0", AXIS, "impact angle from the wall normal, toward +x", "deg",
       lo=0, hi=90, hi_open=True),
    # ---- protocol
    _s("gap_dp", "float", "0.5", PHYSICS, "gap between the lowest sphere and the wall tops",
       "d_p", lo=0),
    _s("flight", "int", "1", NUMERICS, "1: cross the gap ballistically (exact in vacuum)",
       "", lo=0, hi=1),
    _s("wall_margin_dp", "float", "1.0", PHYSICS, "wall margin around the footprint", "d_p",
       lo=0),
    _s("wall_shift", "int", "1", PHYSICS, "1: random lateral phase of the wall lattice", "",
       lo=0, hi=1),
    # ---- time step and multiple time stepping
    _s("dt", "float", "0", NUMERICS, "time step; 0: the case's stable step scaled by omega_dt",
       "ns", lo=0),
    _s("omega_dt", "float", "0.2", NUMERICS, "with dt 0: omega_max dt of the Gershgorin bound",
       "", lo=0, hi=1, lo_open=True),
    _s("step_bound", "choice", "worst", NUMERICS,
       "omega_max of omega_dt: worst case (12 + 6 bonds) or the actual network (fix fam/timestep)",
       choices=("worst", "network")),
    _s("mts", "int", "1", NUMERICS, "tees, torsions, inversions act every mts steps", "", lo=1),
    _s("mts_torsion", "int", "0", NUMERICS, "torsions and inversions every K steps (0: mts)",
       "", lo=0),
    _s("mts_ubdamp", "int", "1", NUMERICS, "Urey-Bradley damping every K steps", "", lo=1),
    # ---- end criterion (fix fam/settle)
    _s("tmax", "float", "0", NUMERICS, "hard limit of simulated time after the gap (0: auto)",
       "ns", lo=0),
    _s("tmin", "float", "0", NUMERICS, "earliest end after the gap", "ns", lo=0),
    _s("window", "float", "5", NUMERICS, "settled window", "damping times m/f_pp", lo=0,
       lo_open=True),
    _s("vrest", "float", "0.01", NUMERICS, "settled: approach speeds below vrest * U", "",
       lo=0, lo_open=True),
    _s("etol", "float", "1e-3", NUMERICS, "settled: dissipation per window below etol * KE0",
       "", lo=0, lo_open=True),
    _s("ufloor", "float", "0", NUMERICS, "end-test thresholds of an impact at max(U, ufloor)",
       "m/s", lo=0),
    _s("separated", "int", "0", NUMERICS,
       "1: also end once no bond event can happen (singlets and free dimers flying apart)", "",
       lo=0, hi=1),
    # ---- outputs
    _s("fam_root", "path", ".", OUTPUT, "repository root (finds inputs/cases/)"),
    _s("out", "path", "out/impact", OUTPUT, "output folder (created)"),
    _s("write_files", "int", "1", OUTPUT, "1: write initial.data and final.data", "", lo=0,
       hi=1),
    _s("dump", "int", "0", OUTPUT, "1: write a trajectory", "", lo=0, hi=1),
    _s("dump_every", "int", "0", OUTPUT, "dump interval (0: 100 frames per end window)",
       "steps", lo=0),
    _s("thermo_every", "int", "0", OUTPUT, "thermo interval (0: automatic)", "steps", lo=0),
    _s("timers", "choice", "loop", OUTPUT, "LAMMPS timer level",
       choices=("off", "loop", "normal", "full")),
)

#: the FAM deck's settings the JKR deck has too, with the JKR deck's own text where it differs
_JKR_SHARED = {
    "fam_root": None, "U": None,
    "case": {"doc": "Table 1 case (inputs/cases/caseN.in and jkr_caseN.in)"},
    "agg": None, "seed": None, "angle": None, "gap_dp": None, "flight": None,
    "wall_margin_dp": None, "wall_shift": None,
    "dt": {"doc": "time step; 0: the JKR case's stable step (jkr_dt_stable) scaled by omega_dt"},
    "omega_dt": {"doc": "with dt 0: the step is jkr_dt_stable * omega_dt / 0.2"},
    "tmax": None, "tmin": None, "window": None, "vrest": None, "etol": None, "ufloor": None,
    "out": {"default": "out/impact_jkr"},
}

_BASE = {s.name: s for s in SETTINGS}
JKR_SETTINGS: tuple[Setting, ...] = tuple(
    replace(_BASE[n], **(c or {})) for n, c in _JKR_SHARED.items()) + (
    _s("xi_crit", "float", "${jkr_xi_crit}", PHYSICS,
       "critical rolling displacement (default: the case's, 0.8 nm)", "nm", lo=0, lo_open=True),
    _s("mu_s", "float", "${jkr_mu}", PHYSICS,
       "sliding friction coefficient (default: the case's, python/fam/jkr.py)", "", lo=0),
)

#: the settings table of each contact model's deck (the campaign config's ``model`` key)
TABLES: dict[str, tuple[Setting, ...]] = {"fam": SETTINGS, "jkr": JKR_SETTINGS}
DECK_FILES = {"fam": "inputs/impact.in", "jkr": "inputs/impact_jkr.in"}
BY_MODEL: dict[str, dict[str, Setting]] = {m: {s.name: s for s in t} for m, t in TABLES.items()}
BY_NAME: dict[str, Setting] = BY_MODEL["fam"]
AXES = tuple(s.name for s in SETTINGS if s.role == AXIS)
# the campaign config key that sets each axis
CONFIG_KEY_OF_AXIS = {"U": "velocities", "case": "cases", "agg": "aggregates", "seed": "seed",
                      "angle": "angle"}


def _closest(name: str, table: dict) -> str:
    import difflib

    near = difflib.get_close_matches(name, list(table), n=1)
    return f" (did you mean '{near[0]}'?)" if near else ""


def _table(model: str) -> dict[str, Setting]:
    if model not in BY_MODEL:
        raise ValueError(f"unknown model '{model}' (models: {', '.join(BY_MODEL)})")
    return BY_MODEL[model]


def validate(settings: dict, where: str = "deck", allow_axes: bool = False,
             model: str = "fam") -> dict[str, str]:
    """Check deck settings by the table of ``model``'s deck; return them as the strings the
    deck receives.

    Raises ValueError naming ``where`` and the setting: an unknown (misspelt) name or one
    the model's deck does not have, an axis (unless ``allow_axes``: a campaign's grid owns
    ``U``, ``case``, ``seed``, ``agg``, ``angle``), a bad type or a value out of range.
    """
    table = _table(model)
    out = {}
    for name, value in settings.items():
        s = table.get(name)
        if s is None:
            others = [m for m, t in BY_MODEL.items() if name in t]
            if others:
                raise ValueError(f"{where}: '{name}' is a setting of the {'/'.join(others)} "
                                 f"deck, not of {DECK_FILES[model]} (model {model}); its "
                                 f"settings are listed in {_DOC[model]}")
            raise ValueError(f"{where}: unknown deck setting '{name}'{_closest(name, table)}; "
                             f"the settings of {DECK_FILES[model]} are listed in {_DOC[model]}")
        if s.role == AXIS and not allow_axes:
            raise ValueError(f"{where}: '{name}' is a campaign axis and cannot be set in a "
                             f"deck block (use the config's '{CONFIG_KEY_OF_AXIS[name]}' key)")
        try:
            out[name] = s.check(value)
        except ValueError as e:
            raise ValueError(f"{where}: {e}") from None
    return out


def markdown_table(model: str = "fam") -> str:
    """A deck's variables as a Markdown table (the generated tables of docs/impact.md and,
    for ``jkr``, docs/validation.md)."""
    rows = ["| variable | default | allowed | unit | role | meaning |",
            "|---|---|---|---|---|---|"]
    for s in _table(model).values():
        rows.append(f"| `{s.name}` | `{s.default}` | {s.range_text()} | {s.unit} | {s.role} "
                    f"| {s.doc} |")
    return "\n".join(rows) + "\n"
