"""Checks of the Timoshenko shaft element (gear_rig.core.elements.shaft)."""
import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq

from gear_rig.core.elements.shaft import assemble_shaft, shaft_element, shear_coefficient_circle

E, NU, RHO = 2.1e11, 0.3, 7850.0
G = E / (2 * (1 + NU))


def _dofs(n_nodes, which):
    return (6 * np.arange(n_nodes)[:, None] + np.asarray(which)[None, :]).ravel()


def _freqs(K, M, keep):
    K = K.toarray() if hasattr(K, "toarray") else K
    M = M.toarray() if hasattr(M, "toarray") else M
    w2 = sla.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)
    return np.sqrt(np.abs(w2))


def _section(r):
    A, I = np.pi * r**2, np.pi * r**4 / 4
    return A, I, shear_coefficient_circle(NU)


def _timo_pinned(m, L, r):
    """Lower root of (EI k^2 + kGA - rho I w^2)(kGA k^2 - rho A w^2) = (kGA k)^2."""
    A, I, kap = _section(r)
    k, kGA = m * np.pi / L, kap * G * A
    a = RHO * I * RHO * A
    b = -((E * I * k**2 + kGA) * RHO * A + RHO * I * kGA * k**2)
    c = E * I * kGA * k**4
    return np.sqrt((-b - np.sqrt(b * b - 4 * a * c)) / (2 * a))


def _timo_clamped(n_modes, L, r, w_max):
    """Clamped-clamped roots of the Timoshenko ODEs by a transfer matrix (z = v, v', th, th')."""
    A, I, kap = _section(r)
    kGA = kap * G * A

    def det(w):
        Amat = np.array([[0, 1, 0, 0],
                         [-RHO * A * w**2 / kGA, 0, 0, 1],
                         [0, 0, 0, 1],
                         [0, -kGA / (E * I), (kGA - RHO * I * w**2) / (E * I), 0]])
        P = sla.expm(Amat * L)
        return P[0, 1] * P[2, 3] - P[0, 3] * P[2, 1]

    ws = np.linspace(w_max * 1e-3, w_max, 3000)
    d = np.array([det(w) for w in ws])
    roots = [brentq(det, ws[i], ws[i + 1], xtol=1e-12 * w_max)
             for i in np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0]]
    assert len(roots) >= n_modes
    return np.array(roots[:n_modes])


def test_shear_coefficient():
    assert shear_coefficient_circle(0.3) == pytest.approx(6 * 1.3**2 / (7 + 3.6 + 0.36), rel=1e-14)
    assert shear_coefficient_circle(0.3, 0.0) == shear_coefficient_circle(0.3)
    assert shear_coefficient_circle(0.3, 0.999) == pytest.approx(1.3 / 2.3, rel=1e-3)
    assert shaft_element(0.1, 0.02, E, NU, RHO, shear_coefficient=0.5).kappa == 0.5


def test_symmetry_skew_definiteness():
    for ri in (0.0, 0.012):
        e = shaft_element(0.07, 0.02, E, NU, RHO, inner_radius=ri)
        for name in ("M", "K", "Ms", "Mt"):
            a = getattr(e, name)
            assert np.abs(a - a.T).max() <= 1e-14 * np.abs(a).max(), name
        assert np.abs(e.Mc + e.Mc.T).max() <= 1e-14 * np.abs(e.Mc).max()
        assert np.abs(e.Mc).max() > 0
        assert np.linalg.eigvalsh(e.M).min() > 0
        assert np.linalg.eigvalsh(e.Ms).min() > -1e-12 * np.abs(e.Ms).max()
        assert np.linalg.eigvalsh(e.K).min() > -1e-9 * np.abs(e.K).max()


