"""The paper's Brownian-dynamics aggregation (fam.aggregate.bd): physics, exact OU, aggregates."""

import math

import numpy as np
import pytest

from fam.aggregate.bd import (BrownianParticle, bd_aggregate, cunningham, ou_block,
                              ou_coefficients)
from fam.aggregate.fractal import df_rg_growth_population
from fam.geometry import check_aggregate, touching_pairs

D_P = 20.0


def test_cunningham_and_relaxation_time():
    kn = 2 * 66e-9 / 20e-9
    assert cunningham(20e-9) == pytest.approx(1 + kn * (1.257 + 0.4 * math.exp(-1.1 / kn)))
    assert cunningham(20e-9) == pytest.approx(11.5309, rel=1e-4)
    assert cunningham(1e-5) == pytest.approx(1.0166, rel=1e-3)  # continuum limit
    bp = BrownianParticle.in_air(20.0)
    tau_s = 2600 * (20e-9) ** 2 * cunningham(20e-9) / (18 * 1.821e-5)
    assert bp.tau == pytest.approx(tau_s * 1e9)  # ns
    m = 2600 * math.pi * (20e-9) ** 3 / 6
    assert bp.v_th == pytest.approx(math.sqrt(1.380649e-23 * 293.15 / m))
    # Stokes-Einstein-Cunningham diffusivity kT Cc / (3 pi mu d), in nm^2/ns
    d_se = 1.380649e-23 * 293.15 * cunningham(20e-9) / (3 * math.pi * 1.821e-5 * 20e-9)
    assert bp.diffusivity == pytest.approx(d_se * 1e9, rel=1e-12)


def test_exact_ou_statistics():
    """Many independent OU paths reproduce the exact velocity and MSD laws."""
    tau, v_th = 2.0, 1.5
    coefs = ou_coefficients(tau, v_th, tau / 100)
    rng = np.random.default_rng(1)
    m, k = 4000, 200  # 2 tau
    end_x, end_v = np.empty((m, 3)), np.empty((m, 3))
    for i in range(m):
        v0 = rng.normal(scale=v_th, size=3)
        path, vs = ou_block(np.zeros(3), v0, rng.normal(size=(2, k, 3)), coefs)
        end_x[i], end_v[i] = path[-1], vs[-1]
    t = k * tau / 100
    msd = 2 * v_th ** 2 * tau * (t - tau * (1 - math.exp(-t / tau)))  # per component
    assert np.var(end_v) == pytest.approx(v_th ** 2, rel=0.04)
    assert np.mean(end_x ** 2) == pytest.approx(msd, rel=0.04)
    assert abs(np.mean(end_x)) < 4 * math.sqrt(msd / (3 * m))


def test_ou_coefficients_limits():
    e, drift, sigma_v, c1, c2 = ou_coefficients(1.0, 1.0, 1e-2)
    assert e == pytest.approx(math.exp(-1e-2)) and drift == pytest.approx(1 - math.exp(-1e-2))
    h = 1e-2
    var_x = c1 ** 2 + c2 ** 2
    assert var_x == pytest.approx(2 * h - 3 + 4 * math.exp(-h) - math.exp(-2 * h), rel=1e-6)
    # long steps: diffusive limit Var x -> 2 D dt
    _, _, _, c1, c2 = ou_coefficients(1.0, 1.0, 1e3)
    assert c1 ** 2 + c2 ** 2 == pytest.approx(2 * 1e3 - 3, rel=1e-9)


@pytest.mark.parametrize("sphere, rcs", [("growing", 10.0), ("fixed", 90.0)])
def test_bd_aggregate_is_valid_and_seeded(sphere, rcs):
    res = bd_aggregate(25, D_P, rcs, seed=3, sphere=sphere)
    pairs = check_aggregate(res.x, D_P)
    d = np.linalg.norm(res.x[pairs[:, 0]] - res.x[pairs[:, 1]], axis=1)
    assert np.all(np.abs(d - D_P) <= 1e-9 * D_P)
    assert len(touching_pairs(res.x, D_P)) >= 24
    assert np.allclose(res.x.mean(axis=0), 0.0, atol=1e-9)
    # every sphere attached to an earlier one (particle-cluster growth order)
    for k in range(1, 25):
        assert np.min(np.linalg.norm(res.x[:k] - res.x[k], axis=1)) == pytest.approx(D_P)
    again = bd_aggregate(25, D_P, rcs, seed=3, sphere=sphere)
    assert np.array_equal(res.x, again.x)
    assert res.steps > 0 and res.released >= 24


def test_fixed_control_sphere_too_small_is_an_error():
    with pytest.raises(RuntimeError, match="covers the control sphere"):
        bd_aggregate(40, D_P, 25.0, seed=0, sphere="fixed")
    with pytest.raises(ValueError):
        bd_aggregate(10, D_P, 10.0, seed=0, sphere="fixed")


def test_bd_df_grows_with_control_sphere_gap():
    """Released close to the cluster (tip capture) -> open; far (diffusion-limited) -> denser.

    N = 30, 6 aggregates per setting, pooled R_g-N fit (measured 2.16 vs 2.78; the docs'
    N = 40 table shows the same trend, 2.2 -> 2.4).
    """
    xs_near = [bd_aggregate(30, D_P, 5.0, seed=s).x for s in range(6)]
    xs_far = [bd_aggregate(30, D_P, 60.0, seed=s).x for s in range(6)]
    d_near = df_rg_growth_population(xs_near, D_P)[0]
    d_far = df_rg_growth_population(xs_far, D_P)[0]
    assert 1.7 < d_near < d_far - 0.2 < 3.0


def test_bd_population_cli_records_measured_df(tmp_path):
    import json

    from fam.cli import main as fam_main
    from fam.datafile import read_data

    out = tmp_path / "bd"
    assert fam_main(["population", "--method", "bd", "--n", "12", "--count", "2", "--dp",
                     "20", "--rcs", "10", "--seed", "4", "-o", str(out)]) == 0
    man = json.loads((out / "manifest.json").read_text())
    for e in man["aggregates"]:
        for key in ("N", "d_p", "D_f", "k_f", "method", "seed", "R_g", "zeta_0", "R_cs"):
            assert key in e
        assert e["method"] == "bd" and e["D_f_source"] == "rg_n_fit" and 1.0 < e["D_f"] < 4.0
        f = read_data(out / e["file"])
        check_aggregate(f.x, D_P)
        assert f"D_f={e['D_f']:.10g}" in f.comment
