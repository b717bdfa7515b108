"""Seed 001 (Gambier 2017): the NREL 5-MW rotating subsystem as 1- to 5-mass models.

Model names as in the paper: ``<n>M-R<r>`` = n masses in total, r of them in the rotor.
``R1``: the rotor as one mass; ``R2``: blade tips + hub (Eqs. 13-14); ``R3``: tips, middle and
hub (Eqs. 15-17). With a gearbox mass (``3M-R1``, ``4M-R2``, ``5M-R3``: Eqs. 1-6) or a
massless gearbox (``2M-R1``, ``3M-R2``, ``4M-R3``: Eqs. 7-11), and the rigid ``1M-R1`` (Eq. 12).

States (as the paper's Eq. 6 and Eqs. 9-11 for R1; chain order otherwise):

* ``3M-R1``: ``omega_r, omega_xh, nx th_r - th_xh, omega_g, th_xh - th_g``
* ``2M-R1``: ``omega_r, nx th_r - th_xh, omega_g, th_xh - th_g``
* R2/R3: per body from the blade tips to the generator, its speed then the twist of the spring
  that follows it (``th_b - th_r`` etc.).

Rotor-side speeds are low-speed-shaft (LSS) rad/s, ``omega_xh`` and ``omega_g`` high-speed-shaft
rad/s. Inputs: ``T_a`` (aerodynamic torque on the outermost rotor mass, N m) and ``T_g``
(generator torque on the HSS, N m).

Parameters: :data:`TABLE1` and :data:`TABLE2_PRINTED` as printed (Table 2 read as in
``../shared/reference/README.md`` section C), :data:`FIG8` (blade breaking points), and
:data:`IMPLIED`, the values Table 3 implies (a least-squares fit to the five 3M-R1 numbers with
all other Table 1/2 inertias and stiffnesses fixed; :func:`fit_implied_parameters` reproduces it).
**The printed Table 2 does not reproduce Table 3** (``Je = 409.04`` and ``Dhss = 9.0867e8`` are
impossible); the implied values do.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from cmtools.errors import InputError
from cmtools.dynamics.statespace import StateSpaceModel, chain_state_space

__all__ = ["TABLE1", "TABLE2_PRINTED", "FIG8", "IMPLIED", "MODEL_NAMES", "Seed001Parameters",
           "nrel5mw_model", "fit_implied_parameters"]

#: seed 001 Table 1 (NREL 5-MW): kg m^2, N m/rad, N m s/rad, ratio
TABLE1 = {"Jr": 38759228.0, "Jh": 115926.0, "Jb": 11776047.0, "Jg": 534.116,
          "Ke": 867637000.0, "De": 6215000.0, "nx": 97.0}
#: seed 001 Table 2 as printed (Khss read from the symbol printed "Klss"; Dhss duplicates Klss)
TABLE2_PRINTED = {"Je": 409.04, "Br": 818.231, "Bxl": 945.874, "Bxh": 710.655, "Bg": 781.721,
                  "Klss": 908670000.0, "Dlss": 6682200.0, "Khss": 2042120.0,
                  "Dhss": 908670000.0}
#: seed 001 Fig. 8 blade breaking points (per blade)
FIG8 = {"Jb_root": 337086.84, "Jb": 12544000.0, "Kb": 255200000.0, "Db": 935810.0,
        "Jb_tip": 1187830.0, "Kb_tip": 875460000.0, "Db_tip": 910650.0}
#: parameters implied by Table 3 (fit to 3M-R1, Bxh = 0; see fit_implied_parameters).
#: Je is LSS-referred (Jxl + nx^2 Jxh), kg m^2; Dhss, Bg (all high-speed-side friction) and
#: Dlss in N m s/rad.
IMPLIED = {"Je": 5019.10, "Dhss": 5984.22, "Bg": 797.099, "Bxh": 0.0, "Dlss": 6608104.0}

MODEL_NAMES = ("1M-R1", "2M-R1", "3M-R1", "3M-R2", "4M-R2", "4M-R3", "5M-R3")


@dataclass(frozen=True)
class Seed001Parameters:
    """Parameters of the seed 001 family.

    Attributes
    ----------
    Jr, Jh, Jg : float
        Rotor (whole), hub, generator inertia. Units: kg m^2 (Jg on the HSS).
    Je : float
        Gearbox inertia, LSS-referred (``Jxl + nx^2 Jxh``). Units: kg m^2.
    nx : float
        Gearbox ratio.
    Br, Bxl, Bxh, Bg : float
        Viscous frictions: rotor, gearbox LSS side, gearbox HSS side (HSS), generator (HSS).
        Units: N m s/rad.
    Klss, Dlss : float
        LSS stiffness and damping. Units: N m/rad, N m s/rad.
    Khss, Dhss : float
        HSS stiffness and damping (on the HSS). Units: N m/rad, N m s/rad.
    Jb_root, Jb, Jb_tip, Kb, Db, Kb_tip, Db_tip : float
        Fig. 8 blade breaking points, per blade. Units: kg m^2, N m/rad, N m s/rad.
    """

    Jr: float = TABLE1["Jr"]
    Jh: float = TABLE1["Jh"]
    Jg: float = TABLE1["Jg"]
    nx: float = TABLE1["nx"]
    Je: float = IMPLIED["Je"]
    Br: float = TABLE2_PRINTED["Br"]
    Bxl: float = TABLE2_PRINTED["Bxl"]
    Bxh: float = IMPLIED["Bxh"]
    Bg: float = IMPLIED["Bg"]
    Klss: float = TABLE2_PRINTED["Klss"]
    Dlss: float = IMPLIED["Dlss"]
    Khss: float = TABLE2_PRINTED["Khss"]
    Dhss: float = IMPLIED["Dhss"]
    Jb_root: float = FIG8["Jb_root"]
    Jb: float = FIG8["Jb"]
    Jb_tip: float = FIG8["Jb_tip"]
    Kb: float = FIG8["Kb"]
    Db: float = FIG8["Db"]
    Kb_tip: float = FIG8["Kb_tip"]
    Db_tip: float = FIG8["Db_tip"]

    @classmethod
    def implied(cls, *, tip_factor: float = 1.0) -> "Seed001Parameters":
        """Table 1/2 with the Table-3-implied values; ``tip_factor`` scales ``Jb_tip``.

        ``tip_factor=10`` is the blade-tip inertia with which Table 3's R3 columns reproduce.
        """
        return cls(Jb_tip=FIG8["Jb_tip"] * tip_factor)

    @classmethod
    def printed(cls) -> "Seed001Parameters":
        """Table 1/2 exactly as printed (does not reproduce Table 3)."""
        return cls(**{k: TABLE2_PRINTED[k] for k in ("Je", "Bxh", "Bg", "Dlss", "Dhss")})

    def __post_init__(self):
        for k, v in self.__dict__.items():
            if not np.isfinite(v) or v < 0 or (v == 0 and k not in ("Bxh", "Je", "Br", "Bxl",
                                                                     "Bg")):
                raise InputError(f"{k}: must be {'positive' if v <= 0 else 'finite'}, got {v!r}")


def _rotor_bodies(p: Seed001Parameters, rotor_masses: int):
    if rotor_masses == 1:
        return ["r"], [p.Jr], [p.Br], []
    hub = p.Jh + 3 * p.Jb_root
    if rotor_masses == 2:
        return (["b", "r"], [3 * p.Jb, hub], [0.0, p.Br],
                [("th_b - th_r", 0, 1, 1.0, 1.0, p.Kb, p.Db)])
    return (["tip", "b", "r"], [3 * p.Jb_tip, 3 * p.Jb, hub], [0.0, 0.0, p.Br],
            [("th_tip - th_b", 0, 1, 1.0, 1.0, p.Kb_tip, p.Db_tip),
             ("th_b - th_r", 1, 2, 1.0, 1.0, p.Kb, p.Db)])


def nrel5mw_model(name: str, params: Seed001Parameters | None = None, *,
                  rigid_friction: str = "B_dt") -> StateSpaceModel:
    """One model of the seed 001 family as a first-order state-space model.

    Parameters
    ----------
    name : {"1M-R1", "2M-R1", "3M-R1", "3M-R2", "4M-R2", "4M-R3", "5M-R3"}
    params : Seed001Parameters, optional
        Default: :meth:`Seed001Parameters.implied`.
    rigid_friction : {"B_dt", "B_e"}
        1M-R1 only: Eq. 12's ``B_dt = Br + Bxl + nx^2 (Bxh + Bg)`` (default), or Eq. 4's
        ``B_e = Bxl + Dlss + nx^2 (Bxh + Dhss)``, with which the paper's printed pole
        -1.4369 comes out (its code seems to have used ``B_e``).

    Returns
    -------
    StateSpaceModel
    """
    if name not in MODEL_NAMES:
        raise InputError(f"name: must be one of {', '.join(MODEL_NAMES)}, got {name!r}")
    p = params or Seed001Parameters.implied()
    nx = p.nx
    if name == "1M-R1":
        J = p.Jr + p.Je + nx ** 2 * p.Jg
        if rigid_friction == "B_dt":
            B = p.Br + p.Bxl + nx ** 2 * (p.Bxh + p.Bg)
        elif rigid_friction == "B_e":
            B = p.Bxl + p.Dlss + nx ** 2 * (p.Bxh + p.Dhss)
        else:
            raise InputError(f"rigid_friction: must be B_dt or B_e, got {rigid_friction!r}")
        return StateSpaceModel(A=np.array([[-B / J]]), B=np.array([[1 / J, -nx / J]]),
                               states=("omega_r [rad/s, LSS]",), inputs=("T_a [N m]", "T_g [N m]"),
                               name=name, notes=(f"Eq. 12, J_dt = {J:.6g} kg m^2, "
                                                 f"{rigid_friction} = {B:.6g} N m s/rad",))
    total, rotor = int(name[0]), int(name[-1])
    gearbox_mass = total - rotor == 2
    names, J, B, springs = _rotor_bodies(p, rotor)
    ih = len(names) - 1
    names += ["xh", "g"]
    J += [p.Je / nx ** 2 if gearbox_mass else 0.0, p.Jg]
    B += [p.Bxl / nx ** 2 + p.Bxh, p.Bg]
    springs += [("nx th_r - th_xh", ih, ih + 1, nx, 1.0, p.Klss / nx ** 2, p.Dlss / nx ** 2),
                ("th_xh - th_g", ih + 1, ih + 2, 1.0, 1.0, p.Khss, p.Dhss)]
    inputs = [("T_a [N m]", 0, 1.0), ("T_g [N m]", ih + 2, -1.0)]
    order = None
    if name == "3M-R1":
        order = ["omega_r", "omega_xh", "nx th_r - th_xh", "omega_g", "th_xh - th_g"]
    elif name == "2M-R1":
        order = ["omega_r", "nx th_r - th_xh", "omega_g", "th_xh - th_g"]
    if not gearbox_mass:
        J[ih + 1] = 0.0
    return chain_state_space(J, B, springs, inputs, body_names=names, state_order=order,
                             name=name, notes=("rotor-side speeds LSS rad/s; omega_xh, omega_g "
                                               "HSS rad/s",))


def fit_implied_parameters(target=None) -> dict:
    """Refit the Table-3-implied parameters to the 3M-R1 column (offline helper).

    Free: ``Je``, ``Dhss``, ``Bg`` (all high-speed-side friction, ``Bxh = 0``), ``Dlss``;
    everything else from Tables 1/2. Target: the four ``|p|`` and the minimum damping ratio of
    Table 3's 3M-R1 column (relative residuals).

    Returns
    -------
    dict
        The fitted values and ``residual`` (max relative error).
    """
    from scipy.optimize import least_squares

    tgt = np.array(target if target is not None else
                   [0.17151048175339, 13.9531121097397, 328.429748918498, 12216.6102572282,
                    0.09672192281243])

    def resid(x):
        p = replace(Seed001Parameters(), Je=x[0], Dhss=x[1], Bg=x[2], Dlss=x[3], Bxh=0.0)
        ss = nrel5mw_model("3M-R1", p)
        w = ss.natural_frequencies_rad_s()
        zeta = np.nanmin(ss.damping_ratios())
        return np.append(w / tgt[:4] - 1, zeta / tgt[4] - 1)

    x0 = np.array([5019.0, 5984.0, 797.0, 6.61e6])
    sol = least_squares(resid, x0, x_scale=x0, xtol=1e-14, ftol=1e-14)
    out = dict(zip(("Je", "Dhss", "Bg", "Dlss"), sol.x.tolist()))
    out["residual"] = float(np.max(np.abs(sol.fun)))
    return out
