"""Seed 000 (Zhang, Li, Du): power-split planetary drivetrain, 9-state linear model.

The rotor (``J_R``) drives, through the main shaft (``K_H``, ``D_H``) and two speed-up stages
(ratio ``i_1g1 i_2g1``, body ``J_1g`` on the rotor side), the carrier of a three-shaft planetary
stage. Its shaft 31 drives the main generator (``J_31`` -- coupling ``K_G, D_G`` -- ``J_G``),
its shaft 32 the speed-controlled control motor (``J_32`` -- ``K_S, D_S`` -- ``J_S``). The
differential constraint (Eq. 3) is ``omega_31 - i_312 omega_32 - c omega_1g = 0`` with
``c = (1 - i_312) / (i_1g1 i_2g1)``; it has two degrees of freedom, so its kinematics need two
speeds (rotor and generator, :func:`control_motor_speed`).

States (the paper's): ``[omega_R, omega_G, omega_S, omega_1g, omega_31, omega_32, phi_H, phi_G,
phi_S]`` with ``phi_H = phi_R - phi_1g`` etc.; inputs ``[T_R, T_G, T_S]``. The constraint is
imposed on the accelerations (Lagrange multiplier, lossless gears), so one eigenvalue is 0 by
structure (s9). The linearised aerodynamic slope ``dT_R/domega_R`` and generator slope
``dT_G/domega_G`` act on ``omega_R`` and ``omega_G`` (Eq. 18) and give the two real poles.

**The paper gives only K_H.** :data:`ASSUMED` holds parameters *assumed* for cmtools (gear
ratios and rotor/generator inertias chosen as plausible, the rest fitted by
:func:`fit_assumed_parameters`) so that ``K_H = 1e5 N m/rad`` reproduces the printed
eigenvalues s1,2 = -0.04 +- 0.53i, s3,4 = -5.05 +- 449.4i, s5,6 = -1.73 +- 259.2i,
s7 = -15.03, s8 = -0.03. Main-shaft damping is stiffness-proportional, ``D_H = beta_H K_H``.
The fit puts more inertia on the rotor side of the gear train (``J_1g``, LSS-referred) than
in the rotor: that is what the printed real parts (s1 at -0.04 with s8 at -0.03) need in this
structure; it is not a claim about the paper's machine. Give your own
:class:`PowerSplitParameters` for a real machine.
"""

from __future__ import annotations

from dataclasses import dataclass, replace, fields

import numpy as np

from cmtools.errors import InputError
from cmtools.dynamics.statespace import StateSpaceModel

__all__ = ["PowerSplitParameters", "ASSUMED", "power_split_model", "control_motor_speed",
           "fit_assumed_parameters", "STATES", "INPUTS"]

STATES = ("omega_R", "omega_G", "omega_S", "omega_1g", "omega_31", "omega_32",
          "phi_H", "phi_G", "phi_S")
INPUTS = ("T_R", "T_G", "T_S")


@dataclass(frozen=True)
class PowerSplitParameters:
    """Parameters of the seed 000 model (defaults: the assumed set, see module docstring).

    Attributes
    ----------
    J_R, J_1g, J_G, J_31, J_S, J_32 : float
        Inertias: rotor, rotor-side gear train (LSS-referred), generator, planetary shaft 31,
        control motor, planetary shaft 32. Units: kg m^2.
    K_H, K_G, K_S : float
        Main shaft, generator coupling, control-motor coupling. Units: N m/rad.
    beta_H : float
        Main-shaft damping per stiffness, ``D_H = beta_H K_H``. Units: s.
    D_G, D_S : float
        Coupling dampings. Units: N m s/rad.
    i_312 : float
        Stationary ratio of the planetary stage (omega_31 / omega_32 with the carrier held).
    i_1g1_i_2g1 : float
        Product of the two stage ratios (omega_3g = omega_1g / product).
    dTR_domega_R, dTG_domega_G : float
        Linearised aerodynamic and generator torque slopes (negative = damping).
        Units: N m s/rad.
    """

    J_R: float = 5.8426e5
    J_1g: float = 8.7710e5
    J_G: float = 60.0
    J_31: float = 2.0
    J_S: float = 4.0
    J_32: float = 6.0
    K_H: float = 1.0e5
    K_G: float = 2.17891e5
    K_S: float = 6.29005e5
    beta_H: float = 0.12302
    D_G: float = 8.4572
    D_S: float = 32.415
    i_312: float = -3.0
    i_1g1_i_2g1: float = 0.05
    dTR_domega_R: float = -4.3845e4
    dTG_domega_G: float = -948.27

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not np.isfinite(v):
                raise InputError(f"{f.name}: must be a finite number, got {v!r}")
            if f.name.startswith(("J_", "K_")) and v <= 0:
                raise InputError(f"{f.name}: must be positive, got {v!r}")
            if f.name in ("beta_H", "D_G", "D_S") and v < 0:
                raise InputError(f"{f.name}: must be non-negative, got {v!r}")
        if self.i_1g1_i_2g1 == 0 or self.i_312 == 1:
            raise InputError("i_312, i_1g1_i_2g1: the differential is degenerate "
                             f"(i_312 = {self.i_312!r}, i_1g1_i_2g1 = {self.i_1g1_i_2g1!r})")

    @property
    def c(self) -> float:
        """Carrier coefficient of the constraint, ``(1 - i_312) / (i_1g1 i_2g1)``."""
        return (1 - self.i_312) / self.i_1g1_i_2g1


