"""Frames, DOF order and the global index map: stated once, used everywhere.

Frame (the paper's, physics-notes): x along the shaft axis, y and z transverse.  Each body
(shaft, web, rim of one gear) is described in its own frame that rotates with the shaft at
Omega about +x.  A point of a gear body at polar radius r and angle theta in the y-z plane sits at
``y = r cos(theta)``, ``z = r sin(theta)``.  In a pair, y points along the line of centres from
pinion to gear and z is tangential at the pitch point (stationary frame at t = 0).

Every node carries six DOFs in Cartesian components of its body's frame, in this order:
``[u_x, u_y, u_z, th_x, th_y, th_z]`` (m, m, m, rad, rad, rad); ``th_x`` is torsion about the
shaft axis.  The global vector stacks nodes in the order they were added to a :class:`DofMap`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

DOF_NAMES: tuple[str, ...] = ("u_x", "u_y", "u_z", "th_x", "th_y", "th_z")
NDOF: int = len(DOF_NAMES)
UX, UY, UZ, TX, TY, TZ = range(NDOF)
TRANSLATIONS = (UX, UY, UZ)
ROTATIONS = (TX, TY, TZ)


def dof_index(name: str) -> int:
    """Index of a DOF name within a node (``'u_y'`` -> 1)."""
    try:
        return DOF_NAMES.index(name)
    except ValueError:
        raise KeyError(f"unknown DOF {name!r}; allowed: {', '.join(DOF_NAMES)}") from None


@dataclass
class DofMap:
    """Named nodes -> global DOF indices (6 per node, in :data:`DOF_NAMES` order).

    ``groups`` maps a component name (e.g. ``'pinion.shaft'``) to its node indices; ``coords``
    holds each node's position (x, y, z) in its body's frame, ``body`` the body it belongs to.
    """

    coords: list[tuple[float, float, float]] = field(default_factory=list)
    body: list[str] = field(default_factory=list)
    groups: dict[str, list[int]] = field(default_factory=dict)

    def add_nodes(self, group: str, body: str, xyz: np.ndarray) -> np.ndarray:
        """Append nodes (rows of ``xyz``) under ``group``; return their node indices."""
        xyz = np.atleast_2d(np.asarray(xyz, dtype=float))
        start = len(self.coords)
        idx = np.arange(start, start + len(xyz))
        self.coords.extend(map(tuple, xyz))
        self.body.extend([body] * len(xyz))
        self.groups.setdefault(group, []).extend(idx.tolist())
        return idx

    @property
    def n_nodes(self) -> int:
        return len(self.coords)

    @property
    def n_dofs(self) -> int:
        return NDOF * self.n_nodes

    def dofs(self, nodes, which=range(NDOF)) -> np.ndarray:
        """Global indices of DOFs ``which`` (ints) of ``nodes``, node-major."""
        nodes = np.atleast_1d(np.asarray(nodes, dtype=int))
        which = np.asarray(list(which), dtype=int)
        return (NDOF * nodes[:, None] + which[None, :]).ravel()

    def dof(self, node: int, name: str) -> int:
        return NDOF * int(node) + dof_index(name)

    def nodes(self, group: str) -> np.ndarray:
        return np.asarray(self.groups[group], dtype=int)

    def xyz(self) -> np.ndarray:
        return np.asarray(self.coords, dtype=float).reshape(-1, 3)

    def to_dict(self) -> dict:
        return {"dof_names": list(DOF_NAMES), "coords": self.xyz().tolist(),
                "body": list(self.body), "groups": {k: list(v) for k, v in self.groups.items()}}
