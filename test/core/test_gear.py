import math

import numpy as np
import pytest

from gear_rig.core.gear import (Gear, GearPair, compression_sign, contact_point_in_body,
                                contact_polar_angle, involute, inverse_involute,
                                line_of_action_in_body, mesh_vector_in_body, mesh_vectors,
                                sigma_from_pinion_torque)

MN = 3e-3
D = math.pi / 180


def pair(beta_deg=12.0, z=(70, 70), b=0.03, x=(0.0, 0.0), hand_p=1):
    return GearPair.from_deg(MN, z[0], z[1], 20.0, beta_deg, b, hand_p=hand_p, x_p=x[0], x_g=x[1])


def rigid(u=(0, 0, 0), th=(0, 0, 0)):
    return np.r_[np.asarray(u, float), np.asarray(th, float)]


@pytest.mark.parametrize("beta_deg", [0.0, 6.0, 12.0, 18.0, 24.0, 30.0, 44.0])
@pytest.mark.parametrize("an_deg", [14.5, 20.0, 25.0])
def test_angle_identities(beta_deg, an_deg):
    g = Gear.from_deg(MN, 40, an_deg, beta_deg, 1, 0.03)
    an, b = an_deg * D, beta_deg * D
    at, bb = g.alpha_t, g.beta_b
    assert math.cos(at) * math.cos(bb) == pytest.approx(math.cos(an) * math.cos(b), rel=1e-13)
    assert math.sin(bb) == pytest.approx(math.sin(b) * math.cos(an), abs=1e-15)
    assert math.cos(bb) * math.sin(at) == pytest.approx(math.sin(an), rel=1e-13)
    assert math.tan(bb) == pytest.approx(math.tan(b) * math.cos(at), abs=1e-15)


def test_radii_hand_computed():
    g = Gear.from_deg(MN, 70, 20.0, 12.0, 1, 0.03)
    # cos 12 deg = 0.9781476007338057; tan 20 = 0.36397023426620234
    r = 3e-3 * 70 / (2 * 0.9781476007338057)                       # 0.1073457625 m
    at = math.atan(0.36397023426620234 / 0.9781476007338057)        # 20.4103 deg
    assert g.m_t == pytest.approx(3.0670217846e-3, rel=1e-10)
    assert g.r == pytest.approx(0.10734576246, rel=1e-10)
    assert g.r == pytest.approx(r, rel=1e-14)
    assert math.degrees(g.alpha_t) == pytest.approx(20.41031, abs=1e-5)
    assert g.r_b == pytest.approx(r * math.cos(at), rel=1e-12)
    assert g.r_b == pytest.approx(0.10060651395, rel=1e-9)
    assert g.r_a == pytest.approx(r + 3e-3, rel=1e-12)
    assert g.r_f == pytest.approx(r - 3.75e-3, rel=1e-12)
    assert g.p_bt == pytest.approx(math.pi * g.m_t * math.cos(at), rel=1e-12)


@pytest.mark.parametrize("beta_deg,eps_a", [(12, 1.75), (18, 1.67), (24, 1.57), (30, 1.45)])
def test_contact_ratios_worked_numbers(beta_deg, eps_a):
    p = pair(beta_deg)
    assert p.eps_alpha == pytest.approx(eps_a, abs=0.005)
    assert p.eps_beta == pytest.approx(0.03 * math.sin(beta_deg * D) / (math.pi * MN), rel=1e-12)
    assert p.eps_gamma == pytest.approx(p.eps_alpha + p.eps_beta)
    # g_alpha from its definition
    r_a, r_b = p.pinion.r_a, p.pinion.r_b
    ga = 2 * math.sqrt(r_a ** 2 - r_b ** 2) - p.a * math.sin(p.alpha_t)
    assert p.g_alpha == pytest.approx(ga, rel=1e-12)


def test_eps_alpha_decreases_with_helix():
    e = [pair(bd).eps_alpha for bd in (0, 6, 12, 18, 24, 30)]
    assert all(x > y for x, y in zip(e, e[1:]))