def power_split_model(params: PowerSplitParameters | None = None, *,
                      K_H: float | None = None) -> StateSpaceModel:
    """The 9-state model ``x' = A x + B [T_R, T_G, T_S]``.

    Parameters
    ----------
    params : PowerSplitParameters, optional
        Default :data:`ASSUMED`.
    K_H : float, optional
        Main-shaft stiffness overriding ``params.K_H`` (``D_H`` follows, ``beta_H K_H``).
        Units: N m/rad.

    Returns
    -------
    StateSpaceModel
    """
    p = params or ASSUMED
    if K_H is not None:
        p = replace(p, K_H=K_H)
    D_H = p.beta_H * p.K_H
    A = np.zeros((9, 9))
    B = np.zeros((9, 3))
    wR, wG, wS, w1, w31, w32, fH, fG, fS = range(9)
    # outer bodies
    for w, wi, f, J, K, D, u in ((wR, w1, fH, p.J_R, p.K_H, D_H, 0), (wG, w31, fG, p.J_G, p.K_G, p.D_G, 1),
                                 (wS, w32, fS, p.J_S, p.K_S, p.D_S, 2)):
        A[w, f] = -K / J
        A[w, w] = -D / J
        A[w, wi] = D / J
        B[w, u] = 1.0 / J
        A[f, w], A[f, wi] = 1.0, -1.0
    A[wR, wR] += p.dTR_domega_R / p.J_R
    A[wG, wG] += p.dTG_domega_G / p.J_G
    # gear side: M w' = F + g lambda, g . w' = 0
    Mg = np.diag([p.J_1g, p.J_31, p.J_32])
    g = np.array([-p.c, 1.0, -p.i_312])
    F = np.zeros((3, 9))       # forces on (1g, 31, 32) as rows over the states
    for r, (w, wi, f, K, D) in enumerate(((wR, w1, fH, p.K_H, D_H), (wG, w31, fG, p.K_G, p.D_G),
                                          (wS, w32, fS, p.K_S, p.D_S))):
        F[r, f] += K
        F[r, w] += D
        F[r, wi] -= D
    Minv = np.linalg.inv(Mg)
    P = np.eye(3) - np.outer(Minv @ g, g) / (g @ Minv @ g)
    A[[w1, w31, w32]] = P @ Minv @ F
    return StateSpaceModel(A=A, B=B, states=STATES, inputs=INPUTS,
                           name=f"seed000 power split, K_H = {p.K_H:g} N m/rad",
                           notes=("parameters assumed unless given (see cmtools.dynamics.powersplit)",))


def control_motor_speed(params: PowerSplitParameters | None, omega_rotor: float,
                        omega_generator: float) -> float:
    """Speed of planetary shaft 32 (control-motor side) from rotor and generator speeds.

    Parameters
    ----------
    omega_rotor, omega_generator : float
        Rotor (= omega_1g in steady state) and generator (= omega_31) speeds. Units: rad/s.

    Returns
    -------
    float
        omega_32 in rad/s (Eq. 3: ``omega_31 = i_312 omega_32 + c omega_1g``).
    """
    p = params or ASSUMED
    return (omega_generator - p.c * omega_rotor) / p.i_312


def _split(poles: np.ndarray) -> dict:
    osc = sorted([s for s in poles if s.imag > 1e-9], key=lambda s: s.imag)
    real = sorted([s.real for s in poles if abs(s.imag) <= 1e-9])
    return {"s1": osc[0], "s5": osc[1], "s3": osc[2], "real": real}


def fit_assumed_parameters(base: PowerSplitParameters | None = None) -> PowerSplitParameters:
    """Fit ``J_R, J_1g, K_G, K_S, D_G, D_S, beta_H`` and the two slopes to Table 1.

    Targets: all printed eigenvalues at K_H = 1e5 and s1 at K_H = 9e5 (least squares on
    relative errors).

    Offline helper that produced :data:`ASSUMED` (the other values of ``base`` are kept).
    """
    from scipy.optimize import least_squares

    base = base or PowerSplitParameters()
    names = ("J_R", "J_1g", "K_G", "K_S", "D_G", "D_S", "beta_H", "dTR_domega_R", "dTG_domega_G")
    tgt = np.array([0.53, -0.04, 449.4, -5.05, 259.2, -1.73, -15.03, -0.03, 1.59, -0.18])

    x0 = np.array([getattr(base, n) for n in names], float)
    sign = np.sign(x0)

    def make(x):   # log-parametrised: every fitted value keeps its sign
        return replace(base, **{n: float(v) for n, v in zip(names, sign * np.exp(x))}, K_H=1e5)

    def resid(x):
        try:
            sp = _split(power_split_model(make(x)).poles())
        except (IndexError, InputError):
            return np.full(tgt.size, 10.0)
        real = sorted(sp["real"])   # [-15.03, -0.03, 0]
        got = np.array([sp["s1"].imag, sp["s1"].real, sp["s3"].imag, sp["s3"].real,
                        sp["s5"].imag, sp["s5"].real, real[0], real[1]])
        s9 = _split(power_split_model(make(x), K_H=9e5).poles())["s1"]
        w = np.array([1, 0.2, 1, 0.2, 1, 0.2, 0.2, 0.2, 1, 0.2])   # imaginary parts first
        return w * (np.append(got, [s9.imag, s9.real]) / tgt - 1)

    lx = np.log(np.abs(x0))
    sol = least_squares(resid, lx, bounds=(lx - 3.0, lx + 3.0), xtol=1e-15, ftol=1e-15,
                        max_nfev=4000)
    return make(sol.x)


#: the shipped assumed parameter set (see the module docstring)
ASSUMED = PowerSplitParameters()
