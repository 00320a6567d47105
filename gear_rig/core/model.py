"""Assembly of a gear body on its shaft into sparse matrices (frame and DOFs: dofs.py).

The equations in the body's rotating frame (speed Omega about +x) are

    M q'' + (2 Omega Mc + C_d) q' + (K + Omega^2 (Mt - Ms)) q = f

with M, K the structural matrices, Mc = int rho N^T S N (S u = e_x x u) the Coriolis matrix,
Ms the spin-softening and Mt the centrifugal tilt-stiffening matrix, C_d = alpha M + beta K
(Rayleigh).  Constraints (clamped/simply supported ends, rigid joints) are eliminated exactly,
q = T q_r.  Models: ``elastic`` (shaft-web-rim), ``dem`` (elastic with web and rim at
E = 2.1e18 Pa), ``rgm`` (the gear body rigid: the rigid-body projection of the elastic
body's matrices on the shaft node carrying it, :mod:`gear_rig.core.rgm`).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .config import Config, Material, with_materials
from .constraints import Constraints
from .dofs import NDOF, TX, TY, TZ, UX, UY, UZ, DofMap
from .elements.shaft import assemble_shaft
from .errors import ModelError

MODELS = ("elastic", "dem", "rgm")
DEM_MODULUS = 2.1e18  # Pa, the paper's "degenerated elastic model" (§3.1.2)
BEARING_DOFS = {"k_ux": UX, "k_uy": UY, "k_uz": UZ, "k_thy": TY, "k_thz": TZ}
MATRICES = ("M", "K", "Mc", "Ms", "Mt")


@dataclass
class Model:
    """Assembled full-size matrices of one model, its DOF map and the constraint map T."""

    kind: str
    config: Config
    dofmap: DofMap
    mats: dict                      # name -> full-size sparse csr (MATRICES)
    T: sp.csr_matrix
    shaft_nodes: np.ndarray
    gear_node: int
    info: dict = field(default_factory=dict)

    @property
    def n_full(self) -> int:
        return self.dofmap.n_dofs

    @property
    def n_free(self) -> int:
        return self.T.shape[1]

    def reduced(self, speed: float = 0.0):
        """Reduced (M, C, K) at ``speed`` (rad/s): C = 2 Omega Mc + C_d (skew + symmetric)."""
        T = self.T
        red = {k: (T.T @ v @ T).tocsc() for k, v in self.mats.items()}
        d = self.config.damping
        C = 2.0 * speed * red["Mc"] + d.alpha * red["M"] + d.beta * red["K"]
        K = red["K"] + speed**2 * (red["Mt"] - red["Ms"])
        return red["M"], C.tocsc(), K.tocsc()


def shaft_node_positions(lengths, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Node x positions with a node on every segment joint, and each element's segment.

    The ``nodes - 1`` elements are shared out in proportion to segment length (largest
    remainder, at least one per segment); each segment is divided evenly.
    """
    lengths = np.asarray(lengths, dtype=float)
    n_el = nodes - 1
    share = n_el * lengths / lengths.sum()
    counts = np.maximum(np.floor(share).astype(int), 1)
    while counts.sum() < n_el:
        counts[np.argmax(share - counts)] += 1
    while counts.sum() > n_el:
        counts[np.argmax(np.where(counts > 1, counts - share, -np.inf))] -= 1
    x = [0.0]
    seg = []
    for i, (L, c) in enumerate(zip(lengths, counts)):
        x.extend(x[-1] + L * np.arange(1, c + 1) / c)
        seg.extend([i] * c)
    return np.asarray(x), np.asarray(seg)


class _Assembler:
    """Accumulates node-block matrices into full-size COO triplets."""

    def __init__(self):
        self.parts = {k: [] for k in MATRICES}

    def add(self, name: str, dofs: np.ndarray, mat) -> None:
        if sp.issparse(mat):
            c = mat.tocoo()
            self.parts[name].append((dofs[c.row], dofs[c.col], c.data))
        else:
            mat = np.asarray(mat)
            r, cc = np.nonzero(mat)
            self.parts[name].append((dofs[r], dofs[cc], mat[r, cc]))

    def build(self, n: int) -> dict:
        out = {}
        for k, parts in self.parts.items():
            if parts:
                r, c, v = (np.concatenate(x) for x in zip(*parts))
            else:
                r = c = np.zeros(0, dtype=int)
                v = np.zeros(0)
            out[k] = sp.csr_matrix((v, (r, c)), shape=(n, n))
        return out


