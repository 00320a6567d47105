import json
import math

import numpy as np
import pytest

from gear_rig.core.gear import GearPair
from gear_rig.core.mesh_stiffness import (MeshStiffnessResult, contact_length_ratio,
                                          contact_length_ratio_series, contact_line_length,
                                          iso_basic_rack_factor, iso_mean_mesh_stiffness,
                                          iso_q_prime, iso_single_stiffness, mean_contact_length,
                                          mesh_stiffness, mesh_stiffness_cycle,
                                          peak_to_peak_fraction, virtual_teeth)

MN = 3e-3
TAU = np.linspace(0.0, 1.0, 4001)


def pair(beta_deg=12.0, z=(70, 70), b=0.03, x=(0.0, 0.0)):
    return GearPair.from_deg(MN, z[0], z[1], 20.0, beta_deg, b, x_p=x[0], x_g=x[1])


def brute_length(tau, p, n_w=4000):
    """Independent brute force: sample each contact line along the face, count points inside."""
    w = (np.arange(n_w) + 0.5) / n_w * p.b                       # axial position (midpoints)
    out = []
    for t in np.atleast_1d(tau):
        L = 0.0
        for k in range(-2, 8):
            u = (t + k) * p.p_bt - w * math.tan(p.beta_b)          # transverse position on the line
            inside = (u >= 0) & (u <= p.g_alpha)
            L += inside.sum() * (p.b / n_w) / math.cos(p.beta_b)
        out.append(L)
    return np.array(out)


@pytest.mark.parametrize("beta_deg,pp", [(12, 22), (18, 1), (24, 15), (30, 18)])
def test_fluctuation_worked_numbers(beta_deg, pp):
    p = pair(beta_deg)
    r = contact_length_ratio(TAU, p.eps_alpha, p.eps_beta)
    sampled = 100 * (r.max() - r.min())
    closed = 100 * peak_to_peak_fraction(p.eps_alpha, p.eps_beta)
    assert sampled == pytest.approx(closed, abs=0.05)
    assert closed == pytest.approx(pp, abs=0.6)                   # notes round to whole %
    res = mesh_stiffness_cycle(p)
    assert res.fluctuation == pytest.approx(closed / 100, rel=1e-12)


def test_least_fluctuation_at_18_deg():
    f = {bd: peak_to_peak_fraction(pair(bd).eps_alpha, pair(bd).eps_beta) for bd in (12, 18, 24, 30)}
    assert min(f, key=f.get) == 18 and max(f, key=f.get) == 12


@pytest.mark.parametrize("beta_deg,b", [(12, 0.03), (24, 0.03), (6, 0.015), (30, 0.015)])
def test_exact_length_against_brute_force_and_mean(beta_deg, b):
    p = pair(beta_deg, z=(50, 50), b=b)
    tau = np.linspace(0.013, 0.987, 23)
    L = contact_line_length(tau, p)
    np.testing.assert_allclose(L, brute_length(tau, p), rtol=2e-3)
    # mean eps_a b / cos(b_b) (the exact function is piecewise linear: midpoint rule is exact
    # up to the kinks)
    Lm = contact_line_length((np.arange(20000) + 0.5) / 20000, p).mean()
    assert Lm == pytest.approx(mean_contact_length(p.eps_alpha, p.b, p.beta_b), rel=1e-6)
    assert Lm == pytest.approx(p.eps_alpha * b / math.cos(p.beta_b), rel=1e-6)


@pytest.mark.parametrize("ea,eb", [(1.7476, 0.6618), (1.674, 0.9836), (1.45, 1.5915),
                                   (1.3, 0.2), (2.2, 2.7), (1.5, 1.0)])
def test_exact_matches_series(ea, eb):
    ex = contact_length_ratio(TAU, ea, eb)
    se = contact_length_ratio_series(TAU, ea, eb, n_terms=4000)
    assert np.max(np.abs(ex - se)) < 2e-4
    # a truncated series is visibly worse: the check discriminates
    assert np.max(np.abs(ex - contact_length_ratio_series(TAU, ea, eb, n_terms=1))) > 1e-3 or \
        peak_to_peak_fraction(ea, eb) < 1e-12