# --- mesh vectors -------------------------------------------------------------------------
@pytest.mark.parametrize("beta_deg", [0.0, 12.0, 30.0])
@pytest.mark.parametrize("sigma", [1, -1])
@pytest.mark.parametrize("hand_p", [1, -1])
def test_mesh_vectors_match_notes_formula(beta_deg, sigma, hand_p):
    p = pair(beta_deg, hand_p=hand_p)
    h_p, h_g = mesh_vectors(p, sigma)
    s, bb, at = p.s, p.beta_b, p.alpha_t
    sb, cb = math.sin(bb), math.cos(bb)
    ref_p = [s * sb, -sigma * math.sin(at) * cb, math.cos(at) * cb, p.pinion.r_b * cb, 0,
             -s * p.pinion.r * sb]
    ref_g = [-s * sb, sigma * math.sin(at) * cb, -math.cos(at) * cb, p.gear.r_b * cb, 0,
             -s * p.gear.r * sb]
    np.testing.assert_allclose(h_p, ref_p, atol=1e-15)
    np.testing.assert_allclose(h_g, ref_g, atol=1e-15)
    assert h_p.shape == h_g.shape == (6,)


@pytest.mark.parametrize("beta_deg", [0.0, 12.0, 30.0])
@pytest.mark.parametrize("sigma", [1, -1])
@pytest.mark.parametrize("x", [(0.0, 0.0), (0.4, 0.1), (-0.3, 0.5)])
def test_mesh_vector_rigid_body_checks(beta_deg, sigma, x):
    p = pair(beta_deg, z=(50, 73), x=x)
    h_p, h_g = mesh_vectors(p, sigma)
    assert np.linalg.norm(h_p[:3]) == pytest.approx(1.0, abs=1e-14)
    assert np.linalg.norm(h_g[:3]) == pytest.approx(1.0, abs=1e-14)
    d = lambda qp, qg: float(h_p @ qp + h_g @ qg)
    # common translation
    for u in np.eye(3):
        assert abs(d(rigid(u), rigid(u))) < 1e-15
    # geared rigid rotation
    assert abs(d(rigid(th=(1 / p.pinion.r_b, 0, 0)), rigid(th=(-1 / p.gear.r_b, 0, 0)))) < 1e-13
    # rigid rotation of the whole pair (about the pinion centre) about z, and about x and y
    c_g = np.array([0.0, p.a_w, 0.0])
    for th in np.eye(3):
        assert abs(d(rigid(th=th), rigid(np.cross(th, c_g), th))) < 1e-15
    # and a non-trivial check: the single torsion of the pinion is seen, r_b cos(b_b)
    assert d(rigid(th=(1, 0, 0)), rigid()) == pytest.approx(p.pinion.r_b * math.cos(p.beta_b))


def test_mesh_vector_operating_values_with_shift():
    p = pair(18.0, z=(31, 60), x=(0.5, 0.2))
    h_p, h_g = mesh_vectors(p, 1)
    assert h_p[1] == pytest.approx(-math.sin(p.alpha_wt) * math.cos(p.beta_b))
    assert h_p[5] == pytest.approx(-p.s * p.r_wp * math.sin(p.beta_b))
    assert h_g[5] == pytest.approx(-p.s * p.r_wg * math.sin(p.beta_b))
    assert p.alpha_wt > p.alpha_t and p.a_w > p.a
    # using the reference values would break the rotation about z (the check is sensitive)
    bad_g = h_g.copy(); bad_g[5] = -p.s * p.gear.r * math.sin(p.beta_b)
    q_g = rigid((-p.a_w, 0, 0), (0, 0, 1))
    assert abs(h_p @ rigid(th=(0, 0, 1)) + bad_g @ q_g) > 1e-5


def test_spur_reduces_to_planar_mesh():
    p = pair(0.0)
    for sigma in (1, -1):
        h_p, h_g = mesh_vectors(p, sigma)
        at = p.alpha_t
        assert math.degrees(at) == pytest.approx(20.0)
        np.testing.assert_allclose(h_p, [0, -sigma * math.sin(at), math.cos(at), p.pinion.r_b, 0, 0],
                                   atol=1e-16)
        np.testing.assert_allclose(h_g, [0, sigma * math.sin(at), -math.cos(at), p.gear.r_b, 0, 0],
                                   atol=1e-16)
    assert p.eps_beta == 0.0