def build(cfg: Config, kind: str = "elastic") -> Model:
    """Assemble the model ``kind`` (one of :data:`MODELS`) of the configuration."""
    if kind not in MODELS:
        raise ModelError(f"--model: {kind!r} is not allowed; allowed: {', '.join(MODELS)}")
    cfg_used = degenerate(cfg) if kind == "dem" else cfg
    if cfg.component != "rotor":
        return _component(cfg_used, kind)
    body = cfg_used.pinion
    dm = DofMap()
    asm = _Assembler()
    sh = body.shaft
    x, seg = shaft_node_positions(sh.lengths, sh.nodes)
    shaft_nodes = dm.add_nodes("pinion.shaft", "pinion",
                               np.column_stack([x, np.zeros_like(x), np.zeros_like(x)]))
    mat = cfg_used.materials[sh.material]
    radii = np.asarray(sh.radii)[seg]
    shaft = assemble_shaft(x, radii, mat.E, mat.nu, mat.rho)
    sdofs = dm.dofs(shaft_nodes)
    for name in MATRICES:
        asm.add(name, sdofs, getattr(shaft, name))
    joints = np.concatenate([[0], np.cumsum(np.bincount(seg))])
    gear_node = int(shaft_nodes[joints[sh.gear_after_segment]])
    cons_builders = []
    from .body import add_flexible_body, build_parts, rigid_projection
    if kind == "rgm":
        gd = dm.dofs([gear_node])
        rb = rigid_projection(build_parts(cfg_used, x[gear_node]), dm.xyz()[gear_node])
        for name, m in rb.items():
            asm.add(name, gd, m)
        info = {"body": {"dofs": gd, "M": rb["M"], "rigid": np.eye(NDOF), "theta": None,
                         "projection": rb}}
    else:
        info, cons_builders = add_flexible_body(cfg_used, dm, asm, gear_node,
                                                joint=cfg_used.numerics.joint)
    info["shaft_M"] = shaft.M
    mats = asm.build(dm.n_dofs)
    cons = Constraints(dm.n_dofs)
    mats["K"] = mats["K"] + _supports(body.supports, shaft_nodes, dm, cons)
    for builder in cons_builders:
        builder(cons, mats)
    T, _ = cons.transformation()
    return Model(kind, cfg_used, dm, mats, T, shaft_nodes, gear_node, info)


def _component(cfg: Config, kind: str) -> Model:
    """The web alone (clamped at its bore) or the rim alone (free): element checks."""
    from .body import build_parts
    if kind == "rgm":
        raise ModelError(f"--model rgm: component {cfg.component!r} has no rigid model; "
                         f"allowed: --model elastic or dem")
    parts = build_parts(cfg, 0.0)
    dm = DofMap()
    asm = _Assembler()
    if cfg.component == "web":
        comp, xyz, theta = parts.web, parts.web.coords, parts.web.theta
    else:
        comp, xyz, theta = parts.ring, parts.ring.xyz, parts.ring.theta
    nodes = dm.add_nodes(f"pinion.{cfg.component}", "pinion", xyz)
    d = dm.dofs(nodes)
    for name in ("M", "K", "Mc", "Ms"):
        asm.add(name, d, getattr(comp, name))
    mats = asm.build(dm.n_dofs)
    cons = Constraints(dm.n_dofs)
    if cfg.component == "web":
        cons.fix(dm.dofs(nodes[parts.web.inner_nodes]))
        outer = np.asarray(parts.web.outer_nodes)
    else:
        outer = np.arange(len(nodes))
    T, _ = cons.transformation()
    info = {"parts": parts, "shaft_M": sp.csr_matrix((0, 0)),
            "body": {"nodes": nodes, "dofs": d, "M": mats["M"][d][:, d],
                     "rigid": rigid_link(np.zeros(3), xyz), "theta": theta, "outer": outer}}
    return Model(kind, cfg, dm, mats, T, np.zeros(0, dtype=int), -1, info)


def degenerate(cfg: Config, modulus: float = DEM_MODULUS) -> Config:
    """The configuration with web and rim made of near-rigid copies of their materials
    (Young's modulus ``modulus``; density and Poisson's ratio kept): the paper's DEM."""
    body = cfg.pinion
    mats = {}
    for part in (body.web, body.rim):
        m = cfg.materials[part.material]
        mats[f"{part.material}@dem"] = Material(modulus, m.rho, m.nu)
    cfg = with_materials(cfg, **mats)
    body = dataclasses.replace(
        body, web=dataclasses.replace(body.web, material=f"{body.web.material}@dem"),
        rim=dataclasses.replace(body.rim, material=f"{body.rim.material}@dem"))
    return dataclasses.replace(cfg, pinion=body)


def _supports(supports, shaft_nodes, dm: DofMap, cons: Constraints) -> sp.csr_matrix:
    """Fix clamped/simply-supported DOFs in ``cons``; return the bearing spring matrix."""
    n = dm.n_dofs
    rows, vals = [], []
    for s in supports:
        node = shaft_nodes[0 if s.at == "start" else -1 if s.at == "end" else s.at]
        if s.type == "clamped":
            cons.fix(dm.dofs([node]))
        elif s.type == "simply_supported":
            cons.fix(dm.dofs([node], (UX, UY, UZ)))
        else:
            for key, d in BEARING_DOFS.items():
                k = getattr(s, key)
                if k > 0.0:
                    rows.append(NDOF * int(node) + d)
                    vals.append(k)
    return sp.csr_matrix((vals, (rows, rows)), shape=(n, n))


def rigid_link(master_xyz, slave_xyz) -> np.ndarray:
    """(6 n_s x 6) map from a master node's DOFs to slaves rigidly attached to it:
    ``u_s = u_m + th_m x (p_s - p_m)``, ``th_s = th_m``."""
    d = np.atleast_2d(slave_xyz) - np.asarray(master_xyz)[None, :]
    R = np.zeros((len(d), NDOF, NDOF))
    R[:, range(NDOF), range(NDOF)] = 1.0
    # th x d = (ty dz - tz dy, tz dx - tx dz, tx dy - ty dx)
    R[:, UX, TY], R[:, UX, TZ] = d[:, 2], -d[:, 1]
    R[:, UY, TZ], R[:, UY, TX] = d[:, 0], -d[:, 2]
    R[:, UZ, TX], R[:, UZ, TY] = d[:, 1], -d[:, 0]
    return R.reshape(-1, NDOF)
