"""Tunable aggregation, data files and the generate/population/fractal commands."""

import json

import numpy as np
import pytest

from fam.aggregate.datafile_build import (EXTRA_CAPACITY, aggregate_datafile, parse_meta,
                                          sphere_mass_ag)
from fam.aggregate.fractal import (df_pair_correlation, df_rg_growth,
                                   df_rg_growth_population)
from fam.aggregate.tunable import (KF_LOW_DF, chain_rg, check_prescription, default_kf,
                                   tunable_aggregate)
from fam.cli import main as fam_main
from fam.datafile import read_data, write_data
from fam.geometry import (connected_components, overlapping_pairs, prescribed_rg,
                          radius_of_gyration, touching_pairs)
from fam.topology import configurations

D_P = 20.0
A = D_P / 2


def assert_valid_aggregate(x, d_p=D_P):
    """Touching pairs at d_p (1e-9), every other pair farther than d_p, connected."""
    x = np.asarray(x)
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    iu = np.triu_indices(len(x), 1)
    r = d[iu]
    touching = np.abs(r - d_p) <= 1e-9 * d_p
    assert np.all(r[~touching] > d_p), "overlap or near-contact that is not a bond"
    assert len(overlapping_pairs(x, d_p)) == 0
    pairs = np.column_stack([iu[0][touching], iu[1][touching]])
    assert len(connected_components(len(x), pairs)) == 1
    return pairs


@pytest.mark.parametrize("d_f", [1.34, 1.6, 1.8, 2.2])
def test_tunable_hits_prescription(d_f):
    for seed in range(3):
        res = tunable_aggregate(40, D_P, d_f, 1.3, seed=seed)
        assert_valid_aggregate(res.x)
        want = prescribed_rg(40, A, d_f, 1.3)
        assert abs(res.rg - want) <= 1e-6 * want
        assert abs(radius_of_gyration(res.x) - want) <= 1e-6 * want
        assert np.allclose(res.x.mean(axis=0), 0.0, atol=1e-9)
        # every growth step from first_exact on obeys the law
        n = np.arange(res.first_exact, 41)
        rg_n = np.array([radius_of_gyration(res.x[:k]) for k in n])
        assert np.allclose(rg_n, prescribed_rg(n, A, d_f, 1.3), rtol=1e-9)
        assert res.first_exact <= 6


@pytest.mark.parametrize("d_f", [1.34, 1.6, 1.8, 2.2])
def test_population_fitted_df(d_f):
    xs = [tunable_aggregate(40, D_P, d_f, 1.3, seed=s).x for s in range(10)]
    fit_df, fit_kf = df_rg_growth_population(xs, D_P)
    assert abs(fit_df - d_f) < 0.1
    assert abs(fit_kf - 1.3) < 0.1
    # order-independent estimator: biased low for N = 40, but ordered with D_f (checked below)
    assert 0.8 < np.mean([df_pair_correlation(x, D_P) for x in xs]) < d_f


def test_pair_correlation_orders_populations():
    est = [np.mean([df_pair_correlation(tunable_aggregate(40, D_P, d_f, 1.3, seed=s).x, D_P)
                    for s in range(6)]) for d_f in (1.34, 1.8, 2.2)]
    assert est[0] < est[1] < est[2]


def test_low_df_default_kf_works():
    assert default_kf(1.1) == KF_LOW_DF and default_kf(1.34) == 1.3
    xs = []
    for seed in range(5):
        res = tunable_aggregate(40, D_P, 1.1, None, seed=seed)
        assert_valid_aggregate(res.x)
        want = prescribed_rg(40, A, 1.1, KF_LOW_DF)
        assert abs(res.rg - want) <= 1e-6 * want
        assert want < 0.85 * chain_rg(40, A)  # not a rod
        xs.append(res.x)
    assert abs(df_rg_growth_population(xs, D_P)[0] - 1.1) < 0.1


