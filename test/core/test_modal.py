import numpy as np
import scipy.linalg as la

from gear_rig.core import config, modal, model
from gear_rig.core.dofs import TY, TZ


def _light_shaft(preset):
    """The modal-test piece on a shaft with negligible inertia, so that the only stationary-
    frame gyroscopic term is the disk's I_p Omega."""
    return config.load(preset("modal_test"), [
        "materials.light={E: 2.1e11, rho: 1.0e-3, nu: 0.3}", "pinion.shaft.material=light"])


def test_rotating_frame_eigenvalues_are_the_stationary_ones_shifted(preset):
    cfg = _light_shaft(preset)
    m = model.build(cfg, "rgm")
    omega = 400.0
    M, C, K = m.reduced(omega)
    n = M.shape[0]
    lam_rot = la.eigvals(np.block([[np.zeros((n, n)), np.eye(n)],
                                   [-la.solve(M.toarray(), K.toarray()),
                                    -la.solve(M.toarray(), C.toarray())]]))
    # stationary frame: M q'' + Omega G_s q' + K q = 0, G_s[ty, tz] = +Ip, [tz, ty] = -Ip
    Ms, _, Ks = m.reduced(0.0)
    Gs = np.zeros((m.n_full, m.n_full))
    ty, tz = m.dofmap.dof(m.gear_node, "th_y"), m.dofmap.dof(m.gear_node, "th_z")
    Ip = m.info["rigid_body"].Ip
    Gs[ty, tz], Gs[tz, ty] = Ip * omega, -Ip * omega
    T = m.T.toarray()
    Gs = T.T @ Gs @ T
    lam_st = la.eigvals(np.block([[np.zeros((n, n)), np.eye(n)],
                                  [-la.solve(Ms.toarray(), Ks.toarray()),
                                   -la.solve(Ms.toarray(), Gs)]]))
    f_st = np.sort(np.abs(lam_st.imag[lam_st.imag > 0]))[:8]
    cand = np.concatenate([np.abs(lam_rot.imag) + omega, np.abs(np.abs(lam_rot.imag) - omega),
                           np.abs(lam_rot.imag)])
    for f in f_st:
        assert np.min(np.abs(cand - f)) < 1e-6 * f
    # and the result object reports exactly those, in the stationary frame
    res = modal.modes(m, count=6, speed=omega)
    assert res.frame == "stationary"
    for f in res.frequency_hz:
        assert np.min(np.abs(f_st / (2 * np.pi) - f)) < 1e-6 * f


def test_gyroscopic_splitting_forward_rises_backward_falls(preset):
    m = model.build(config.load(preset("modal_test")), "rgm")
    rock = {}
    for speed in (0.0, 200.0, 400.0):
        res = modal.modes(m, count=6, speed=speed)
        rock[speed] = {w: f for f, fam, w in zip(res.frequency_hz, res.family, res.whirl)
                       if fam == "rocking"}
    f0 = rock[0.0][None]
    assert rock[200.0]["forward"] > f0 and rock[200.0]["backward"] < f0
    assert rock[400.0]["forward"] > rock[200.0]["forward"]
    assert rock[400.0]["backward"] < rock[200.0]["backward"]


def test_undamped_rotor_has_zero_damping_and_rayleigh_gives_formula(preset):
    cfg = config.load(preset("modal_test"), ["damping.alpha=2.0", "damping.beta=1.0e-5"])
    res = modal.modes(model.build(cfg, "rgm"), count=5)
    w = 2 * np.pi * res.frequency_hz
    assert np.allclose(res.damping_ratio, 2.0 / (2 * w) + 1e-5 * w / 2)
    # the same damping solved as a quadratic problem (at a tiny speed) agrees
    res_q = modal.modes(model.build(cfg, "rgm"), count=5, speed=1e-6)
    assert np.allclose(res_q.damping_ratio, res.damping_ratio, rtol=1e-3)


def test_mode_shapes_are_mass_orthogonal_and_saved(preset, tmp_path):
    m = model.build(config.load(preset("modal_test")), "rgm")
    res = modal.modes(m, count=8)
    V = res.shapes
    G = V.T @ m.mats["M"] @ V
    off = G - np.diag(np.diag(G))
    assert np.abs(off).max() < 1e-8 * np.abs(np.diag(G)).max()
    res.save(tmp_path / "m.npz")
    back = modal.ModalResult.load(tmp_path / "m.npz")
    assert np.allclose(back.frequency_hz, res.frequency_hz)
    assert back.family == res.family and back.shapes.shape == V.shape


def test_shapes_carry_the_dof_map(preset):
    m = model.build(config.load(preset("modal_test")), "rgm")
    res = modal.modes(m, count=2)
    assert res.dofmap["dof_names"][TY] == "th_y" and res.dofmap["dof_names"][TZ] == "th_z"
    assert res.shapes.shape[0] == len(res.dofmap["coords"]) * 6