def test_matches_nelson_closed_form():
    """Integrated plane matrices = the closed forms of Przemieniecki / Nelson 1980."""
    L, r = 0.05, 0.02
    e = shaft_element(L, r, E, NU, RHO)
    p, A, I = e.phi, e.area, e.I
    a, b = 22 + 38.5 * p + 17.5 * p * p, 13 + 31.5 * p + 17.5 * p * p
    c, d = 4 + 7 * p + 3.5 * p * p, 3 + 7 * p + 3.5 * p * p
    s, t = 156 + 294 * p + 140 * p * p, 54 + 126 * p + 70 * p * p
    MT = RHO * A * L / (420 * (1 + p)**2) * np.array(
        [[s, a * L, t, -b * L], [a * L, c * L**2, b * L, -d * L**2],
         [t, b * L, s, -a * L], [-b * L, -d * L**2, -a * L, c * L**2]])
    f, g, h = (3 - 15 * p) * L, (4 + 5 * p + 10 * p * p) * L**2, (-1 - 5 * p + 5 * p * p) * L**2
    MR = RHO * I / (30 * L * (1 + p)**2) * np.array(
        [[36, f, -36, f], [f, g, -f, h], [-36, -f, 36, -f], [f, h, -f, g]])
    KB = E * I / ((1 + p) * L**3) * np.array(
        [[12, 6 * L, -12, 6 * L], [6 * L, (4 + p) * L**2, -6 * L, (2 - p) * L**2],
         [-12, -6 * L, 12, -6 * L], [6 * L, (2 - p) * L**2, -6 * L, (4 + p) * L**2]])
    xy = [1, 5, 7, 11]
    for got, want in ((e.M[np.ix_(xy, xy)], MT + MR), (e.K[np.ix_(xy, xy)], KB),
                      (e.Ms[np.ix_(xy, xy)], MT), (e.Mt[np.ix_(xy, xy)], MR)):
        assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()


def test_sign_convention_rigid_and_static():
    L, r = 0.3, 0.02
    e = shaft_element(L, r, E, NU, RHO)
    # rigid rotations: about z, u_y = +a x, th_z = a; about y, u_z = -a x, th_y = a
    qz = np.zeros(12); qz[[5, 11]] = 1.0; qz[7] = L
    qy = np.zeros(12); qy[[4, 10]] = 1.0; qy[8] = -L
    for q in (qz, qy):
        assert np.abs(e.K @ q).max() <= 1e-9 * np.abs(e.K).max() * L
    wrong = qy.copy(); wrong[8] = L
    assert np.abs(e.K @ wrong).max() > 1e-3 * np.abs(e.K).max() * L
    # cantilever, one element, exact Timoshenko static response
    free = np.arange(6, 12)
    Kff = e.K[np.ix_(free, free)]
    P = 1e3
    w_exact = P * L**3 / (3 * E * e.I) + P * L / (e.kappa * G * e.area)
    tilt = P * L**2 / (2 * E * e.I)
    uy = np.linalg.solve(Kff, np.eye(6)[1] * P)
    uz = np.linalg.solve(Kff, np.eye(6)[2] * P)
    assert uy[1] == pytest.approx(w_exact, rel=1e-10) and uy[5] == pytest.approx(tilt, rel=1e-10)
    assert uz[2] == pytest.approx(w_exact, rel=1e-10) and uz[4] == pytest.approx(-tilt, rel=1e-10)
    assert np.linalg.solve(Kff, np.eye(6)[0] * P)[0] == pytest.approx(P * L / (E * e.area))
    assert np.linalg.solve(Kff, np.eye(6)[3] * P)[3] == pytest.approx(P * L / (G * e.J))


def test_coriolis_kernel_of_translation():
    """Mc q = int rho S u: a unit u_y translation gives +mass on u_z, nothing elsewhere."""
    x = np.linspace(0, 0.5, 6)
    s = assemble_shaft(x, 0.03, E, NU, RHO)
    q = np.zeros(s.n_dofs); q[1::6] = 1.0
    f = s.Mc @ q
    mass = RHO * np.pi * 0.03**2 * 0.5
    assert f[2::6].sum() == pytest.approx(mass, rel=1e-12)
    assert np.abs(np.delete(f, _dofs(6, [2, 4]))).max() <= 1e-12 * mass
    assert (s.Ms @ q)[1::6].sum() == pytest.approx(mass, rel=1e-12)


