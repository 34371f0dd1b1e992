"""Spatial inertias of the links: rigid body plus strip-theory added mass (MODEL.md §6).

Each link j gets one constant, symmetric 6x6 *spatial inertia* ``S_j`` in its own link frame, about the frame
origin, ordered ``[linear; angular]``: the kinetic energy of link j and of the water it drags along is
``T_j = 1/2 xi^T S_j xi`` with ``xi = [v_o; w]`` (link frame). Summed over the legs' links this is
``T = 1/2 qd^T M(q) qd`` with ``M = M_RB + M_A``; the Coriolis terms follow from it (see :mod:`.dynamics`).

Symbols (link frame):

============  ======================================================================================
``m, c, I_c``  mass [kg], centre of mass [m], inertia about the centre of mass [kg m^2]
``mu_m, mu_n`` added mass per unit length [kg/m] for motion along the major axis m / minor axis n
``J_a``        added moment of inertia per unit length about the segment axis [kg m]
``M_x``        ``mu_m m m^T + mu_n n n^T``, the section's added-mass tensor in its normal plane
============  ======================================================================================

Added mass per unit length (Newman, *Marine Hydrodynamics*, §4.13; MODEL.md §6): circle of diameter d:
``C_a rho pi d^2 / 4`` both ways; ellipse with semi-axes ``a >= b``: ``C_a rho pi a^2`` across the major axis
(motion along n), ``C_a rho pi b^2`` along it; thin ellipse turning about its axis: ``C_a rho pi (a^2-b^2)^2/8``.

Rigid bodies without explicit data are derived from the segments and ``material_density_kg_m3``: each
segment a solid elliptic cylinder (volume ``pi/4 d_m d_n L``), for ``shape: flat`` as for ``ellipse`` (one
section shape, the ellipse, for volume, mass, buoyancy and added mass; see
:class:`crabster_plan.model.robot.Section`). Buoyancy volumes and centres come from the same solids unless
the link gives ``volume_m3`` / ``cob_m``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from crabster_plan.model.robot import Joint, Segment


def skew(r) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def rigid_spatial_inertia(m: float, c, I_c) -> np.ndarray:
    """``[[m 1, -m [c]x], [m [c]x, I_c - m [c]x [c]x]]``: momentum ``p = m (v + w x c)``, ``L_o = I_o w + m c x v``."""
    c = np.asarray(c, float)
    C = skew(c)
    S = np.zeros((6, 6))
    S[:3, :3] = m * np.eye(3)
    S[:3, 3:] = -m * C
    S[3:, :3] = m * C
    S[3:, 3:] = np.asarray(I_c, float) - m * C @ C
    return S


def segment_solid(seg: Segment) -> tuple[float, np.ndarray, np.ndarray]:
    """Volume [m^3], centroid [m] and inertia per unit density about the centroid [m^5] of the segment as a
    solid elliptic cylinder (semi-axes ``d_m/2``, ``d_n/2``; ``flat`` sections too, not a rectangle), in the
    link frame."""
    sec = seg.section
    a, b, L = sec.major / 2, sec.minor / 2, seg.length
    V = math.pi * a * b * L
    e = seg.axis
    mvec = np.asarray(sec.major_axis)
    nvec = np.cross(e, mvec)
    # principal moments of a solid elliptic cylinder per unit density (axis e, transverse m and n)
    I_e = V * (a * a + b * b) / 4
    I_m = V * (b * b / 4 + L * L / 12)  # about the major-axis direction: extent b across, L along
    I_n = V * (a * a / 4 + L * L / 12)
    I = I_e * np.outer(e, e) + I_m * np.outer(mvec, mvec) + I_n * np.outer(nvec, nvec)
    centroid = (np.asarray(seg.start) + np.asarray(seg.end)) / 2
    return V, centroid, I


def section_added_mass(seg: Segment, rho: float) -> tuple[float, float, float]:
    """``(mu_m, mu_n, J_a)``: added mass per unit length [kg/m] along the major and minor axes and added
    moment of inertia per unit length about the segment axis [kg m] (MODEL.md §6). Non-circular sections
    (``ellipse`` and ``flat``) are the ellipse of :func:`segment_solid`."""
    sec = seg.section
    Ca = sec.added_mass_coefficient
    if sec.circular:
        mu = Ca * rho * math.pi * sec.major**2 / 4
        return mu, mu, 0.0
    a, b = sec.major / 2, sec.minor / 2
    return Ca * rho * math.pi * b * b, Ca * rho * math.pi * a * a, Ca * rho * math.pi * (a * a - b * b) ** 2 / 8


def added_spatial_inertia(seg: Segment, rho: float) -> np.ndarray:
    """Strip-theory added mass of one segment as a 6x6 spatial inertia about the link origin.

    ``S_A = int [[M_x, -M_x [r]x], [[r]x M_x, -[r]x M_x [r]x]] dx + [[0, 0], [0, J_a L e e^T]]`` with
    ``r = start + x e``; the integrand is quadratic in x, so two Gauss points integrate it exactly.
    """
    mu_m, mu_n, J_a = section_added_mass(seg, rho)
    e = seg.axis
    mvec = np.asarray(seg.section.major_axis)
    nvec = np.cross(e, mvec)
    Mx = mu_m * np.outer(mvec, mvec) + mu_n * np.outer(nvec, nvec)
    L = seg.length
    S = np.zeros((6, 6))
    for t in (0.5 - 0.5 / math.sqrt(3), 0.5 + 0.5 / math.sqrt(3)):
        r = np.asarray(seg.start) + t * L * e
        R = skew(r)
        w = L / 2
        S[:3, :3] += w * Mx
        S[:3, 3:] += -w * Mx @ R
        S[3:, :3] += w * R @ Mx
        S[3:, 3:] += -w * R @ Mx @ R
    S[3:, 3:] += J_a * L * np.outer(e, e)
    return S


@dataclass(frozen=True)
class LinkInertia:
    """Everything inertial and hydrostatic about one link, link frame."""

    mass: float  # [kg]
    com: np.ndarray  # [m]
    inertia_com: np.ndarray  # [kg m^2] about the centre of mass
    volume: float  # displaced volume [m^3]
    cob: np.ndarray  # centre of buoyancy [m]
    S_rigid: np.ndarray  # 6x6
    S_added: np.ndarray  # 6x6

    @property
    def S(self) -> np.ndarray:
        return self.S_rigid + self.S_added


def link_inertia(joint: Joint, rho: float, include_added_mass: bool = True) -> LinkInertia:
    """Rigid-body data (given, or from the segments and a material density), buoyancy and added mass."""
    solids = [segment_solid(s) for s in joint.segments]
    V_geo = sum(v for v, _, _ in solids)
    cob_geo = sum(v * c for v, c, _ in solids) / V_geo if V_geo > 0 else np.zeros(3)
    data = joint.inertia
    if data is not None and data.mass > 0:
        m, c, I = data.mass, np.asarray(data.com), np.asarray(data.inertia)
    elif joint.material_density is not None and V_geo > 0:
        rho_m = joint.material_density
        m = rho_m * V_geo
        c = cob_geo
        # parallel-axis sum of the solids about the link's centre of mass
        I = sum(rho_m * (Ii + v * ((ci - c) @ (ci - c) * np.eye(3) - np.outer(ci - c, ci - c)))
                for v, ci, Ii in solids)
    else:
        m, c, I = 0.0, np.zeros(3), np.zeros((3, 3))
    V = data.volume if data is not None and data.volume is not None else V_geo
    cob = np.asarray(data.cob) if data is not None and data.cob is not None else cob_geo
    S_A = sum((added_spatial_inertia(s, rho) for s in joint.segments), np.zeros((6, 6))) \
        if include_added_mass else np.zeros((6, 6))
    return LinkInertia(m, np.asarray(c, float), np.asarray(I, float), float(V), np.asarray(cob, float),
                       rigid_spatial_inertia(m, c, I), S_A)
