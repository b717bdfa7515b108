"""Modal analysis of a :class:`~cmtools.dynamics.model.LinearModel`.

Undamped modes from the generalised symmetric eigenproblem ``K phi = w^2 M phi``
(``scipy.linalg.eigh``, mass-normalised shapes ``phi^T M phi = 1``); damped eigenvalues from
the first-order state matrix, each matched to the undamped mode it belongs to by the MAC of
its displacement part. Rigid-body modes (``w`` below ``rigid_tol_hz``) are reported as such:
frequency 0 and damping ratio NaN, never a damping ratio of +-1.

Energy shares per mode (seed 002 eq. 9): kinetic energy of component ``c`` is
``T_c = w^2/2 sum_{inertias of c} m |P^T phi|^2`` over ``T = w^2/2 phi^T M phi``; strain
energy of spring ``s`` is ``U_s = 1/2 k_s |P_s^T phi|^2`` over ``U = 1/2 phi^T K phi``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from cmtools.errors import InputError

__all__ = ["ModalResult", "modes"]


@dataclass(frozen=True)
class ModalResult:
    """Natural frequencies, damping, shapes and energy shares of a linear model.

    Attributes
    ----------
    frequency_hz : ndarray, shape (n,)
        Undamped natural frequencies (0 for rigid-body modes), ascending. Units: Hz.
    shapes : ndarray, shape (n_dof, n)
        Mass-normalised undamped mode shapes (columns), ``shapes.T @ M @ shapes = I``.
        Sign convention: the largest-magnitude entry is positive.
    damped_frequency_hz : ndarray, shape (n,)
        ``Im(s) / 2 pi`` of the matched damped eigenvalue (0 if overdamped). Units: Hz.
    damping_ratio : ndarray, shape (n,)
        ``-Re(s) / |s|`` (NaN for rigid-body modes); for an overdamped mode (two real
        eigenvalues s1, s2) ``-(s1 + s2) / (2 sqrt(s1 s2))`` (> 1).
    eigenvalues : ndarray of complex, shape (n,)
        Matched damped eigenvalues ``s`` (upper half plane). Units: 1/s.
    rigid : ndarray of bool, shape (n,)
    kinetic_energy_share : ndarray, shape (n, n_components)
        Fraction (0..1) of the modal kinetic energy in each component (rows sum to 1).
    strain_energy_share : ndarray, shape (n, n_springs)
        Fraction of the modal strain energy in each spring (NaN rows for rigid modes).
    components, springs, dofs : tuple of str
    spring_kinds : tuple of str
    labels : tuple of str
        Readable description per mode.
    model_name : str
    kinematic_factors : ndarray, shape (n_dof,)
        Rotation of each DOF in the rigid-body mode per unit rotation of the first DOF (the
        speed ratios, signed; 1 for translations or when there is no single rigid mode).
        ``shapes / kinematic_factors[:, None]`` refers every rotation to the first shaft.
    """

    frequency_hz: np.ndarray
    shapes: np.ndarray
    damped_frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    eigenvalues: np.ndarray
    rigid: np.ndarray
    kinetic_energy_share: np.ndarray
    strain_energy_share: np.ndarray
    components: tuple
    springs: tuple
    spring_kinds: tuple
    dofs: tuple
    labels: tuple
    model_name: str = ""
    kinematic_factors: np.ndarray | None = None

    @property
    def referred_shapes(self) -> np.ndarray:
        """Shapes with every rotation referred to the first DOF's shaft (see kinematic_factors)."""
        if self.kinematic_factors is None:
            return self.shapes
        return self.shapes / self.kinematic_factors[:, None]

    @property
    def n_modes(self) -> int:
        return len(self.frequency_hz)

    @property
    def omega_rad_s(self) -> np.ndarray:
        """Undamped natural angular frequencies. Units: rad/s."""
        return 2 * np.pi * self.frequency_hz

    @property
    def elastic(self) -> np.ndarray:
        """Indices of the elastic (non-rigid) modes."""
        return np.flatnonzero(~self.rigid)

    def kinetic_share(self, mode: int, component: str) -> float:
        """Kinetic-energy fraction of ``component`` in ``mode`` (0..1)."""
        if component not in self.components:
            raise InputError(f"component: unknown {component!r}; components are "
                             f"{', '.join(self.components)}")
        return float(self.kinetic_energy_share[mode, self.components.index(component)])

    def strain_share(self, mode: int, spring: str) -> float:
        """Strain-energy fraction of ``spring`` in ``mode`` (0..1, NaN for rigid modes)."""
        if spring not in self.springs:
            raise InputError(f"spring: unknown {spring!r}; springs are {', '.join(self.springs)}")
        return float(self.strain_energy_share[mode, self.springs.index(spring)])

    def to_frame(self):
        """One row per mode: frequencies, damping, rigid flag, label, top component/spring."""
        import pandas as pd

        rows = []
        for i in range(self.n_modes):
            ke = self.kinetic_energy_share[i]
            se = self.strain_energy_share[i]
            jc = int(np.argmax(ke))
            js = int(np.nanargmax(se)) if np.any(np.isfinite(se)) and se.size else None
            rows.append({
                "mode": i + 1, "frequency_hz": self.frequency_hz[i],
                "damped_frequency_hz": self.damped_frequency_hz[i],
                "damping_ratio": self.damping_ratio[i], "rigid": bool(self.rigid[i]),
                "top_component": self.components[jc], "top_kinetic_share": ke[jc],
                "top_spring": self.springs[js] if js is not None else None,
                "top_strain_share": se[js] if js is not None else np.nan,
                "label": self.labels[i],
            })
        return pd.DataFrame(rows)

    def energy_frame(self):
        """Long table: mode, energy (kinetic|strain), part, share (0..1)."""
        import pandas as pd

        rows = []
        for i in range(self.n_modes):
            for j, c in enumerate(self.components):
                rows.append((i + 1, "kinetic", c, self.kinetic_energy_share[i, j]))
            for j, s in enumerate(self.springs):
                rows.append((i + 1, "strain", s, self.strain_energy_share[i, j]))
        return pd.DataFrame(rows, columns=["mode", "energy", "part", "share"])

    def to_records(self) -> list[dict]:
        """JSON-ready list: one dict per mode with frequencies, damping, label, energy shares (%)."""
        out = []
        for i in range(self.n_modes):
            def clean(x):
                return None if not np.isfinite(x) else float(x)
            out.append({
                "mode": i + 1,
                "frequency_hz": float(self.frequency_hz[i]),
                "damped_frequency_hz": clean(self.damped_frequency_hz[i]),
                "damping_ratio": clean(self.damping_ratio[i]),
                "rigid": bool(self.rigid[i]),
                "label": self.labels[i],
                "kinetic_energy_percent": {c: round(100 * float(v), 4) for c, v in
                                           zip(self.components, self.kinetic_energy_share[i])},
                "strain_energy_percent": {s: (None if not np.isfinite(v) else round(100 * float(v), 4))
                                          for s, v in zip(self.springs, self.strain_energy_share[i])},
            })
        return out

    def plot(self, ax=None, *, modes=None):
        """Mode shapes and energy bar charts (seed 002 Fig. 10 style).

        Parameters
        ----------
        ax : matplotlib Axes or array of Axes, optional
            With ``len(modes)`` rows x 2 columns of axes; created when None.
        modes : sequence of int, optional
            0-based mode indices (default: the first four elastic modes).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from cmtools.dynamics._modal_plot import plot_modes

        return plot_modes(self, ax=ax, modes=modes)


def _normalise_sign(phi: np.ndarray) -> np.ndarray:
    idx = np.argmax(np.abs(phi), axis=0)
    s = np.sign(phi[idx, np.arange(phi.shape[1])])
    s[s == 0] = 1
    return phi * s


def _component_signature(model, phi):
    """Per component, its kinetic energy and the signed main coordinate in the mode."""
    comps = model.components
    ke = np.zeros(len(comps))
    sign = np.zeros(len(comps))
    rot = np.zeros(len(comps))
    for a in model.inertias:
        x = a.pattern.T @ phi
        j = comps.index(a.component)
        e = a.value * float(x @ x)
        ke[j] += e
        if a.kind == "rotation":
            rot[j] += e
            if abs(x[0]) * np.sqrt(a.value) > abs(sign[j]):
                sign[j] = x[0] * np.sqrt(a.value)
    return ke, sign, rot


def _kinematic_factors(model, phi, rigid) -> np.ndarray:
    """Rigid-body rotation of each DOF per unit of the first DOF (1 where there is none).

    Dividing a shape by these factors refers every rotation to the first body's shaft, so
    that bodies turning together in the rigid-body mode have the same sign.
    """
    g = np.ones(model.n_dof)
    r = np.flatnonzero(rigid)
    if r.size == 1:
        x = phi[:, r[0]]
        rot = np.array([k == "rotation" for k in model.dof_kinds])
        ref = np.flatnonzero(rot & (np.abs(x) > 1e-9 * np.abs(x).max()))
        if ref.size:
            x = x / x[ref[0]]
            ok = rot & (np.abs(x) > 1e-9)
            g[ok] = x[ok]
    return g


def _pct(x: float) -> str:
    v = 100 * x
    return f"{v:.0f}" if v >= 99.95 or v < 0.05 else f"{v:.1f}"


def _label(model, phi, ke_share, se_share, rigid, rot_share) -> str:
    comps = model.components
    order = np.argsort(-ke_share)
    top = comps[order[0]]
    if rigid:
        return f"rigid-body rotation, {_pct(ke_share[order[0]])} % of kinetic energy in the {top}"
    _, sgn, _ = _component_signature(model, phi)
    kind = "torsion" if rot_share >= 0.5 else "lateral"
    s_top = np.sign(sgn[order[0]])
    partner = None
    for j in order[1:]:
        if ke_share[j] < 0.01:
            break
        if np.sign(sgn[j]) != s_top and sgn[j] != 0 or kind == "lateral":
            partner = comps[j]
            break
    if partner is None:
        partner = comps[order[1]] if len(order) > 1 and ke_share[order[1]] > 0.01 else None
    if partner is not None:
        pair = sorted([top, partner], key=comps.index)
        head = f"{pair[0]} vs {pair[1]} {kind}"
    else:
        head = f"{top} {kind}"
    text = f"{head}, {_pct(ke_share[order[0]])} % of kinetic energy in the {top}"
    if se_share.size and np.any(np.isfinite(se_share)):
        js = int(np.nanargmax(se_share))
        text += f"; {_pct(se_share[js])} % of strain energy in {model.springs[js].name}"
    return text


def modes(model, *, rigid_tol_hz: float | None = None) -> ModalResult:
    """Natural frequencies, damping ratios, mode shapes and energy shares.

    Parameters
    ----------
    model : LinearModel
    rigid_tol_hz : float, optional
        Modes below this undamped frequency are rigid-body modes. Units: Hz.
        Default ``1e-7 * max(frequency, 1 Hz)``, i.e. numerically zero (the
        round-off of a zero eigenvalue is about 1.5e-8 of the highest frequency).

    Returns
    -------
    ModalResult
    """
    M, K = model.M, model.K
    n = model.n_dof
    if n == 0:
        raise InputError("model: must have at least one degree of freedom, got 0 DOFs")
    w2, phi = scipy.linalg.eigh(K, M)
    wmax = float(np.sqrt(max(w2.max(), 0.0)))
    fmax = wmax / (2 * np.pi)
    tol = rigid_tol_hz if rigid_tol_hz is not None else 1e-7 * max(fmax, 1.0)
    freq = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    rigid = freq < tol
    freq[rigid] = 0.0
    phi = _normalise_sign(phi)
    # damped eigenvalues, matched to undamped modes by MAC of the displacement part
    A = model.state_matrix()
    lam, vec = scipy.linalg.eig(A)
    keep = lam.imag >= -1e-12 * max(wmax, 1.0)
    lam, X = lam[keep], vec[:n, keep]
    eig = np.full(n, np.nan + 0j)
    overdamped: dict = {}
    elastic = np.flatnonzero(~rigid)
    if elastic.size:
        cand = np.flatnonzero(np.abs(lam) > 1e-9 * max(wmax, 1.0))
        if cand.size:
            P = phi[:, elastic]
            Xc = X[:, cand]
            num = np.abs(P.T @ M @ Xc) ** 2
            den = np.outer(np.einsum("ij,ij->j", P, M @ P),
                           np.real(np.einsum("ij,ij->j", Xc.conj(), M @ Xc)))
            mac = num / np.where(den > 0, den, np.inf)
            closeness = 1.0 / (1.0 + np.abs(np.log(np.abs(lam[cand])[None, :]
                                                    / (2 * np.pi * freq[elastic])[:, None])))
            from scipy.optimize import linear_sum_assignment

            r, c = linear_sum_assignment(-(mac + 1e-3 * closeness))
            eig[elastic[r]] = lam[cand[c]]
            # an overdamped mode has two real eigenvalues: pair the unmatched one with it
            used = set(c.tolist())
            for row, col in zip(r, c):
                l1 = lam[cand[col]]
                if abs(l1.imag) > 1e-9 * abs(l1):
                    continue
                rest = [j for j in range(cand.size) if j not in used
                        and abs(lam[cand[j]].imag) <= 1e-9 * abs(lam[cand[j]])]
                if rest:
                    j = max(rest, key=lambda q: mac[row, q])
                    used.add(j)
                    l2 = lam[cand[j]].real
                    overdamped[elastic[row]] = -(l1.real + l2) / (2 * np.sqrt(l1.real * l2))
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(rigid, np.nan, -eig.real / np.abs(eig))
    for i, z in overdamped.items():
        zeta[i] = z
    fd = np.where(rigid, 0.0, np.abs(eig.imag) / (2 * np.pi))
    comps = model.components
    ke = np.zeros((n, len(comps)))
    se = np.zeros((n, len(model.springs)))
    rot_share = np.zeros(n)
    for i in range(n):
        e, _, rot = _component_signature(model, phi[:, i])
        tot = e.sum()
        ke[i] = e / tot
        rot_share[i] = rot.sum() / tot
        u = np.array([s.stiffness * float(np.sum((s.pattern.T @ phi[:, i]) ** 2))
                      for s in model.springs])
        ut = u.sum()
        se[i] = u / ut if (not rigid[i] and ut > 0) else np.nan
    kin = _kinematic_factors(model, phi, rigid)
    labels = tuple(_label(model, phi[:, i] / kin, ke[i], se[i], bool(rigid[i]), rot_share[i])
                   for i in range(n))
    return ModalResult(
        frequency_hz=freq, shapes=phi, damped_frequency_hz=fd, damping_ratio=zeta,
        eigenvalues=eig, rigid=rigid, kinetic_energy_share=ke, strain_energy_share=se,
        components=comps, springs=tuple(s.name for s in model.springs),
        spring_kinds=tuple(s.kind for s in model.springs), dofs=model.dofs, labels=labels,
        model_name=model.name, kinematic_factors=kin)