def test_series_of_the_pair_matches_exact():
    p = pair(24.0)
    a = mesh_stiffness(TAU, p, method="exact")
    b = mesh_stiffness(TAU, p, method="series", n_terms=4000)
    assert np.max(np.abs(a - b)) / a.mean() < 2e-4


@pytest.mark.parametrize("eb", [1.0, 2.0, 3.0])
@pytest.mark.parametrize("ea", [1.3, 1.62, 1.9])
def test_integer_overlap_gives_constant_stiffness(ea, eb):
    r = contact_length_ratio(TAU, ea, eb)
    assert np.ptp(r) < 1e-12
    assert np.allclose(r, 1.0, atol=1e-12)
    assert peak_to_peak_fraction(ea, eb) == 0.0


def test_integer_overlap_for_a_real_pair():
    # choose b so that eps_beta = 1 exactly
    beta = 20 * math.pi / 180
    b = math.pi * MN / math.sin(beta)
    p = pair(20.0, b=b)
    assert p.eps_beta == pytest.approx(1.0, rel=1e-14)
    res = mesh_stiffness_cycle(p)
    assert res.peak_to_peak == pytest.approx(0.0, abs=1e-6 * res.mean)
    assert np.ptp(res.k) < 1e-9 * res.mean


def test_peak_to_peak_closed_form_against_samples():
    rng = np.random.default_rng(0)
    for ea, eb in zip(rng.uniform(1.05, 2.9, 30), rng.uniform(0.05, 3.5, 30)):
        r = contact_length_ratio(np.linspace(0, 1, 20001), ea, eb)
        assert np.ptp(r) == pytest.approx(peak_to_peak_fraction(ea, eb), abs=2e-4)


def test_spur_contact_length():
    p = pair(0.0)
    r = contact_length_ratio(TAU, p.eps_alpha, 0.0)
    n_lines = np.unique(np.round(r * p.eps_alpha, 12))
    np.testing.assert_allclose(n_lines, [1.0, 2.0])
    assert peak_to_peak_fraction(p.eps_alpha, 0.0) == pytest.approx(1 / p.eps_alpha)
    # fraction of the cycle with two pairs in contact = eps_a - 1
    assert np.mean(r * p.eps_alpha > 1.5) == pytest.approx(p.eps_alpha - 1, abs=1e-3)


# --- ISO 6336 ------------------------------------------------------------------------------
def test_iso_q_prime_and_factors_by_hand():
    p = pair(12.0)
    zn1, zn2 = virtual_teeth(p)
    assert zn1 == pytest.approx(70 / (math.cos(p.beta_b) ** 2 * math.cos(p.beta)))
    q = 0.04723 + 0.15551 / zn1 + 0.25791 / zn2                     # mm um / N, x = 0
    assert iso_q_prime(p) == pytest.approx(q * 1e-9, rel=1e-14)
    assert iso_basic_rack_factor(p) == pytest.approx(0.975)
    c = 1 / q * 0.8 * 0.975 * math.cos(p.beta) * 1e9               # N/m^2
    assert iso_single_stiffness(p) == pytest.approx(c, rel=1e-13)
    assert iso_single_stiffness(p, C_R=0.5) == pytest.approx(0.5 * c, rel=1e-13)
    k = c * (0.75 * p.eps_alpha + 0.25) * 0.03
    assert iso_mean_mesh_stiffness(p) == pytest.approx(k, rel=1e-13)
    # ISO light-load reduction
    assert iso_single_stiffness(p, specific_load=5e4) == pytest.approx(0.5 * c)
    assert iso_single_stiffness(p, specific_load=2e5) == pytest.approx(c)


def test_iso_with_profile_shift_uses_c4_to_c9():
    p0, p1 = pair(12.0, z=(30, 70)), pair(12.0, z=(30, 70), x=(0.4, -0.2))
    zn1, zn2 = virtual_teeth(p1)
    x1, x2 = 0.4, -0.2
    dq = (-0.00635 * x1 - 0.11654 * x1 / zn1 - 0.00193 * x2 - 0.24188 * x2 / zn2
          + 0.00529 * x1 ** 2 + 0.00182 * x2 ** 2) * 1e-9
    assert iso_q_prime(p1) - iso_q_prime(p0) == pytest.approx(dq, rel=1e-9)


