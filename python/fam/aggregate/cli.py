"""``fam generate``, ``fam population`` and ``fam fractal`` (registered by :mod:`fam.cli`)."""

from __future__ import annotations

import json
from pathlib import Path

from fam.user_input import existing_file, number

_POSITIVE = number(float, lo=0, lo_open=True)


def _add_growth_options(p, need_dp: bool) -> None:
    p.add_argument("--dp", type=_POSITIVE, required=need_dp,
                   help="primary particle diameter (nm)")
    p.add_argument("--df", type=number(float, lo=0, hi=3, lo_open=True), default=None,
                   help="fractal dimension D_f in (0, 3] (required for tunable; a label for bd)")
    p.add_argument("--kf", type=_POSITIVE, default=None,
                   help="fractal prefactor k_f (default 1.3; 1.7 for D_f < 1.3)")
    p.add_argument("--method", choices=("tunable", "bd"), default="tunable",
                   help="tunable PCA (Filippov 2000, default) or the paper's Brownian dynamics")
    p.add_argument("--rcs", type=_POSITIVE, default=None,
                   help="BD control sphere (nm): release gap outside the cluster (default d_p) "
                        "or, with --sphere fixed, the radius about the seed")
    p.add_argument("--sphere", choices=("growing", "fixed"), default="growing",
                   help="BD control sphere: follows the cluster (default) or fixed")
    p.add_argument("--seed", type=number(int, lo=0), required=True,
                   help="random seed >= 0 (same seed, same file)")
    p.add_argument("--topology", action=argparse_bool(), default=None,
                   help="also write angles, dihedrals, impropers (default on)")
    p.add_argument("--sigma-g", type=number(float, lo=1.0), default=1.0,
                   help="geometric standard deviation of lognormal diameters of geometric "
                        "mean --dp (default 1: monodisperse)")
    p.add_argument("--materials", type=material_fractions, default=None,
                   help="number fractions of materials 1, 2, ... (inputs/fam_cases.json "
                        "'materials'), e.g. 0.7,0.3 (default: all material 1)")
    p.add_argument("--rg-convention", choices=("fracval", "centres"), default=None,
                   help="R_g of the polydisperse growth: fracval (mass-weighted with the "
                        "spheres' own 3/5 a^2, default for --sigma-g > 1) or centres")


def material_fractions(text: str) -> dict:
    """``0.7,0.3`` -> {1: 0.7, 2: 0.3}: fractions >= 0 summing to 1."""
    import argparse

    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--materials {text!r}: give the fractions of materials 1, 2, ... as numbers "
            "separated by commas, e.g. 0.7,0.3") from None
    if any(v < 0 for v in vals) or abs(sum(vals) - 1.0) > 1e-6:
        raise argparse.ArgumentTypeError(
            f"--materials {text!r}: fractions must be >= 0 and sum to 1")
    return {k: v for k, v in enumerate(vals, start=1) if v > 0} or {1: 1.0}


def argparse_bool():
    import argparse
    return argparse.BooleanOptionalAction


def register(subparsers) -> None:
    g = subparsers.add_parser("generate", help="one fractal aggregate as a LAMMPS data file")
    g.add_argument("--n", type=number(int, lo=2), default=40,
                   help="number of primary particles, >= 2 (default 40)")
    _add_growth_options(g, need_dp=True)
    g.add_argument("--order", choices=("auto", "given", "zorder"), default="auto",
                   help="atom order of the file: growth order (given), Z-order (zorder) or "
                        "Z-order from 1000 spheres on (auto, default; docs/aggregates.md)")
    g.add_argument("-o", "--output", required=True, help="data file to write")
    g.set_defaults(func=cmd_generate)

    p = subparsers.add_parser("population", help="a population of aggregates + manifest.json")
    p.add_argument("--case", type=number(int, lo=1), default=None,
                   help="Table 1 case: d_p and D_f from inputs/fam_cases.json")
    p.add_argument("--n", type=number(int, lo=2), default=40,
                   help="particles per aggregate, >= 2 (default 40)")
    p.add_argument("--count", type=number(int, lo=1, hi=100), default=10,
                   help="aggregates, 1-100 (default 10; files agg_00 .. agg_99)")
    _add_growth_options(p, need_dp=False)
    p.add_argument("-o", "--output", required=True, help="directory to write")
    p.set_defaults(func=cmd_population)

    f = subparsers.add_parser("fractal", help="estimate D_f of an aggregate data file")
    f.add_argument("file", type=existing_file, help="LAMMPS data file (aggregate atoms: type 1)")
    f.add_argument("--json", action="store_true", help="print one JSON object")
    f.set_defaults(func=cmd_fractal)


def _check_output_file(path) -> Path:
    out = Path(path)
    if out.is_dir():
        raise ValueError(f"output {out} is a folder; give a data file name")
    if not out.parent.is_dir():
        raise ValueError(f"output folder {out.parent} does not exist")
    return out


def cmd_generate(args) -> int:
    from fam.datafile import write_data
    from fam.pair_params import check_materials

    from .datafile_build import aggregate_datafile
    from .generate import generate_aggregate

    check_materials(args.materials)
    agg = generate_aggregate(args.n, args.dp, args.df, args.kf, method=args.method,
                             seed=args.seed, rcs=args.rcs, bd_sphere=args.sphere,
                             sigma_g=args.sigma_g, materials=args.materials,
                             rg_convention=args.rg_convention)
    _check_output_file(args.output)
    topo = True if args.topology is None else args.topology
    write_data(args.output, aggregate_datafile(agg.x, args.dp, agg.meta, topology=topo,
                                               diameters=agg.diameters,
                                               material=agg.material, order=args.order))
    return 0


def cmd_population(args) -> int:
    from fam.pair_params import check_materials

    from .population import case_dp_df, write_population

    if args.case is not None:
        d_p, d_f = case_dp_df(args.case)
        d_p = args.dp if args.dp is not None else d_p
        d_f = args.df if args.df is not None else d_f
    else:
        if args.dp is None or (args.df is None and args.method == "tunable"):
            raise ValueError("population: give --case N or both --df and --dp")
        d_p, d_f = args.dp, args.df
    if Path(args.output).exists() and not Path(args.output).is_dir():
        raise ValueError(f"output {args.output} exists and is not a folder")
    topo = True if args.topology is None else args.topology
    check_materials(args.materials)
    man = write_population(args.output, args.n, d_p, d_f, count=args.count, seed=args.seed,
                           k_f=args.kf, method=args.method, rcs=args.rcs, topology=topo,
                           bd_sphere=args.sphere, sigma_g=args.sigma_g,
                           materials=args.materials, rg_convention=args.rg_convention)
    if args.case is not None:   # the types decks for that case (polydisperse populations)
        from .population import write_types_decks

        write_types_decks(args.output, args.case)
    print(f"wrote {man['count']} aggregates to {Path(args.output)}")
    return 0


def cmd_fractal(args) -> int:
    from .fractal import fractal_report

    rep = fractal_report(args.file)
    if args.json:
        print(json.dumps(rep, sort_keys=True))
    else:
        for k in sorted(rep):
            print(f"{k}: {rep[k]}")
    return 0