def test_free_shaft_six_rigid_modes():
    x = np.array([0.0, 0.05, 0.12, 0.2, 0.31, 0.4])
    s = assemble_shaft(x, [0.02, 0.025, 0.03, 0.025, 0.02], E, NU, RHO,
                       inner_radii=[0.0, 0.01, 0.0, 0.0, 0.005])
    w = _freqs(s.K, s.M, np.arange(s.n_dofs))
    assert np.all(w[:6] < 1e-5 * w[6])
    assert w[6] > 2 * np.pi * 100.0


def test_pinned_pinned_thick_beam():
    L, r, ne = 0.4, 0.05, 40                 # L/r = 8: shear and rotary inertia matter
    s = assemble_shaft(np.linspace(0, L, ne + 1), r, E, NU, RHO)
    want = np.array([_timo_pinned(m, L, r) for m in (1, 2, 3)])
    A, I, _ = _section(r)
    eb = (np.arange(1, 4) * np.pi / L)**2 * np.sqrt(E * I / (RHO * A))
    assert np.all(eb / want > 1.05)           # Euler-Bernoulli clearly off
    for plane in ([1, 5], [2, 4]):
        keep = np.setdiff1d(_dofs(ne + 1, plane), [plane[0], 6 * ne + plane[0]])
        got = _freqs(s.K, s.M, keep)[:3]
        err = np.abs(got / want - 1)
        assert err.max() < 5e-3, err


def test_clamped_clamped_thick_beam():
    L, r, ne = 0.4, 0.05, 40
    s = assemble_shaft(np.linspace(0, L, ne + 1), r, E, NU, RHO)
    keep = _dofs(ne + 1, [1, 5])[2:-2]
    got = _freqs(s.K, s.M, keep)[:3]
    want = _timo_clamped(3, L, r, 1.2 * got[2])
    err = np.abs(got / want - 1)
    assert err.max() < 5e-3, err


def test_axial_and_torsion_rods():
    L, r, ne = 1.0, 0.03, 60
    s = assemble_shaft(np.linspace(0, L, ne + 1), r, E, NU, RHO)
    n = np.arange(1, 4)
    for dof, c in ((0, np.sqrt(E / RHO)), (3, np.sqrt(G / RHO))):   # clamped-free rod
        got = _freqs(s.K, s.M, _dofs(ne + 1, [dof])[1:])[:3]
        err = np.abs(got / ((2 * n - 1) * np.pi * c / (2 * L)) - 1)
        assert err.max() < 5e-3, err


def test_mesh_convergence():
    """Upper-bound errors fall with refinement: O(h^2) with shear (the element's shear strain
    is constant per element), O(h^4) in the shear-rigid (Rayleigh beam) limit."""
    L, r = 0.4, 0.05
    A, I, _ = _section(r)
    k = 2 * np.pi / L
    rayleigh = np.sqrt(E * I * k**4 / (RHO * A + RHO * I * k**2))
    for kap, want, ratio in ((None, _timo_pinned(2, L, r), 3.5), (1e8, rayleigh, 12.0)):
        errs = []
        for ne in (4, 8, 16, 32):
            s = assemble_shaft(np.linspace(0, L, ne + 1), r, E, NU, RHO, shear_coefficient=kap)
            keep = np.setdiff1d(_dofs(ne + 1, [1, 5]), [1, 6 * ne + 1])
            errs.append(_freqs(s.K, s.M, keep)[1] / want - 1)
        errs = np.array(errs)
        assert np.all(errs > 0) and np.all(errs[1:] < errs[:-1] / ratio), errs


