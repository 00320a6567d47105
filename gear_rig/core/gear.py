"""Involute helical gear geometry and the rigid-body mesh (line-of-action) vectors.

Units: SI throughout (m, rad).  Degrees are accepted only by the ``*_deg`` constructors.

Frame and DOF order: :mod:`gear_rig.core.dofs` (x along the shafts, pinion centre at the origin,
gear centre at ``(0, a_w, 0)``, z tangential at the pitch point, DOFs
``[u_x, u_y, u_z, th_x, th_y, th_z]``).

Sign conventions (stated once, used by every function here)
-----------------------------------------------------------
``hand``
    +1 right hand, -1 left hand, in the usual screw sense: a right-hand tooth advances along the
    axis like a right-handed screw turned positively about it.  On the pinion's pitch cylinder at
    the pitch point ``(0, r_p, 0)`` a right-hand tooth line has the direction
    ``(cos beta, 0, hand_p sin beta)``.  An external pair needs opposite hands.
``s`` (the hand sign in the mesh vectors of physics-notes)
    The notes write the axial direction cosine as ``+s sin(beta_b)`` while ``n_z > 0``.  A tooth
    normal must be perpendicular to the tooth line above, which gives ``n_x / n_z = -hand_p
    tan(beta_w)``; hence ``s = -hand_p = hand_g`` (the *gear's* hand).  :attr:`GearPair.s` holds it
    and ``test_gear`` checks the perpendicularity independently.  (For a pair symmetric about
    ``x = 0`` the choice only mirrors the model in x.)
``sigma`` (loaded flank)
    ``sigma = +1``: the pinion's flank facing -z at the pitch point is loaded (and the gear's flank
    facing +z); ``sigma = -1``: the pinion's flank facing +z.  In terms of the torque ``T_p``
    applied to the pinion about +x and carried through the mesh, ``sigma = -sign(T_p)``
    (:func:`sigma_from_pinion_torque`): a pinion driving while turning about +x has ``sigma = -1``.
    With the vectors exactly as in physics-notes, the mesh deflection ``delta = h_p.q_p + h_g.q_g``
    is the *compression* of the loaded flank times ``-sigma`` (:func:`compression_sign`); the
    stiffness ``k h h^T`` does not depend on that sign, a static preload or a contact-loss check
    does.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.optimize import brentq

from gear_rig.core.dofs import NDOF

_DEG = math.pi / 180.0


def involute(alpha: float) -> float:
    """``inv(alpha) = tan(alpha) - alpha``."""
    return math.tan(alpha) - alpha


def inverse_involute(value: float) -> float:
    """The angle ``alpha`` in (0, pi/2) with ``inv(alpha) = value`` (``value`` > 0)."""
    if not value > 0.0:
        raise ValueError(f"inverse_involute: value = {value!r} must be > 0 (an angle in (0, pi/2))")
    hi = 0.5 * math.pi - 1e-12
    return brentq(lambda a: involute(a) - value, 1e-12, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps,
                  maxiter=200)


def _check(name: str, value, ok: bool, allowed: str) -> None:
    if not ok:
        raise ValueError(f"{name} = {value!r} is outside the allowed range: {allowed}")


@dataclass(frozen=True)
class Gear:
    """Tooth geometry of one involute helical gear (SI; angles in rad).

    ``m_n`` normal module, ``z`` teeth, ``alpha_n`` normal pressure angle, ``beta`` helix angle at
    the reference cylinder (>= 0; the sign is in ``hand``), ``hand`` +1 right / -1 left (see module
    doc), ``b`` face width, ``ha_star`` / ``hf_star`` addendum / dedendum coefficients (of the
    basic rack, times ``m_n``), ``x`` profile shift coefficient.
    """

    m_n: float
    z: int
    alpha_n: float
    beta: float
    hand: int
    b: float
    ha_star: float = 1.0
    hf_star: float = 1.25
    x: float = 0.0

    def __post_init__(self) -> None:
        _check("m_n", self.m_n, math.isfinite(self.m_n) and self.m_n > 0, "m_n > 0 (m)")
        _check("z", self.z, float(self.z) == int(self.z) and int(self.z) >= 5,
               "integer z >= 5")
        object.__setattr__(self, "z", int(self.z))
        _check("alpha_n", self.alpha_n, 0.0 < self.alpha_n < 45 * _DEG,
               "0 < alpha_n < 45 deg (0.785 rad)")
        _check("beta", self.beta, 0.0 <= self.beta < 45 * _DEG,
               "0 <= beta < 45 deg (0.785 rad); the hand carries the sign")
        _check("hand", self.hand, self.hand in (1, -1), "+1 (right) or -1 (left)")
        object.__setattr__(self, "hand", int(self.hand))
        _check("b", self.b, math.isfinite(self.b) and self.b > 0, "face width b > 0 (m)")
        _check("ha_star", self.ha_star, 0.0 <= self.ha_star <= 2.0, "0 <= ha_star <= 2")
        _check("hf_star", self.hf_star, 0.0 < self.hf_star <= 2.5, "0 < hf_star <= 2.5")
        _check("x", self.x, -1.5 <= self.x <= 1.5, "-1.5 <= x <= 1.5")
        _check("r_f", self.r_f, self.r_f > 0, "root radius r_f = r - m_n (hf_star - x) > 0")
        _check("r_a", self.r_a, self.r_a > self.r_b,
               f"tip radius above the base radius r_b = {self.r_b!r} m")

    @classmethod
    def from_deg(cls, m_n: float, z: int, alpha_n_deg: float, beta_deg: float, hand: int, b: float,
                 ha_star: float = 1.0, hf_star: float = 1.25, x: float = 0.0) -> "Gear":
        """Same as the constructor with the two angles in degrees."""
        return cls(m_n, z, alpha_n_deg * _DEG, beta_deg * _DEG, hand, b, ha_star, hf_star, x)

    # --- derived (reference) geometry -------------------------------------------------------
    @property
    def m_t(self) -> float:
        """Transverse module ``m_n / cos(beta)``."""
        return self.m_n / math.cos(self.beta)

    @property
    def alpha_t(self) -> float:
        """Transverse pressure angle, ``tan(a_t) = tan(a_n) / cos(beta)``."""
        return math.atan(math.tan(self.alpha_n) / math.cos(self.beta))

    @property
    def beta_b(self) -> float:
        """Base helix angle, ``sin(b_b) = sin(beta) cos(a_n)``."""
        return math.asin(math.sin(self.beta) * math.cos(self.alpha_n))

    @property
    def r(self) -> float:
        """Reference (pitch) radius ``m_n z / (2 cos beta)``."""
        return 0.5 * self.z * self.m_t

    @property
    def r_b(self) -> float:
        """Base radius ``r cos(a_t)``."""
        return self.r * math.cos(self.alpha_t)

    @property
    def r_a(self) -> float:
        """Tip radius ``r + m_n (ha_star + x)`` (no tip shortening)."""
        return self.r + self.m_n * (self.ha_star + self.x)

    @property
    def r_f(self) -> float:
        """Root radius ``r - m_n (hf_star - x)``."""
        return self.r - self.m_n * (self.hf_star - self.x)

    @property
    def p_bt(self) -> float:
        """Transverse base pitch ``2 pi r_b / z = pi m_t cos(a_t)``."""
        return 2.0 * math.pi * self.r_b / self.z

    def to_dict(self) -> dict:
        return {"m_n": self.m_n, "z": self.z, "alpha_n": self.alpha_n, "beta": self.beta,
                "hand": self.hand, "b": self.b, "ha_star": self.ha_star, "hf_star": self.hf_star,
                "x": self.x, "r": self.r, "r_b": self.r_b, "r_a": self.r_a, "r_f": self.r_f}


@dataclass(frozen=True)
class GearPair:
    """External helical pair: ``pinion`` (centre at the origin) and ``gear`` (centre ``(0, a_w, 0)``).

    Normal module, normal pressure angle and helix angle must match; hands must be opposite
    (unless spur).  The effective face width is ``min(b_p, b_g)``.  Operating values (``alpha_wt``,
    ``a_w``, ``r_wp``, ``r_wg``) account for the profile shifts (zero backlash).
    Raises ``ValueError`` for impossible input, including ``eps_alpha < 1`` and tip interference.
    """

    pinion: Gear
    gear: Gear

    def __post_init__(self) -> None:
        p, g = self.pinion, self.gear
        for name in ("m_n", "alpha_n", "beta"):
            vp, vg = getattr(p, name), getattr(g, name)
            _check(f"gear.{name}", vg, math.isclose(vp, vg, rel_tol=1e-12, abs_tol=1e-15),
                   f"equal to pinion.{name} = {vp!r}")
        if p.beta > 0:
            _check("gear.hand", g.hand, g.hand == -p.hand,
                   f"opposite to pinion.hand = {p.hand} for an external pair")
        inv_target = involute(p.alpha_t) + 2 * math.tan(p.alpha_n) * (p.x + g.x) / (p.z + g.z)
        _check("pinion.x + gear.x", p.x + g.x, inv_target > 0,
               "x1 + x2 > -(z1 + z2) inv(alpha_t) / (2 tan alpha_n)")
        # path of contact and interference
        lim = self.a_w * math.sin(self.alpha_wt)
        for who, gg in (("pinion", p), ("gear", g)):
            ext = math.sqrt(gg.r_a ** 2 - gg.r_b ** 2)
            _check(f"{who}.r_a", gg.r_a, ext <= lim * (1 + 1e-12),
                   f"tip radius <= {math.hypot(lim, gg.r_b)!r} m (beyond it the tip meets the mate "
                   "inside its base circle: interference)")
        _check("eps_alpha", self.eps_alpha, self.eps_alpha >= 1.0,
               "transverse contact ratio eps_alpha >= 1 (with these z, x, ha_star)")

    @classmethod
    def from_deg(cls, m_n: float, z_p: int, z_g: int, alpha_n_deg: float, beta_deg: float,
                 b: float, hand_p: int = 1, x_p: float = 0.0, x_g: float = 0.0,
                 ha_star: float = 1.0, hf_star: float = 1.25, b_g: float | None = None
                 ) -> "GearPair":
        """Pair with shared rack data; the gear gets the opposite hand (angles in degrees)."""
        pin = Gear.from_deg(m_n, z_p, alpha_n_deg, beta_deg, hand_p, b, ha_star, hf_star, x_p)
        gea = Gear.from_deg(m_n, z_g, alpha_n_deg, beta_deg, -hand_p, b if b_g is None else b_g,
                            ha_star, hf_star, x_g)
        return cls(pin, gea)

    # --- shared rack values ------------------------------------------------------------------
    @property
    def m_n(self) -> float:
        return self.pinion.m_n

    @property
    def alpha_n(self) -> float:
        return self.pinion.alpha_n

    @property
    def beta(self) -> float:
        return self.pinion.beta

    @property
    def m_t(self) -> float:
        return self.pinion.m_t

    @property
    def alpha_t(self) -> float:
        return self.pinion.alpha_t

    @property
    def beta_b(self) -> float:
        return self.pinion.beta_b

    @property
    def b(self) -> float:
        """Effective (common) face width ``min(b_p, b_g)``."""
        return min(self.pinion.b, self.gear.b)

    @property
    def s(self) -> int:
        """Hand sign of the physics-notes mesh vectors: ``hand_g = -hand_p`` (module doc)."""
        return self.gear.hand if self.beta > 0 else 1

    @property
    def ratio(self) -> float:
        """``u = z_g / z_p``."""
        return self.gear.z / self.pinion.z

    # --- operating values -------------------------------------------------------------------
    @property
    def a(self) -> float:
        """Reference centre distance ``r_p + r_g``."""
        return self.pinion.r + self.gear.r

    @property
    def inv_alpha_wt(self) -> float:
        """``inv(a_wt) = inv(a_t) + 2 tan(a_n) (x1 + x2) / (z1 + z2)``."""
        p, g = self.pinion, self.gear
        return involute(p.alpha_t) + 2 * math.tan(p.alpha_n) * (p.x + g.x) / (p.z + g.z)

    @cached_property
    def alpha_wt(self) -> float:
        """Working transverse pressure angle (equal to ``alpha_t`` when ``x1 + x2 = 0``)."""
        p, g = self.pinion, self.gear
        if p.x + g.x == 0.0:
            return p.alpha_t
        return inverse_involute(self.inv_alpha_wt)

    @property
    def a_w(self) -> float:
        """Operating centre distance ``a cos(a_t) / cos(a_wt) = (r_bp + r_bg) / cos(a_wt)``."""
        return (self.pinion.r_b + self.gear.r_b) / math.cos(self.alpha_wt)

    @property
    def r_wp(self) -> float:
        """Pinion operating pitch radius ``r_bp / cos(a_wt)``."""
        return self.pinion.r_b / math.cos(self.alpha_wt)

    @property
    def r_wg(self) -> float:
        """Gear operating pitch radius ``r_bg / cos(a_wt)``."""
        return self.gear.r_b / math.cos(self.alpha_wt)

    @property
    def p_bt(self) -> float:
        """Transverse base pitch ``pi m_t cos(a_t)``."""
        return self.pinion.p_bt

    @property
    def g_alpha(self) -> float:
        """Length of path of contact
        ``sqrt(r_ap^2 - r_bp^2) + sqrt(r_ag^2 - r_bg^2) - a_w sin(a_wt)``."""
        p, g = self.pinion, self.gear
        return (math.sqrt(p.r_a ** 2 - p.r_b ** 2) + math.sqrt(g.r_a ** 2 - g.r_b ** 2)
                - self.a_w * math.sin(self.alpha_wt))

    @property
    def eps_alpha(self) -> float:
        """Transverse contact ratio ``g_alpha / p_bt``."""
        return self.g_alpha / self.p_bt

    @property
    def eps_beta(self) -> float:
        """Overlap ratio ``b sin(beta) / (pi m_n)``."""
        return self.b * math.sin(self.beta) / (math.pi * self.m_n)

    @property
    def eps_gamma(self) -> float:
        """Total contact ratio ``eps_alpha + eps_beta``."""
        return self.eps_alpha + self.eps_beta

    def mesh_frequency(self, omega_pinion: float) -> float:
        """Mesh frequency (Hz) ``z_p |Omega_p| / (2 pi)`` for the pinion speed in rad/s."""
        return self.pinion.z * abs(omega_pinion) / (2.0 * math.pi)

    def to_dict(self) -> dict:
        return {"pinion": self.pinion.to_dict(), "gear": self.gear.to_dict(),
                "m_t": self.m_t, "alpha_t": self.alpha_t, "beta_b": self.beta_b,
                "alpha_wt": self.alpha_wt, "a": self.a, "a_w": self.a_w, "r_wp": self.r_wp,
                "r_wg": self.r_wg, "p_bt": self.p_bt, "g_alpha": self.g_alpha,
                "eps_alpha": self.eps_alpha, "eps_beta": self.eps_beta,
                "eps_gamma": self.eps_gamma, "b": self.b, "s": self.s}


# --------------------------------------------------------------------------------------------
# signs
# --------------------------------------------------------------------------------------------
def _check_sigma(sigma: int) -> int:
    _check("sigma", sigma, sigma in (1, -1), "+1 or -1 (loaded flank)")
    return int(sigma)


def sigma_from_pinion_torque(T_p: float) -> int:
    """Loaded flank for a torque ``T_p`` (N m, about +x) applied to the pinion: ``-sign(T_p)``."""
    _check("T_p", T_p, T_p != 0 and math.isfinite(T_p), "nonzero finite torque")
    return -1 if T_p > 0 else 1


def compression_sign(sigma: int) -> int:
    """Factor turning ``delta = h_p.q_p + h_g.q_g`` into the loaded flank's compression: ``-sigma``."""
    return -_check_sigma(sigma)