@pytest.mark.parametrize("hand_p", [1, -1])
@pytest.mark.parametrize("x", [(0.0, 0.0), (0.5, 0.3)])
def test_line_of_action_normal_to_tooth_line(hand_p, x):
    """Independent check of the hand sign: the pinion's pitch helix (right hand = right-handed
    screw about +x) is x = hand r theta / tan(beta_w) at y = r cos theta, z = r sin theta; the
    contact normal must be perpendicular to its tangent at the operating pitch point."""
    p = pair(24.0, z=(40, 57), x=x, hand_p=hand_p)
    r = p.r_wp
    tan_bw = math.tan(p.beta) * r / p.pinion.r
    th = 1e-6
    pt = lambda t: np.array([hand_p * r * t / tan_bw, r * math.cos(t), r * math.sin(t)])
    tangent = (pt(th) - pt(-th)) / (2 * th)
    for sigma in (1, -1):
        n = mesh_vectors(p, sigma)[0][:3]
        assert abs(n @ tangent) / np.linalg.norm(tangent) < 1e-9
        # wrong hand would not be perpendicular
        n_bad = n * np.array([-1, 1, 1])
        assert abs(n_bad @ tangent) / np.linalg.norm(tangent) > 0.1
    assert p.s == -hand_p == p.gear.hand


@pytest.mark.parametrize("T_p", [5.0, -5.0])
def test_loaded_flank_sign(T_p):
    """A pinion torque T_p (gear held) turns the pinion by T_p/k_t; the loaded flank's compression
    -sigma*delta must then be positive, and the mesh reaction torque on the pinion opposes T_p."""
    p = pair(12.0)
    sigma = sigma_from_pinion_torque(T_p)
    h_p, h_g = mesh_vectors(p, sigma)
    delta = h_p @ rigid(th=(np.sign(T_p) * 1e-4, 0, 0))
    assert compression_sign(sigma) * delta > 0
    k = 1e8
    F_p = -k * delta * h_p                                  # generalised mesh force on the pinion
    assert np.sign(F_p[3]) == -np.sign(T_p)
    # the force on the pinion pushes it away from the gear's tooth: along the gear's outward
    # flank normal, which for the pinion centred at the origin has a tangential (z) part
    # opposite to T_p
    assert np.sign(F_p[2]) == -np.sign(T_p)


# --- contact point / direction in the rotating body frames ---------------------------------
def test_contact_point_in_body_frames():
    p = pair(18.0, z=(50, 70), x=(0.2, 0.1))
    np.testing.assert_allclose(contact_point_in_body(p, "pinion", 0.0), [0, p.r_wp, 0], atol=1e-15)
    np.testing.assert_allclose(contact_point_in_body(p, "gear", 0.0), [0, -p.r_wg, 0], atol=1e-15)
    ang = np.array([0.3, -1.2, 4.0])
    for which, centre in (("pinion", np.zeros(3)), ("gear", np.array([0, p.a_w, 0]))):
        c = contact_point_in_body(p, which, ang, x=0.01)
        assert c.shape == (3, 3)
        for a, cb in zip(ang, c):
            # rotate the body-frame point back to the stationary frame: the fixed pitch point
            R = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
            np.testing.assert_allclose(R @ cb + centre, [0.01, p.r_wp, 0], atol=1e-15)
            d = line_of_action_in_body(p, which, a, sigma=-1)
            h = mesh_vectors(p, -1)[0 if which == "pinion" else 1]
            np.testing.assert_allclose(R @ d, h[:3], atol=1e-15)
        th = contact_polar_angle(p, which, ang)
        r = p.r_wp if which == "pinion" else p.r_wg
        np.testing.assert_allclose(c[:, 1:], r * np.c_[np.cos(th), np.sin(th)], atol=1e-15)
    # the point turns backwards in the body frame
    assert contact_polar_angle(p, "pinion", 0.1) == pytest.approx(2 * math.pi - 0.1)


def test_mesh_vector_in_body_consistency():
    p = pair(24.0)
    for which, k in (("pinion", 0), ("gear", 1)):
        np.testing.assert_allclose(mesh_vector_in_body(p, which, 0.0, 1), mesh_vectors(p, 1)[k],
                                   atol=1e-15)
    # frame invariance: the body-frame row applied to body-frame DOFs gives the same delta
    a = 0.7
    R = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    rng = np.random.default_rng(1)
    q_stat = rng.normal(size=6)
    q_body = np.r_[R.T @ q_stat[:3], R.T @ q_stat[3:]]
    h0 = mesh_vectors(p, 1)[0]
    assert mesh_vector_in_body(p, "pinion", a, 1) @ q_body == pytest.approx(h0 @ q_stat)
    # a rim node at the contact radius: no lever arm for the translations' row
    node = contact_point_in_body(p, "pinion", a)
    hv = mesh_vector_in_body(p, "pinion", a, 1, node=node)
    np.testing.assert_allclose(hv[3:], 0, atol=1e-16)


