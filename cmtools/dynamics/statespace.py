"""First-order linear models ``x' = A x + B u`` with named states and inputs.

Used by the seed 001 (NREL 5-MW rotating subsystem) and seed 000 (power-split) families, whose
papers state their models in state space. :func:`chain_state_space` builds the usual form of a
chain of rotating bodies: the states are the speeds of the bodies that have inertia and the
twists of the springs, and massless bodies (a "massless gearbox") are eliminated exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cmtools.errors import InputError

__all__ = ["StateSpaceModel", "chain_state_space"]


@dataclass(frozen=True)
class StateSpaceModel:
    """``x' = A x + B u``.

    Attributes
    ----------
    A : ndarray, shape (n, n)
        Units: 1/s (and the ratio of the state units).
    B : ndarray, shape (n, m)
    states, inputs : tuple of str
        Names with units, e.g. ``omega_r [rad/s]``, ``T_a [N m]``.
    name : str
    notes : tuple of str
    """

    A: np.ndarray
    B: np.ndarray
    states: tuple
    inputs: tuple
    name: str = ""
    notes: tuple = ()

    @property
    def order(self) -> int:
        return self.A.shape[0]

    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A``, sorted by magnitude then imaginary part. Units: 1/s."""
        p = np.linalg.eigvals(self.A)
        return p[np.lexsort((p.imag, np.abs(p)))]

    def natural_frequencies_rad_s(self, rtol: float = 1e-9) -> np.ndarray:
        """Distinct ``|p|`` (MATLAB ``damp`` convention), ascending. Units: rad/s."""
        w = np.sort(np.abs(self.poles()))
        out: list = []
        for x in w:
            if not out or abs(x - out[-1]) > rtol * max(x, 1e-300):
                out.append(float(x))
        return np.array(out)

    def damping_ratios(self) -> np.ndarray:
        """``-Re p / |p|`` per pole (NaN for a pole at 0)."""
        p = self.poles()
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(np.abs(p) > 0, -p.real / np.abs(p), np.nan)

    def to_records(self) -> list[dict]:
        """JSON-ready list, one dict per real pole or conjugate pair (upper half plane).

        Keys as :meth:`cmtools.dynamics.ModalResult.to_records` (``frequency_hz`` = ``|p|/2 pi``,
        ``damping_ratio``, ``label``; energy shares None: a state-space model has no
        mass and stiffness split), plus ``pole_re`` and ``pole_im`` (1/s).
        """
        return _pole_records(self)

    def to_frame(self):
        """One row per pole: re, im, natural_frequency_rad_s, frequency_hz, damping_ratio."""
        import pandas as pd

        p = self.poles()
        return pd.DataFrame({"re": p.real, "im": p.imag, "natural_frequency_rad_s": np.abs(p),
                             "frequency_hz": np.abs(p) / (2 * np.pi),
                             "damping_ratio": self.damping_ratios()})


def _pole_records(ss: "StateSpaceModel") -> list[dict]:
    out = []
    poles = ss.poles()
    scale = float(np.abs(poles).max()) if poles.size else 1.0
    for p in poles:
        if p.imag < -1e-12 * max(scale, 1.0):
            continue
        w = abs(p)
        if w <= 1e-12 * max(scale, 1.0):
            p, w = 0j, 0.0
        real = abs(p.imag) <= 1e-12 * max(w, 1.0)
        out.append({
            "mode": len(out) + 1, "frequency_hz": w / (2 * np.pi),
            "damped_frequency_hz": 0.0 if real else p.imag / (2 * np.pi),
            "damping_ratio": None if w == 0 else float(-p.real / w), "rigid": bool(w == 0),
            "pole_re": float(p.real), "pole_im": float(p.imag),
            "label": ("pole at 0 (rigid-body / integrator)" if w == 0 else
                      "real pole" if real else "oscillatory pole pair"),
            "kinetic_energy_percent": None, "strain_energy_percent": None,
        })
    return out


def chain_state_space(inertias, frictions, springs, inputs, *, body_names, state_order=None,
                      name: str = "", notes=()) -> StateSpaceModel:
    """State-space model of rotating bodies joined by spring-damper pairs.

    Parameters
    ----------
    inertias : sequence of float
        Per body (0 = massless, eliminated algebraically). Units: kg m^2.
    frictions : sequence of float
        Viscous friction of each body to ground. Units: N m s/rad.
    springs : sequence of (name, i, j, ci, cj, k, d)
        Twist state ``z = ci th_i - cj th_j`` with stiffness ``k`` and damping ``d`` acting on
        ``z`` (torque on body i: ``-ci (k z + d z')``). Units of k, d: N m/rad, N m s/rad per
        unit of ``z``.
    inputs : sequence of (name, body, gain)
        Torque input acting on ``body`` with sign/scale ``gain``.
    body_names : sequence of str
    state_order : sequence of str, optional
        Names ``omega_<body>`` and spring names in the order wanted; default chain order.

    Returns
    -------
    StateSpaceModel
    """
    J = np.asarray(inertias, float)
    n = J.size
    if np.any(J < 0) or not np.any(J > 0):
        raise InputError("inertias: must be non-negative with at least one positive, got "
                         f"{J.tolist()}")
    S = np.zeros((len(springs), n))
    kz = np.zeros(len(springs))
    dz = np.zeros(len(springs))
    for r, (_, i, j, ci, cj, k, d) in enumerate(springs):
        S[r, i] += ci
        S[r, j] -= cj
        kz[r], dz[r] = k, d
    C = np.diag(np.asarray(frictions, float)) + S.T @ np.diag(dz) @ S
    G = S.T @ np.diag(kz)
    Bu = np.zeros((n, len(inputs)))
    for c, (_, body, gain) in enumerate(inputs):
        Bu[body, c] = gain
    m, z = np.flatnonzero(J > 0), np.flatnonzero(J == 0)
    # omega_0 = E_m omega_m + E_z z + E_u u  (massless bodies)
    if z.size:
        C00inv = np.linalg.inv(C[np.ix_(z, z)])
        Em, Ez, Eu = -C00inv @ C[np.ix_(z, m)], -C00inv @ G[z], C00inv @ Bu[z]
    else:
        Em, Ez, Eu = np.zeros((0, m.size)), np.zeros((0, len(springs))), np.zeros((0, len(inputs)))
    Jm = np.diag(1.0 / J[m])
    A_ww = -Jm @ (C[np.ix_(m, m)] + C[np.ix_(m, z)] @ Em)
    A_wz = -Jm @ (G[m] + C[np.ix_(m, z)] @ Ez)
    B_w = Jm @ (Bu[m] - C[np.ix_(m, z)] @ Eu)
    A_zw = S[:, m] + S[:, z] @ Em
    A_zz = S[:, z] @ Ez
    B_z = S[:, z] @ Eu
    A = np.block([[A_ww, A_wz], [A_zw, A_zz]])
    B = np.vstack([B_w, B_z])
    names = [f"omega_{body_names[i]}" for i in m] + [s[0] for s in springs]
    if state_order is None:
        order = []
        for i in range(n):
            if J[i] > 0:
                order.append(f"omega_{body_names[i]}")
            order += [s[0] for s in springs if s[1] == i]
    else:
        order = list(state_order)
    if sorted(order) != sorted(names):
        raise InputError(f"state_order: must list {names}, got {order}")
    idx = [names.index(s) for s in order]
    return StateSpaceModel(A=A[np.ix_(idx, idx)], B=B[idx], states=tuple(order),
                           inputs=tuple(i[0] for i in inputs), name=name, notes=tuple(notes))