@pytest.mark.parametrize("z,b", [(50, 0.03), (60, 0.03), (70, 0.03)])
@pytest.mark.parametrize("beta_deg", [6, 12, 18, 24, 30])
def test_iso_mean_stiffness_order_of_paper(z, b, beta_deg):
    """Paper Table 2: k_mean = 6.39e8 N/m for m_n 3, z 50/50 (physics-notes: ISO gives about
    that for z 50..70 and a 30 mm face).  Measured 5.0e8 .. 6.8e8."""
    k = iso_mean_mesh_stiffness(pair(beta_deg, z=(z, z), b=b))
    assert 4.5e8 < k < 7.5e8


def test_iso_mean_stiffness_paper_cases():
    k50_30 = [iso_mean_mesh_stiffness(pair(bd, z=(50, 50), b=0.03)) for bd in (6, 12, 18, 24, 30)]
    k50_15 = [iso_mean_mesh_stiffness(pair(bd, z=(50, 50), b=0.015)) for bd in (6, 12, 18, 24, 30)]
    assert k50_30[0] == pytest.approx(6.54e8, rel=0.01)                # 6.39e8 in the paper
    assert abs(k50_30[0] / 6.39e8 - 1) < 0.05
    assert k50_15[0] == pytest.approx(3.27e8, rel=0.01)                # half: 15 mm face
    np.testing.assert_allclose(np.array(k50_15) * 2, k50_30, rtol=1e-12)
    assert all(a > b for a, b in zip(k50_30, k50_30[1:]))             # softer with helix angle
    assert iso_mean_mesh_stiffness(pair(12, z=(70, 70), b=0.03)) == pytest.approx(6.77e8, rel=0.01)
    # face width parameter independent of the pair's geometry
    assert iso_mean_mesh_stiffness(pair(6, z=(50, 50), b=0.03), face_width=0.015) == \
        pytest.approx(k50_15[0] * (0.75 * pair(6, z=(50, 50), b=0.03).eps_alpha + 0.25)
                      / (0.75 * pair(6, z=(50, 50), b=0.015).eps_alpha + 0.25))


# --- k_m(t) --------------------------------------------------------------------------------
def test_mesh_stiffness_given_mean_time_and_phase():
    p = pair(12.0, z=(50, 50), b=0.015)
    f = p.mesh_frequency(500.0)
    assert f == pytest.approx(50 * 500 / (2 * math.pi))
    t = np.linspace(0, 3 / f, 301)
    k_t = mesh_stiffness(t, p, f_mesh=f, k_mean=6.39e8)
    k_ph = mesh_stiffness(t * f, p, k_mean=6.39e8)
    np.testing.assert_allclose(k_t, k_ph, rtol=1e-12)
    # periodic in the phase, mean as given
    np.testing.assert_allclose(mesh_stiffness(TAU + 1.0, p, k_mean=6.39e8),
                               mesh_stiffness(TAU, p, k_mean=6.39e8), rtol=1e-9)
    k = mesh_stiffness((np.arange(20000) + 0.5) / 20000, p, k_mean=6.39e8)
    assert k.mean() == pytest.approx(6.39e8, rel=1e-6)
    assert np.ndim(mesh_stiffness(0.3, p, k_mean=1e8)) == 0
    with pytest.raises(ValueError, match="k_mean"):
        mesh_stiffness(TAU, p, k_mean=-1.0)
    with pytest.raises(ValueError, match="method"):
        mesh_stiffness(TAU, p, method="fem")


def test_result_dataclass_and_json():
    p = pair(18.0)
    res = mesh_stiffness_cycle(p, n=64, k_mean=6.39e8)
    assert isinstance(res, MeshStiffnessResult)
    d = json.loads(json.dumps(res.to_dict()))
    assert set(d) >= {"phase", "k", "mean", "peak_to_peak"}
    assert len(d["k"]) == 64 and d["mean"] == 6.39e8
    with pytest.raises(Exception):
        res.mean = 1.0                                               # frozen
    res_s = mesh_stiffness_cycle(p, n=400, k_mean=6.39e8, method="series")
    assert res_s.peak_to_peak == pytest.approx(np.ptp(res_s.k))