# ------------------------------------------------------------- rotating vs stationary frame
def _nelson_gyro(s):
    """Stationary-frame Nelson gyroscopic matrix per unit Omega (built here, test only):
    virtual work of I_p Omega (dth_y th_z' - dth_z th_y') with I_p = rho J = 2 rho I."""
    n = s.n_dofs
    GN = np.zeros((n, n))
    xy, xz, T = np.array([1, 5, 7, 11]), np.array([2, 4, 8, 10]), np.diag([1.0, -1, 1, -1])
    for k, e in enumerate(s.elements):
        MR = e.Mt[np.ix_(xy, xy)] / (e.J / e.I - 1.0)     # rho I int b^T b (checked above)
        Ip = e.J / e.I
        GN[np.ix_(6 * k + xy, 6 * k + xz)] += Ip * MR @ T
        GN[np.ix_(6 * k + xz, 6 * k + xy)] -= Ip * T @ MR
    return GN


def _spectrum(M, C, K, L):
    """Eigenvalues of M q'' + C q' + K q = 0 (Cholesky-reduced first-order form, far more
    accurate here than the generalized QZ form) and each mode's whirl class (+1 fwd, -1 bwd)."""
    n = M.shape[0]
    Z, I = np.zeros((n, n)), np.eye(n)
    Li = sla.solve_triangular(np.linalg.cholesky(M), I, lower=True)     # M = Lc Lc^T
    lam, V = sla.eig(np.block([[Z, I], [-Li @ K @ Li.T, -Li @ C @ Li.T]]))
    V = Li.T @ V[:n]
    ty, tz = V[1::6], V[2::6]
    ry, rz = L * V[4::6], L * V[5::6]
    fwd = (np.abs(ty + 1j * tz)**2 + np.abs(ry + 1j * rz)**2).sum(0)
    bwd = (np.abs(ty - 1j * tz)**2 + np.abs(ry - 1j * rz)**2).sum(0)
    rest = (np.abs(V[0::6])**2 + np.abs(L * V[3::6])**2).sum(0)
    tot = fwd + bwd + rest
    cls = np.where(fwd > 0.999 * tot, 1, np.where(bwd > 0.999 * tot, -1, 0))
    assert np.all((cls != 0) | (rest > 0.999 * tot)), "mixed whirl direction"
    return lam, cls


def test_rotating_frame_equals_shifted_nelson():
    L, ne = 0.6, 8
    x = np.linspace(0, L, ne + 1)
    s = assemble_shaft(x, [0.04, 0.04, 0.05, 0.05, 0.05, 0.05, 0.04, 0.04],
                       E, NU, RHO, inner_radii=0.01)
    M, K = s.M.toarray(), s.K.toarray()
    spring = np.array([1e8, 2e8, 2e8, 1e5, 3e5, 3e5])        # isotropic in y-z
    for node in (0, ne):
        K[6 * node:6 * node + 6, 6 * node:6 * node + 6] += np.diag(spring)
    w1 = _freqs(K, M, np.arange(s.n_dofs))[0]
    Om = 0.6 * w1
    lam_s, cls_s = _spectrum(M, Om * _nelson_gyro(s), K, L)
    Ms, Mt = s.Ms.toarray(), s.Mt.toarray()
    lam_r, cls_r = _spectrum(M, s.G_cor(Om).toarray(), K + Om**2 * (Mt - Ms), L)
    assert np.abs(lam_s.real).max() < 1e-6 * np.abs(lam_s).max()
    pred = lam_s - 1j * Om * cls_s                            # forward: -Omega, backward: +Omega
    for c in (-1, 0, 1):
        a = np.sort(pred[cls_s == c].imag)
        b = np.sort(lam_r[cls_r == c].imag)
        assert a.size == b.size and a.size > 0, c
        rel = np.abs(a - b) / np.maximum(np.abs(a), Om)
        assert rel.max() < 1e-6, (c, rel.max())
    # the comparison is sensitive: dropping the tilt stiffening breaks it
    lam_x, cls_x = _spectrum(M, s.G_cor(Om).toarray(), K - Om**2 * Ms, L)
    a, b = np.sort(pred[cls_s == 1].imag), np.sort(lam_x[cls_x == 1].imag)
    assert a.size != b.size or (np.abs(a - b) / np.maximum(np.abs(a), Om)).max() > 1e-4