# --------------------------------------------------------------------------------------------
# rigid-body mesh vectors (stationary frame of the pair at t = 0)
# --------------------------------------------------------------------------------------------
def line_of_action(pair: GearPair, sigma: int = 1) -> np.ndarray:
    """Unit line-of-action vector ``n`` (stationary frame), the translational part of ``h_p``:
    ``[s sin(b_b), -sigma sin(a_wt) cos(b_b), cos(a_wt) cos(b_b)]``.  The gear's part is ``-n``."""
    sigma = _check_sigma(sigma)
    s, bb, at = pair.s, pair.beta_b, pair.alpha_wt
    return np.array([s * math.sin(bb), -sigma * math.sin(at) * math.cos(bb),
                     math.cos(at) * math.cos(bb)])


def mesh_vectors(pair: GearPair, sigma: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Rigid-body mesh vectors ``(h_p, h_g)`` (length 6, DOF order of :mod:`dofs`) for the body
    centre nodes, exactly as physics-notes (operating values with profile shift)::

        h_p = [ s sin bb, -sigma sin a_wt cos bb,  cos a_wt cos bb, r_bp cos bb, 0, -s r_wp sin bb]
        h_g = [-s sin bb,  sigma sin a_wt cos bb, -cos a_wt cos bb, r_bg cos bb, 0, -s r_wg sin bb]

    ``delta = h_p.q_p + h_g.q_g``; ``K_m = k_m h h^T`` with ``h = [h_p, h_g]``.  Contact at the
    operating pitch point, mid-face (``x = 0``).  Signs: module doc (``s = pair.s``).
    """
    n = line_of_action(pair, sigma)
    cp = contact_point(pair)
    h_p = point_mesh_vector(n, cp - pinion_centre(pair))
    h_g = -point_mesh_vector(n, cp - gear_centre(pair))
    return h_p, h_g


def point_mesh_vector(direction: np.ndarray, lever: np.ndarray) -> np.ndarray:
    """6-vector ``[n, lever x n]``: ``n . (u + th x lever)`` = displacement along ``n`` of a point
    at ``lever`` from a node with DOFs ``[u, th]`` (all components in one frame)."""
    n = np.asarray(direction, dtype=float).reshape(3)
    lv = np.asarray(lever, dtype=float).reshape(3)
    out = np.empty(NDOF)
    out[:3] = n
    out[3:] = np.cross(lv, n)
    return out


def pinion_centre(pair: GearPair) -> np.ndarray:
    return np.zeros(3)


def gear_centre(pair: GearPair) -> np.ndarray:
    return np.array([0.0, pair.a_w, 0.0])


def contact_point(pair: GearPair, x: float = 0.0) -> np.ndarray:
    """Operating pitch point ``(x, r_wp, 0)`` in the stationary frame (pinion centre at origin)."""
    return np.array([float(x), pair.r_wp, 0.0])


# --------------------------------------------------------------------------------------------
# contact point and line of action in a body's rotating frame
# --------------------------------------------------------------------------------------------
_WHICH = ("pinion", "gear")


def _which(which: str) -> str:
    _check("which", which, which in _WHICH, "'pinion' or 'gear'")
    return which


def _rot_to_body(vec: np.ndarray, angle) -> np.ndarray:
    """Components in a frame turned by ``angle`` (rad, about +x) of stationary vectors ``vec``.
    ``angle`` may be an array; the result then has shape ``angle.shape + (3,)``."""
    ang = np.asarray(angle, dtype=float)
    c, s = np.cos(ang), np.sin(ang)
    v = np.asarray(vec, dtype=float)
    out = np.empty(ang.shape + (3,))
    out[..., 0] = v[0]
    out[..., 1] = c * v[1] + s * v[2]
    out[..., 2] = -s * v[1] + c * v[2]
    return out


def contact_polar_angle(pair: GearPair, which: str, angle=0.0):
    """Polar angle ``theta`` (``y = r cos theta, z = r sin theta``) of the pitch point in the
    body frame of ``which`` after the body has turned by ``angle`` about +x:
    ``theta = theta_0 - angle`` with ``theta_0 = 0`` (pinion) or ``pi`` (gear).  Wrapped to
    [0, 2 pi).  ``angle`` is signed in the common +x sense (the gear of a pair turns negatively:
    ``angle_g = -angle_p z_p / z_g``)."""
    theta0 = 0.0 if _which(which) == "pinion" else math.pi
    return np.mod(theta0 - np.asarray(angle, dtype=float), 2.0 * math.pi)


def contact_point_in_body(pair: GearPair, which: str, angle=0.0, radius: float | None = None,
                          x: float = 0.0) -> np.ndarray:
    """Position of the mesh (operating pitch) point in the rotating frame of body ``which``
    (origin at that body's centre, frame turned by ``angle`` rad about +x from the stationary one).

    ``radius`` overrides the operating pitch radius (e.g. the rim's outer edge); ``x`` is the axial
    position (0 = mid-face).  At ``angle = 0``: pinion ``(x, r_wp, 0)``, gear ``(x, -r_wg, 0)``.
    Vectorised over ``angle`` (result shape ``angle.shape + (3,)``).  The point turns backwards
    (``theta = theta_0 - angle``) in the body frame.
    """
    which = _which(which)
    r = (pair.r_wp if which == "pinion" else pair.r_wg) if radius is None else float(radius)
    theta = contact_polar_angle(pair, which, angle)
    out = np.empty(np.shape(theta) + (3,))
    out[..., 0] = x
    out[..., 1] = r * np.cos(theta)
    out[..., 2] = r * np.sin(theta)
    return out


def line_of_action_in_body(pair: GearPair, which: str, angle=0.0, sigma: int = 1) -> np.ndarray:
    """Line-of-action unit vector, in the rotating frame of ``which`` turned by ``angle``, oriented
    as that body's part of the mesh vector: ``+n`` for the pinion, ``-n`` for the gear, so that
    ``delta = sum over both bodies of  dir_body . u_body(contact point)``."""
    n = line_of_action(pair, sigma)
    if _which(which) == "gear":
        n = -n
    return _rot_to_body(n, angle)


def mesh_vector_in_body(pair: GearPair, which: str, angle=0.0, sigma: int = 1,
                        node: np.ndarray | None = None, radius: float | None = None,
                        x: float = 0.0) -> np.ndarray:
    """Mesh 6-vector of a node of body ``which`` in its rotating frame turned by ``angle``:
    ``[d, (c - node) x d]`` with ``d`` = :func:`line_of_action_in_body`, ``c`` =
    :func:`contact_point_in_body` and ``node`` the node's body-frame position (default the body
    centre).  At ``angle = 0`` with the centre node this is :func:`mesh_vectors`.  Scalar angle."""
    d = line_of_action_in_body(pair, which, float(angle), sigma)
    c = contact_point_in_body(pair, which, float(angle), radius, x)
    nd = np.zeros(3) if node is None else np.asarray(node, dtype=float)
    return point_mesh_vector(d, c - nd)