@pytest.mark.parametrize("n, d_f, k_f", [(40, 1.1, 1.0), (40, 1.0, 1.3), (3, 1.1, 1.0)])
def test_impossible_prescription_is_a_clear_error(n, d_f, k_f):
    with pytest.raises(ValueError, match="geometrically impossible"):
        check_prescription(n, d_f, k_f)
    with pytest.raises(ValueError, match="straight chain"):
        tunable_aggregate(n, D_P, d_f, k_f, seed=0)


def test_too_compact_prescription_is_a_clear_error():
    with pytest.raises(ValueError, match="impossible|too compact"):
        tunable_aggregate(40, D_P, 3.0, 6.0, seed=0)


def test_same_seed_same_aggregate_different_seed_different():
    a = tunable_aggregate(40, D_P, 1.8, 1.3, seed=5).x
    assert np.array_equal(a, tunable_aggregate(40, D_P, 1.8, 1.3, seed=5).x)
    assert not np.allclose(a, tunable_aggregate(40, D_P, 1.8, 1.3, seed=6).x)


def test_datafile_contents(tmp_path):
    res = tunable_aggregate(40, D_P, 2.2, 1.3, seed=1)
    data = aggregate_datafile(res.x, D_P, {"method": "tunable", "D_f": 2.2, "k_f": 1.3,
                                            "seed": 1})
    write_data(tmp_path / "a.data", data)
    back = read_data(tmp_path / "a.data")
    meta = parse_meta(back.comment)
    assert meta["D_f"] == 2.2 and meta["k_f"] == 1.3 and meta["seed"] == 1
    assert meta["method"] == "tunable" and meta["rg_convention"] == "centres"
    assert meta["R_g"] == pytest.approx(res.rg, rel=1e-9)
    pairs = touching_pairs(res.x, D_P)
    assert meta["zeta_0"] == pytest.approx(2 * len(pairs) / 40)
    assert back.masses[1] == pytest.approx(10.891, rel=1e-4)
    assert back.masses[2] == pytest.approx(sphere_mass_ag(5.0), rel=1e-9)
    assert back.counts["atom types"] == 2
    assert back.extra == EXTRA_CAPACITY
    assert np.allclose(back.x.mean(axis=0), 0, atol=1e-9)
    assert np.all(back.x - 10 >= back.box[:, 0]) and np.all(back.x + 10 <= back.box[:, 1])
    assert sorted((i, j) for _, i, j in back.bonds()) == [(i + 1, j + 1) for i, j in pairs]
    conf = configurations([(i, j) for _, i, j in back.bonds()])
    for key in ("angles", "dihedrals", "impropers"):
        assert [t[1:] for t in back.topo[key]] == conf[key]
        assert all(t[0] == 1 for t in back.topo[key])
    x = back.x
    for _, i, j in back.bonds():
        assert abs(np.linalg.norm(x[i - 1] - x[j - 1]) - D_P) <= 1e-9 * D_P


def test_generate_cli_same_seed_same_bytes(tmp_path):
    args = ["generate", "--n", "40", "--dp", "20", "--df", "1.6", "--seed", "3"]
    assert fam_main(args + ["-o", str(tmp_path / "a.data")]) == 0
    assert fam_main(args + ["-o", str(tmp_path / "b.data")]) == 0
    assert (tmp_path / "a.data").read_bytes() == (tmp_path / "b.data").read_bytes()
    args[-1] = "4"
    assert fam_main(args + ["-o", str(tmp_path / "c.data")]) == 0
    assert (tmp_path / "a.data").read_bytes() != (tmp_path / "c.data").read_bytes()
    assert fam_main(args + ["--no-topology", "-o", str(tmp_path / "d.data")]) == 0
    d = read_data(tmp_path / "d.data")
    assert "angles" not in d.topo and len(d.bonds()) == 39


def test_generate_cli_impossible_is_an_error(tmp_path, capsys):
    rc = fam_main(["generate", "--df", "1.1", "--kf", "1.0", "--dp", "20", "--seed", "1",
                   "-o", str(tmp_path / "x.data")])
    assert rc == 1 and "geometrically impossible" in capsys.readouterr().err


