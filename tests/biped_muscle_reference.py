"""A pure-NumPy reference of the Biped's muscle pair as the paper's released code built it
(REFERENCE.md §1 and §7), independent of myomorph's morphologies, for tests.

Per controlled joint, two antagonists with fibre length linear in the joint angle; the released
code adds eps to the numerator as well as the denominator of the moment arm:

    m_1 = (l_max - l_min + eps) / (phi_max - phi_min + eps),   l_ref_1 = l_min - m_1 phi_min
    m_2 = (l_max - l_min + eps) / (phi_min - phi_max + eps),   l_ref_2 = l_min - m_2 phi_max
    F_i = F_max (FL(l_i) FV(m_i dphi / vmax) a_i + FP(l_i)),   tau = -(m_1 F_1 + m_2 F_2)

with phi = +-1.57, l 0.75..1.05, eps 0.001, F_max 5000 N, vmax 1.0 and MuJoCo's engine curves
(lmin 0.5, lmax 1.6, fpmax 1.3, fvmax 1.2).
"""

from __future__ import annotations

import numpy as np

PHI_MIN, PHI_MAX = -1.57, 1.57
L_MIN, L_MAX = 0.75, 1.05
EPS = 0.001
F_MAX = 5000.0
VMAX = 1.0
LMIN, LMAX, FPMAX, FVMAX = 0.5, 1.6, 1.3, 1.2


def geometry(phi_min=PHI_MIN, phi_max=PHI_MAX, l_min=L_MIN, l_max=L_MAX, eps=EPS, eps_numerator=True):
    """Moment arms (m_1, m_2) and reference lengths (l_ref_1, l_ref_2) of one joint's pair."""
    num = l_max - l_min + (eps if eps_numerator else 0.0)
    m1 = num / (phi_max - phi_min + eps)
    m2 = num / (phi_min - phi_max + eps)
    return np.array([m1, m2]), np.array([l_min - m1 * phi_min, l_min - m2 * phi_max])


def _half_parabolas(x, lo, mid, hi):
    """1 at mid, 0 outside (lo, hi), two half-parabolas on each side (MuJoCo's FL shape)."""
    a, b = 0.5 * (lo + mid), 0.5 * (mid + hi)
    out = np.zeros_like(x)
    for i, v in np.ndenumerate(x):
        if lo < v <= a:
            out[i] = 0.5 * ((v - lo) / (a - lo)) ** 2
        elif a < v <= mid:
            out[i] = 1 - 0.5 * ((mid - v) / (mid - a)) ** 2
        elif mid < v <= b:
            out[i] = 1 - 0.5 * ((v - mid) / (b - mid)) ** 2
        elif b < v < hi:
            out[i] = 0.5 * ((hi - v) / (hi - b)) ** 2
    return out


def fl(L):
    return _half_parabolas(np.asarray(L, float), LMIN, 1.0, LMAX)


def fv(V):
    V = np.asarray(V, float)
    y = FVMAX - 1.0
    return np.where(V <= -1, 0.0, np.where(V <= 0, (V + 1) ** 2, np.where(V <= y, FVMAX - (y - V) ** 2 / y, FVMAX)))


def fp(L):
    L = np.asarray(L, float)
    b = 0.5 * (1 + LMAX)
    return np.where(
        L <= 1, 0.0, np.where(L <= b, FPMAX * 0.5 * ((L - 1) / (b - 1)) ** 2, FPMAX * (0.5 + (L - b) / (b - 1)))
    )


def pair(q, dq, act, f_max=F_MAX, vmax=VMAX, **geometry_kwargs):
    """Lengths, velocities, forces (N, pulling > 0) and the joint torque (N m) of one joint's pair.

    Args:
        q, dq: joint angle (rad) and velocity (rad/s), scalars.
        act: the two activations (muscle 1 pulls toward negative angles).
    """
    m, lref = geometry(**geometry_kwargs)
    length = m * q + lref
    velocity = m * dq
    force = f_max * (fl(length) * fv(velocity / vmax) * np.asarray(act, float) + fp(length))
    return {"length": length, "velocity": velocity, "force": force, "torque": float(-(m * force).sum())}