# --- profile shift -------------------------------------------------------------------------
@pytest.mark.parametrize("x", [(0.3, 0.2), (0.5, -0.1), (-0.2, -0.1)])
def test_profile_shift_operating_values(x):
    p = pair(15.0, z=(25, 60), x=x)
    an = 20 * D
    inv_wt = involute(p.alpha_t) + 2 * math.tan(an) * (x[0] + x[1]) / 85
    assert math.tan(p.alpha_wt) - p.alpha_wt == pytest.approx(inv_wt, rel=1e-12)
    assert p.a_w == pytest.approx(p.a * math.cos(p.alpha_t) / math.cos(p.alpha_wt), rel=1e-13)
    assert p.r_wp + p.r_wg == pytest.approx(p.a_w, rel=1e-14)
    assert p.r_wp / p.r_wg == pytest.approx(25 / 60)
    # direct check with an independent root finder (Newton from the reference angle)
    a = p.alpha_t
    for _ in range(50):
        a -= (math.tan(a) - a - inv_wt) / math.tan(a) ** 2
    assert p.alpha_wt == pytest.approx(a, abs=1e-14)
    # sign: positive shift sum opens the centre distance, and the tip radii move with x
    assert (p.a_w > p.a) == (x[0] + x[1] > 0)
    assert p.pinion.r_a == pytest.approx(p.pinion.r + MN * (1 + x[0]))


def test_inverse_involute_roundtrip():
    for a in (0.1, 0.3562, 0.6, 1.2):
        assert inverse_involute(involute(a)) == pytest.approx(a, abs=1e-13)
    with pytest.raises(ValueError, match="value"):
        inverse_involute(-0.01)


# --- validation ----------------------------------------------------------------------------
@pytest.mark.parametrize("kw,name", [
    (dict(z=4), "z"), (dict(m_n=0.0), "m_n"), (dict(m_n=-1e-3), "m_n"),
    (dict(beta=45 * D), "beta"), (dict(beta=-0.1), "beta"), (dict(b=-0.01), "b"),
    (dict(b=0.0), "b"), (dict(hand=0), "hand"), (dict(alpha_n=0.0), "alpha_n"),
    (dict(z=12.5), "z"),
])
def test_gear_validation(kw, name):
    args = dict(m_n=MN, z=40, alpha_n=20 * D, beta=12 * D, hand=1, b=0.03)
    args.update(kw)
    with pytest.raises(ValueError) as err:
        Gear(**args)
    msg = str(err.value)
    assert msg.startswith(f"{name} = ") and "allowed" in msg


def test_pair_validation():
    g1 = Gear.from_deg(MN, 40, 20, 12, 1, 0.03)
    with pytest.raises(ValueError, match="gear.hand"):
        GearPair(g1, Gear.from_deg(MN, 40, 20, 12, 1, 0.03))
    with pytest.raises(ValueError, match="gear.beta"):
        GearPair(g1, Gear.from_deg(MN, 40, 20, 15, -1, 0.03))
    with pytest.raises(ValueError, match="gear.m_n"):
        GearPair(g1, Gear.from_deg(2e-3, 40, 20, 12, -1, 0.03))
    with pytest.raises(ValueError, match="gear.alpha_n"):
        GearPair(g1, Gear.from_deg(MN, 40, 25, 12, -1, 0.03))
    # contact ratio < 1: stub teeth
    with pytest.raises(ValueError, match="eps_alpha"):
        GearPair.from_deg(MN, 40, 40, 20, 12, 0.03, ha_star=0.4, hf_star=0.6)
    # interference: tiny pinion with a large gear
    with pytest.raises(ValueError, match="r_a"):
        GearPair.from_deg(MN, 6, 100, 20, 0, 0.03)
    # spur: hands need not be opposite
    GearPair(Gear.from_deg(MN, 40, 20, 0, 1, 0.03), Gear.from_deg(MN, 40, 20, 0, 1, 0.03))
    with pytest.raises(ValueError, match="sigma"):
        mesh_vectors(pair(), 0)