def test_population_cli_and_manifest(tmp_path, capsys):
    out = tmp_path / "pop"
    assert fam_main(["population", "--df", "1.8", "--dp", "10", "--count", "3", "--seed", "7",
                     "-o", str(out)]) == 0
    man = json.loads((out / "manifest.json").read_text())
    assert [e["file"] for e in man["aggregates"]] == ["agg_00.data", "agg_01.data",
                                                      "agg_02.data"]
    for i, e in enumerate(man["aggregates"]):
        for key in ("N", "d_p", "D_f", "k_f", "method", "seed", "R_g", "zeta_0"):
            assert key in e
        assert e["seed"] == 7 + i and e["N"] == 40 and e["d_p"] == 10.0
        x = read_data(out / e["file"]).x
        assert e["R_g"] == pytest.approx(prescribed_rg(40, 5.0, 1.8, 1.3), rel=1e-9)
        assert e["R_g"] == pytest.approx(radius_of_gyration(x), rel=1e-9)
        assert_valid_aggregate(x, 10.0)


def test_population_needs_df_and_dp_without_case(tmp_path, capsys):
    assert fam_main(["population", "--df", "1.8", "--seed", "1", "-o", str(tmp_path)]) == 1


def test_fractal_cli_json(tmp_path, capsys):
    f = tmp_path / "a.data"
    assert fam_main(["generate", "--df", "1.8", "--dp", "20", "--seed", "2", "-o", str(f)]) == 0
    capsys.readouterr()
    assert fam_main(["fractal", str(f), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["N"] == 40 and rep["recorded_D_f"] == 1.8
    assert rep["D_f_rg_n"] == pytest.approx(1.8, abs=1e-6)
    assert 0.8 < rep["D_f_pair_correlation"] < 2.2 and 0.5 < rep["D_f_box_counting"] < 2.2


def test_df_rg_growth_on_known_geometry():
    # straight chain: R_g ~ n/sqrt(3) a -> D_f close to 1
    x = np.column_stack([np.arange(40) * D_P, np.zeros(40), np.zeros(40)])
    assert df_rg_growth(x, D_P)[0] == pytest.approx(1.0, abs=0.05)
    # dense simple-cubic block grown shell by shell -> D_f close to 3
    g = np.array([(i, j, k) for i in range(-3, 4) for j in range(-3, 4) for k in range(-3, 4)],
                 float)
    g = g[np.argsort(np.linalg.norm(g, axis=1), kind="stable")] * D_P
    assert df_rg_growth(g, D_P, n_min=20)[0] == pytest.approx(3.0, abs=0.25)


def test_case_lookup_from_cases_file(tmp_path, root):
    """d_p (nm) and D_f of a case come from the one parameter file format (fam.params)."""
    from fam.aggregate.population import case_dp_df

    data = json.loads((root / "inputs" / "fam_cases.json").read_text())
    data["cases"] = {"4": data["cases"]["4"], "7": data["cases"]["7"]}
    f = tmp_path / "cases.json"
    f.write_text(json.dumps(data))
    assert case_dp_df(4, f) == (pytest.approx(10.0), 1.34)
    assert case_dp_df(7, f) == (pytest.approx(20.0), 1.6)
    with pytest.raises(ValueError, match="unknown case 3"):
        case_dp_df(3, f)
    del data["cases"]["7"]["d_p"]
    f2 = tmp_path / "no_dp.json"
    f2.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="case 7 lacks 'd_p'"):
        case_dp_df(4, f2)
    with pytest.raises(FileNotFoundError, match="missing.json not found"):
        case_dp_df(6, tmp_path / "missing.json")


def test_rg_conventions():
    x = tunable_aggregate(20, D_P, 1.8, 1.3, seed=0).x
    rg = radius_of_gyration(x)
    assert radius_of_gyration(x, A, "fracval") ** 2 == pytest.approx(rg ** 2 + 0.6 * A ** 2)
    assert radius_of_gyration(x[:1]) == 0.0
    assert radius_of_gyration(x[:2]) == pytest.approx(A)
    with pytest.raises(ValueError, match="convention"):
        radius_of_gyration(x, A, "gyration")
    with pytest.raises(ValueError, match="sphere radius"):
        radius_of_gyration(x, None, "fracval")


def test_zorder_is_a_spatial_permutation():
    from fam.geometry import zorder

    rng = np.random.default_rng(3)
    x = rng.uniform(0, 100, size=(500, 3))
    p = zorder(x)
    assert sorted(p) == list(range(500))
    # consecutive points in the order are much closer than consecutive points of the input
    step = np.linalg.norm(np.diff(x[p], axis=0), axis=1).mean()
    assert step < 0.5 * np.linalg.norm(np.diff(x, axis=0), axis=1).mean()
    assert list(zorder(np.zeros((3, 3)))) == [0, 1, 2]      # ties keep their order


def test_large_aggregates_are_written_in_zorder():
    """From ZORDER_MIN spheres on, the file is the same aggregate (positions, bonds, R_g) in
    Z-order, and says so; order='given' keeps the input order."""
    from fam.aggregate.datafile_build import ZORDER_MIN
    from fam.geometry import zorder

    res = tunable_aggregate(ZORDER_MIN, D_P, 2.2, 1.3, seed=2)
    z = aggregate_datafile(res.x, D_P, {"method": "tunable"})
    g = aggregate_datafile(res.x, D_P, {"method": "tunable"}, order="given")
    assert parse_meta(z.comment)["order"] == "zorder"
    assert "order" not in parse_meta(g.comment)
    p = zorder(g.x)
    assert np.allclose(z.x, g.x[p])
    assert parse_meta(z.comment)["R_g"] == pytest.approx(parse_meta(g.comment)["R_g"])
    new_id = {int(old) + 1: k + 1 for k, old in enumerate(p)}
    moved = sorted(tuple(sorted((new_id[i], new_id[j]))) for _, i, j in g.bonds())
    assert sorted(tuple(sorted((i, j))) for _, i, j in z.bonds()) == moved
    small = tunable_aggregate(40, D_P, 2.2, 1.3, seed=2)
    assert np.allclose(aggregate_datafile(small.x, D_P).x, small.x - small.x.mean(axis=0))
    with pytest.raises(ValueError, match="order must be"):
        aggregate_datafile(small.x, D_P, order="hilbert")


def test_fractal_report_skips_the_growth_fit_of_a_zordered_file(tmp_path):
    from fam.aggregate.datafile_build import ZORDER_MIN
    from fam.aggregate.fractal import fractal_report

    res = tunable_aggregate(ZORDER_MIN, D_P, 2.2, 1.3, seed=4)
    write_data(tmp_path / "z.data", aggregate_datafile(res.x, D_P, {"method": "tunable"}))
    write_data(tmp_path / "g.data", aggregate_datafile(res.x, D_P, {"method": "tunable"},
                                                       order="given"))
    z, g = fractal_report(tmp_path / "z.data"), fractal_report(tmp_path / "g.data")
    assert z["D_f_rg_n"] is None and "Z-order" in z["rg_n_skipped"]
    assert g["D_f_rg_n"] == pytest.approx(2.2, abs=0.05)
    assert z["D_f_pair_correlation"] == pytest.approx(g["D_f_pair_correlation"], rel=1e-9)


def test_fam_generate_order_option(tmp_path):
    """--order given keeps the growth order of a large aggregate; --order zorder reorders a
    small one (a bad value: tests/test_bad_input_commands.py)."""
    from fam.aggregate.datafile_build import ZORDER_MIN

    common = ["generate", "--dp", "20", "--df", "2.2", "--seed", "1", "--no-topology"]
    assert fam_main([*common, "--n", str(ZORDER_MIN), "--order", "given", "-o",
                     str(tmp_path / "g.data")]) == 0
    assert "order" not in parse_meta(read_data(tmp_path / "g.data").comment)
    assert fam_main([*common, "--n", "40", "--order", "zorder", "-o",
                     str(tmp_path / "z.data")]) == 0
    assert parse_meta(read_data(tmp_path / "z.data").comment)["order"] == "zorder"

