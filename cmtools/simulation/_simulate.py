"""Simulate a drivetrain record: wind -> aerodynamic torque -> torsional-lateral model with
time-varying mesh stiffness -> decimated channels with a ground-truth table (seed 003).

``simulate(drivetrain, duration_s, fs_hz, seed, wind=WindSpec, ...) -> Record``

Model: :func:`cmtools.dynamics.torsional_lateral_model` (seed 003's 18 DOFs for the
``srikanth2016`` presets, planets lumped in phase by default; every planet mesh is its own
spring and gets its own phase), mean stiffness plus each mesh's stiffness variation as a
rank-1 term along its line of action, Rayleigh damping as the model states it.

Coordinates are the vibratory rotations about the steady rotation at ``speed_rpm`` (and the
transverse displacements). The run starts in static equilibrium under the initial load.
The rigid-body rotation is not damped (the mass-proportional part of Rayleigh damping is
removed from it: it would act as a dashpot to ground).
Loads: the aerodynamic torque on the rotor and, by default, the generator torque
``T_G = T_R / G`` (seed 003 eq 19, G signed as the rigid-body mode gives it), so the rigid
mode carries no net load; ``generator="slip"`` instead applies a linear torque-speed
characteristic (constant torque plus ``c_slip * generator speed deviation``, rated slip 1 %).

Channels (``<component>/<quantity>[/<axis>]``): angular acceleration of every body, the
transverse accelerations, shaft speeds (rpm, each in its own sense of rotation), per mesh
the internal resistive torque ``k(t) * DTE * base radius`` (about the mesh's first rotating
member) and the dynamic transmission error, the external output torque on the generator
shaft (the high-speed shaft torque, = generator inertia torque + electrical torque), the
effective wind speed and the aerodynamic torque. Signs: DTEs, internal torques and the shaft
torque are positive under the mean driving load.
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings

import numpy as np
import scipy.linalg

from cmtools._json import frame_rows
from cmtools.errors import InputError, field_error
from cmtools.simulation._decimate import StreamingDecimator
from cmtools.simulation._truth import (INTERMOD_ORDER, MIN_RELATIVE_AMPLITUDE,
                                       ground_truth_table, intermodulation_lines,
                                       modulation_offsets)
from cmtools.simulation.mesh_stiffness import (MeshStiffness, planet_mesh_phases,
                                               rectangular_mesh_stiffness)
from cmtools.simulation.newmark import Output, TimeVaryingMesh, integrate, propose_time_step
from cmtools.wind import WindSpec, aero_torque, wind_speed

__all__ = ["simulate", "SimulationWarning"]


class SimulationWarning(UserWarning):
    """A simulated line lies above the output Nyquist frequency or in the filter's roll-off."""


def _load(drivetrain):
    if isinstance(drivetrain, str):
        from cmtools.drivetrain import load_drivetrain

        return load_drivetrain(drivetrain), drivetrain
    return drivetrain, getattr(drivetrain, "name", "drivetrain")


def _rotor_speed_rpm(dt, speed_rpm):
    from cmtools.kinematics import shaft_speeds

    tab = shaft_speeds(dt, float(speed_rpm))
    row = tab[tab["shaft"] == "rotor"]
    return float(abs(row["speed_rpm"].iloc[0])) if len(row) else float(speed_rpm)


def _mesh_frequencies(table):
    out = {}
    for _, r in table[(table["kind"] == "mesh") & (table["harmonic"] == 1)].iterrows():
        m = re.fullmatch(r"(stage\d+)\.mesh\.1x", str(r["name"]))
        if m:
            out[m.group(1)] = float(r["frequency_hz"])
    return out


def _planet_index(name):
    m = re.search(r"planet(\d+)$", name)
    return int(m.group(1)) - 1 if m else 0


def _member_dof(model, spring, u):
    """Rotation DOF and base radius of the mesh's first rotating member."""
    rot = [i for i, k in enumerate(model.dof_kinds) if k == "rotation" and u[i] != 0.0]
    for member in spring.between:
        for i in rot:
            comp = model.dof_components[i]
            if comp == member or (comp.endswith("planets") and member.startswith(
                    comp[:-1])):
                return member, i, abs(u[i])
    i = max(rot, key=lambda j: abs(u[j]))
    return model.dof_components[i], i, abs(u[i])


#: highest harmonic a stage's second-order self-products fill in (see _with_self_products)
SELF_PRODUCT_MAX_HARMONIC = 10


def _with_self_products(rel):
    """Relative harmonic amplitudes of a stage with its second-order self-products.

    The response to a mesh's stiffness variation is second order in it as well: harmonics
    ``h1`` and ``h2`` of one stage make ``h1 + h2`` and ``|h1 - h2|`` with amplitude
    ``a_h1 a_h2``, the same order as the products of two stages the ground truth lists. A
    harmonic the waveform nearly lacks (stage 3 of ``srikanth2016-geometric``: contact ratio
    1.5984, ``a_5 = 0.005``) is then not missing from the products: ``5 f_3 - 15 f_1`` =
    444.703 Hz, next to a 446 Hz mode, is a 66 m/s^2 line of gear3 in a 60 s record. Only
    harmonics up to :data:`SELF_PRODUCT_MAX_HARMONIC` are filled, and only for the products
    of two stages: above it ``a_1 a_(h-1)`` would fill every gap of the 1/h envelope (the
    ground truth of the demo record went from 13619 to 21781 lines, and the chance of a
    random match with it), and in the three-stage products the two filled harmonics of
    ``srikanth2016``'s stage 3 alone added 6000. Single-mesh stages only: the planet
    meshes' phasing would cancel part of a planetary stage's products.
    """
    a = np.asarray(rel, dtype=float)
    out = a.copy()
    n = a.size
    for h in range(1, min(n, SELF_PRODUCT_MAX_HARMONIC) + 1):
        best = 0.0
        for h1 in range(1, n + 1):
            h2 = h - h1
            if 1 <= h2 <= h1:
                best = max(best, a[h1 - 1] * a[h2 - 1])
            h2 = h1 - h
            if 1 <= h2 <= n:
                best = max(best, a[h1 - 1] * a[h2 - 1])
        out[h - 1] = max(out[h - 1], best)
    return out


def _net_harmonic_amplitudes(waves, n_h, *, lumped):
    """Relative amplitudes (to the fundamental) of mesh harmonics 1..n_h of a stage.

    ``waves``: ``[(MeshStiffness, info with name and delay_cycles, planet angle psi_p in rad
    or None)]``. Returns ``(net, own)``. ``own``: the largest ``|k_h| / |k_1|`` of the
    stage's meshes, what each mesh's own internal torque ``k(t) * DTE`` carries. ``net``:
    what drives the bodies. Planet meshes of one kind (``sun_planet*``, ``ring_planet*``)
    acting on planets lumped in phase add up with their phases (planet mesh phasing, Parker
    & Lin): harmonic ``h`` drives the torsional coordinates with
    ``|sum_p exp(-2 pi i h delta_p)| / N_p`` and the translational ones of a floating member
    (the sun's y, z: ``psi_p`` not None) with ``|sum_p exp(-2 pi i h delta_p +- i psi_p)| / N_p``;
    the largest counts, relative to the in-phase fundamental ``|k_1|``.
    """
    groups = {}
    for wv, inf, psi in waves:
        key = re.sub(r"\d+$", "", inf["name"]) if lumped else inf["name"]
        groups.setdefault(key, []).append((wv, float(inf["delay_cycles"]), psi))
    h = np.arange(1, n_h + 1)
    net, own = np.zeros(n_h), np.zeros(n_h)
    for members in groups.values():
        a = members[0][0].harmonic_amplitudes(n_h)
        if a.max() <= 0:
            continue
        rel = a / (a[0] if a[0] > 0 else a.max())
        own = np.maximum(own, rel)
        phasor = np.zeros(n_h)
        for k in ((0, 1, -1) if all(psi is not None for _, _, psi in members) else (0,)):
            phasor = np.maximum(phasor, np.abs(sum(np.exp(-2j * np.pi * h * d + 1j * k * (psi or 0.0))
                                                   for _, d, psi in members))
                                / len(members))
        net = np.maximum(net, rel * phasor)
    return net, own


def _check_inputs(duration_s, fs_hz, seed):
    for name, v in (("duration_s", duration_s), ("fs_hz", fs_hz)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise field_error(name, "must be a positive number", v)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise field_error("seed", "must be a non-negative integer", seed)


def simulate(drivetrain, duration_s, fs_hz, seed, *, wind: WindSpec | None = None,
             speed_rpm=None, planets="lumped", mesh_waveform="rectangular",
             stiffness_ratio=1.5, fourier_harmonics=3, kept_harmonics=3,
             generator="proportional", rated_slip=0.01, cp="mph", air_density_kg_m3=1.225,
             pitch_deg=2.0, wind_fs_hz=25.0, damping_hz=None, dt_s=None, period_error=5e-4,
             engine="auto", progress=None):
    """Simulate a record of the drivetrain under stochastic wind (seed 003).

    Parameters
    ----------
    drivetrain : Drivetrain or str
        Description or preset name / TOML path (e.g. ``"srikanth2016"``).
    duration_s : float
        Record length, s.
    fs_hz : float
        Output sample rate, Hz. Its Nyquist frequency must exceed the first-stage mesh
        frequency; lines above Nyquist are marked in the ground truth (with a warning).
    seed : int
        Seed of the wind turbulence; the same seed gives the same record bit for bit.
    wind : WindSpec, optional
        Wind settings (default :meth:`WindSpec.srikanth2016`); rotor radius, speed and
        blade number are taken from the drivetrain.
    speed_rpm : float, optional
        Speed of the reference shaft, rpm (default: the rated speed).
    planets : {"lumped", "individual"}
        Planet coordinates (seed 003 lumps them in phase).
    mesh_waveform : {"rectangular", "fourier", "constant"}
        Mesh stiffness: rectangular wave from the contact ratio, its Fourier series
        truncated to ``fourier_harmonics`` (smooth), or the mean only.
    stiffness_ratio : float
        Double- over single-contact stiffness of the rectangular wave, dimensionless.
    fourier_harmonics : int
        Harmonics kept by ``mesh_waveform="fourier"``.
    kept_harmonics : int
        Mesh harmonics the internal step must resolve (with the modes up to 1.5 times the
        highest of them): see :func:`cmtools.simulation.propose_time_step`.
    generator : {"proportional", "slip"}
        ``T_G = T_R/G`` (seed 003) or a linear torque-speed characteristic.
    rated_slip : float
        Slip at the initial torque for ``generator="slip"``, dimensionless.
    cp : {"mph", "si"} or CpTable or callable
        Power coefficient (see :mod:`cmtools.wind.aero`).
    air_density_kg_m3 : float
        Air density, kg/m^3.
    pitch_deg : float
        Pitch angle, degrees.
    wind_fs_hz : float
        Sample rate of the wind and torque series (linearly interpolated at every step), Hz.
    damping_hz : (float, float), optional
        Rayleigh damping ``C = a M + b K`` with the drivetrain's damping ratio (default 5 %)
        at these two frequencies, Hz. Default: the model's damping (for the presets, Rayleigh
        at the lowest and highest elastic natural frequency).
    dt_s : float, optional
        Internal step, s; must divide the output period. Default: proposed from the modes
        and the kept mesh harmonics with ``period_error``.
    period_error : float
        Allowed Newmark relative period error at the governing frequency.
    engine : {"auto", "numba", "numpy"}
        Integrator engine.
    progress : callable, optional
        ``progress(steps_done, n_steps)``.

    Returns
    -------
    cmtools.records.Record
        Channels, ``metadata`` (``source="simulated"``, every setting, the seed, the
        kinematic table) and ``ground_truth`` (mesh harmonics, rotor nP, gust, natural
        frequencies; ``below_nyquist`` and ``in_passband`` per line).
    """
    from cmtools.dynamics import torsional_lateral_model
    from cmtools.kinematics import frequency_table
    from cmtools.provenance import provenance
    from cmtools.records import Channel, Record

    _check_inputs(duration_s, fs_hz, seed)
    dt, dt_name = _load(drivetrain)
    if mesh_waveform not in ("rectangular", "fourier", "constant"):
        raise field_error("mesh_waveform", "must be rectangular, fourier or constant",
                          mesh_waveform)
    if generator not in ("proportional", "slip"):
        raise field_error("generator", "must be proportional or slip", generator)
    if speed_rpm is None:
        if getattr(dt, "operating", None) is None:
            raise field_error("speed_rpm", "is required (the drivetrain has no operating range)",
                              None)
        speed_rpm = dt.operating.rated_rpm
    for name, v in (("kept_harmonics", kept_harmonics), ("fourier_harmonics", fourier_harmonics)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise field_error(name, "must be a positive integer", v)
    if not (isinstance(speed_rpm, (int, float)) and speed_rpm > 0):
        raise field_error("speed_rpm", "must be a positive number (rpm)", speed_rpm)
    missing = []
    if dt.rotor.radius_m is None:
        missing.append("rotor.radius_m")
    model = None
    try:
        model = torsional_lateral_model(dt, planets=planets)
    except InputError as exc:
        if not missing:
            raise
        raise InputError(f"{exc}, {', '.join(missing)}") from None
    if missing:
        raise InputError(f"drivetrain {dt.name!r}: the simulation needs {', '.join(missing)}")
    meshes_sp = model.meshes
    no_eps = [s.name for s in meshes_sp if s.contact_ratio is None]
    if no_eps and mesh_waveform != "constant":
        raise InputError(f"drivetrain {dt.name!r}: the time-varying mesh stiffness needs the "
                         f"contact ratio of {', '.join(no_eps)}")
    rotor_rpm = _rotor_speed_rpm(dt, speed_rpm)
    table = frequency_table(dt, float(speed_rpm))
    f_mesh = _mesh_frequencies(table)
    stages = sorted({f"stage{s.stage}" for s in meshes_sp if s.stage is not None},
                    key=lambda s: int(s[5:]))
    if not stages or any(s not in f_mesh for s in stages):
        raise InputError(f"drivetrain {dt.name!r}: no mesh frequency for stages "
                         f"{', '.join(s for s in stages if s not in f_mesh) or 'any'}")
    f_first = f_mesh[stages[0]]
    if fs_hz / 2.0 <= f_first:
        raise field_error("fs_hz", f"must exceed twice the first-stage mesh frequency "
                          f"({f_first:.4g} Hz), i.e. > {2 * f_first:.4g} Hz", fs_hz)
    spec = wind if wind is not None else WindSpec.srikanth2016()
    if not isinstance(spec, WindSpec):
        raise field_error("wind", "must be a WindSpec", type(spec).__name__)
    spec = dataclasses.replace(spec, rotor_radius_m=float(dt.rotor.radius_m),
                               rotor_speed_rpm=rotor_rpm,
                               n_blades=int(dt.rotor.blades) if dt.rotor.blades else 3)
    if not (wind_fs_hz > 0):
        raise field_error("wind_fs_hz", "must be positive", wind_fs_hz)
    f_top = max(f_mesh.values()) * kept_harmonics
    if f_top >= fs_hz / 2.0:
        warnings.warn(f"mesh harmonics up to {f_top:.4g} Hz lie above the output Nyquist "
                      f"frequency {fs_hz / 2:.4g} Hz: removed by the anti-alias filter and "
                      "marked below_nyquist=False in the ground truth", SimulationWarning,
                      stacklevel=2)

    # ---------------------------------------------------------------- mean model, modes
    M, K = model.M, model.K
    C = model.C.copy()
    damping_note = model.damping_source
    if damping_hz is not None:
        from cmtools.dynamics import rayleigh_coefficients

        f1, f2 = (float(v) for v in damping_hz)
        if not (0 < f1 < f2):
            raise field_error("damping_hz", "must be two increasing positive frequencies (Hz)",
                              damping_hz)
        zeta = dt.damping.ratio if dt.damping is not None else 0.05
        a_r, b_r = rayleigh_coefficients(zeta, f1, f2)
        C = a_r * M + b_r * K
        damping_note = f"rayleigh {zeta:g} at {f1:g} and {f2:g} Hz"
    n = M.shape[0]
    w2, vecs = scipy.linalg.eigh(K, M)
    f_all = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    rigid = f_all < 1e-6 * f_all.max()
    natural = f_all[~rigid]
    i_rot = [i for i, c in enumerate(model.dof_components) if c == "rotor"
             and model.dof_kinds[i] == "rotation"]
    i_gen = [i for i, c in enumerate(model.dof_components) if c == "generator"
             and model.dof_kinds[i] == "rotation"]
    if not i_rot:
        raise InputError(f"drivetrain {dt.name!r}: the simulation needs a rotor rotation DOF")
    i_rot = i_rot[0]
    ratios = None
    if rigid.sum() == 1:
        phi = vecs[:, np.nonzero(rigid)[0][0]]            # M-normalised by eigh
        ratios = phi / phi[i_rot]
        # the mass-proportional part of Rayleigh damping would damp the rigid-body rotation
        # like a dashpot to ground; remove the rigid mode's damping (elastic modes unchanged)
        Mphi = M @ phi
        C = C - (phi @ C @ phi) * np.outer(Mphi, Mphi)

    # ---------------------------------------------------------------- meshes
    tv_meshes, mesh_info, planet_angle = [], [], {}
    st_by = {f"stage{k}": s for k, s in enumerate(dt.stages, start=1)}
    for s in meshes_sp:
        u = s.line_of_action
        stage = f"stage{s.stage}"
        if mesh_waveform == "constant":
            wave = MeshStiffness(mean_n_m=s.stiffness, kind="constant")
        else:
            wave = rectangular_mesh_stiffness(s.stiffness, s.contact_ratio, stiffness_ratio)
            if mesh_waveform == "fourier":
                wave = wave.truncated(fourier_harmonics)
        delay = 0.0
        st = st_by[stage]
        if getattr(st, "type", "") == "planetary":
            angles = np.radians(np.asarray(st.planet_angles_deg, float)) if \
                st.planet_angles_deg else st.planets
            gs, gr = planet_mesh_phases(st.sun, st.ring, angles)
            i = _planet_index(s.name)
            delay = float(gs[i] if "sun" in s.name else gr[i])
            # psi_p only matters where the mesh force acts on a member that translates in
            # the fixed frame (a floating sun); lumped planets move in the carrier frame
            floats = any(u[k] != 0.0 and model.dof_kinds[k] != "rotation"
                         and not model.dof_components[k].endswith("planets")
                         for k in range(len(u)))
            planet_angle[s.name] = (float(np.atleast_1d(angles)[i]) if np.ndim(angles) else
                                    2 * np.pi * i / int(angles)) if floats else None
        tv_meshes.append(TimeVaryingMesh(vector=u, stiffness=wave, frequency_hz=f_mesh[stage],
                                         delay_cycles=delay, name=s.name))
        member, dof, rb = _member_dof(model, s, u)
        mesh_info.append(dict(name=s.name, stage=stage, frequency_hz=f_mesh[stage],
                              delay_cycles=delay, contact_ratio=s.contact_ratio,
                              mean_stiffness_n_per_m=s.stiffness, waveform=wave.kind,
                              torque_about=member, base_radius_m=rb))

    # ---------------------------------------------------------------- wind and loads
    n_w = int(math.ceil(duration_s * wind_fs_hz)) + 2
    t_w = np.arange(n_w) / wind_fs_hz
    w = wind_speed(spec, t_w, int(seed))
    aero = aero_torque(w.speed, rotor_rpm, radius_m=spec.rotor_radius_m, pitch_deg=pitch_deg,
                       air_density_kg_m3=air_density_kg_m3, cp=cp)
    T_R = aero.torque_n_m
    B = np.zeros((n, 3))
    G = np.zeros((n_w, 3))
    B[i_rot, 0] = 1.0
    G[:, 0] = T_R
    G[:, 2] = w.speed                               # recorded only (zero load vector)
    gear_ratio = None
    if i_gen and ratios is not None:
        ig = i_gen[0]
        gear_ratio = float(ratios[ig])
        if generator == "proportional":
            B[ig, 0] = -1.0 / gear_ratio            # T_G = T_R / G against the rotation
        else:
            B[ig, 1] = 1.0
            G[:, 1] = -T_R[0] / gear_ratio
            w_gen = abs(gear_ratio) * 2 * np.pi * rotor_rpm / 60.0
            C[ig, ig] += (abs(T_R[0] / gear_ratio)) / (rated_slip * w_gen)
    # static equilibrium at t = 0 (rigid mode removed, M-orthogonally)
    f0 = B @ G[0]
    x0 = np.linalg.lstsq(K, f0, rcond=None)[0]
    for j in np.nonzero(rigid)[0]:
        ph = vecs[:, j]
        x0 = x0 - ph * (ph @ M @ x0)
    signs = []
    for tm in tv_meshes:
        d = tm.vector @ x0
        signs.append(1.0 if d >= 0 else -1.0)

    # ---------------------------------------------------------------- outputs
    outs, quantities = [], []

    def add(out, quantity):
        outs.append(out)
        quantities.append(quantity)

    for i, (lab, comp, kind) in enumerate(zip(model.dofs, model.dof_components, model.dof_kinds)):
        if kind == "rotation":
            add(Output.of(f"{comp}/angular_acceleration", "acceleration", i), "angular_acceleration")
        else:
            axis = lab.rsplit(".", 1)[1]
            add(Output.of(f"{comp}/acceleration/{axis}", "acceleration", i), "acceleration")
    speed_rows = []
    if ratios is not None:
        for i, (comp, kind) in enumerate(zip(model.dof_components, model.dof_kinds)):
            if kind == "rotation" and abs(ratios[i]) > 1e-9:
                sgn = 1.0 if ratios[i] > 0 else -1.0
                add(Output.of(f"{comp}/speed", "velocity", i, sgn * 60 / (2 * np.pi)), "speed")
                speed_rows.append((len(outs) - 1, abs(ratios[i]) * rotor_rpm))
    for j, (tm, info) in enumerate(zip(tv_meshes, mesh_info)):
        add(Output.of(f"{info['name']}/internal_torque", "mesh_force", j,
                      signs[j] * info["base_radius_m"]), "internal_torque")
        add(Output.of(f"{info['name']}/transmission_error", "mesh_deflection", j, signs[j]),
            "transmission_error")
    gshaft = [s for s in model.springs if s.kind in ("shaft", "coupling")
              and "generator" in s.between]
    if gshaft:
        p = gshaft[0].pattern[:, 0] * gshaft[0].stiffness
        sg = 1.0 if p @ x0 >= 0 else -1.0
        add(Output.combination("generator/torque", "displacement", sg * p), "torque")
    add(Output.of("wind/wind_speed", "load", 2), "wind_speed")
    add(Output.of("rotor/torque", "load", 0), "torque")

    # ---------------------------------------------------------------- time step, run
    exc = [f * h for f in f_mesh.values() for h in range(1, kept_harmonics + 1)]
    choice = propose_time_step(natural, exc, fs_out_hz=fs_hz, period_error=period_error)
    if dt_s is not None:
        ratio_f = 1.0 / (dt_s * fs_hz)
        dec = int(round(ratio_f))
        if dec < 1 or abs(ratio_f - dec) > 1e-9 * dec:
            raise field_error("dt_s", f"must divide the output period 1/{fs_hz:g} s", dt_s)
        h = 1.0 / (dec * fs_hz)
    else:
        dec, h = choice.decimation, choice.dt_s
    n_out = int(round(duration_s * fs_hz))
    res = integrate(M, C, K, dt_s=h, n_steps=n_out * dec, meshes=tv_meshes, load_vectors=B,
                    load_samples=G, load_fs_hz=wind_fs_hz, outputs=outs, x0=x0,
                    decimate=dec, engine=engine, progress=progress)
    data = res.data
    for col, nominal in speed_rows:
        data[:, col] += nominal
    channels = [Channel(o.name, data[:, k].copy(), quantity=q)
                for k, (o, q) in enumerate(zip(outs, quantities))]

    # ---------------------------------------------------------------- truth, metadata
    nyq = fs_hz / 2.0
    stage_amp, pair_amp, mesh_lines = {}, {}, []
    for stage in stages:
        n_h = max(10, int(math.ceil(nyq / f_mesh[stage])) + 1)
        # harmonics up to twice Nyquist, up to Nyquist plus the highest harmonic the step
        # resolves (f_top) and up to the intermodulation order: products such as
        # 22 f_2 - 3 f_3, 36 f_1 - 6 f_2 or 49 f_1 - 3 f_3 (255.24 Hz, next to a 255.1 Hz
        # mode at fs = 1 kHz) fall below Nyquist although their factors do not
        n_im = max(n_h, INTERMOD_ORDER, int(math.ceil(2 * nyq / f_mesh[stage])) + 1,
                   int(math.ceil((nyq + f_top) / f_mesh[stage])) + 1)
        net, own = _net_harmonic_amplitudes(
            [(tm.stiffness, inf, planet_angle.get(inf["name"]))
             for tm, inf in zip(tv_meshes, mesh_info) if inf["stage"] == stage],
            n_im, lumped=(planets == "lumped"))
        stage_amp[stage] = np.maximum(net, own)
        pair_amp[stage] = (_with_self_products(stage_amp[stage]) if np.array_equal(net, own)
                           else stage_amp[stage])   # one mesh: no planet phasing to respect
        for hh in range(1, n_h + 1):
            if hh > 10 and hh * f_mesh[stage] >= nyq:
                break
            if own[hh - 1] <= 0:
                continue
            note = "relative amplitude of the net stiffness excitation"
            if net[hh - 1] < MIN_RELATIVE_AMPLITUDE <= own[hh - 1]:
                note = (f"cancelled by planet mesh phasing in the body coordinates; each planet "
                        f"mesh's own internal torque carries it (relative {own[hh - 1]:.3f})")
            elif own[hh - 1] < MIN_RELATIVE_AMPLITUDE:
                note = "(nearly) absent from the stiffness waveform"
            mesh_lines.append(dict(stage=stage, frequency_hz=f_mesh[stage], harmonic=int(hh),
                                   amplitude=float(net[hh - 1]), own=float(own[hh - 1]),
                                   note=note))
    intermod = intermodulation_lines({s: f_mesh[s] for s in stages}, stage_amp, max_hz=nyq,
                                     pair_amplitudes=pair_amp,
                                     order=INTERMOD_ORDER) if len(stages) > 1 else []
    decimator = StreamingDecimator(1.0 / h, dec) if dec > 1 else None
    # load modulation: lobes of each stage's transmitted (internal) torque transient
    modulation = {}
    for stage in stages:
        k = next((j for j, o in enumerate(outs) if o.name.startswith(stage + ".")
                  and o.name.endswith("/internal_torque")), None)
        if k is not None:
            modulation[stage] = modulation_offsets(data[:, k], fs_hz, duration_s)
    gust_in = (spec.gust_amplitude_m_s > 0 and spec.gust_start_s < duration_s)
    truth = ground_truth_table(mesh_lines=mesh_lines,
                               rotor_np_hz=spec.omega_r_rad_s / (2 * np.pi)
                               if spec.turbulence_intensity > 0 else 0.0,
                               n_blades=spec.n_blades, gust_hz=spec.gust_frequency_hz,
                               gust_in_record=gust_in, natural_hz=natural, fs_hz=fs_hz,
                               passband_hz=res.passband_hz, intermodulation=intermod,
                               modulation=modulation,
                               resolution_hz=1.0 / duration_s,
                               output_gain=decimator.response if decimator is not None else None)
    metadata = dict(
        source="simulated", drivetrain=dt_name if isinstance(drivetrain, str) else dt.name,
        speed_rpm=float(speed_rpm), seed=int(seed),
        simulator=dict(
            model=model.name, n_dof=n, dofs=list(model.dofs), planets=planets,
            damping=damping_note, generator=generator, gear_ratio_signed=gear_ratio,
            rated_slip=rated_slip if generator == "slip" else None,
            mesh_waveform=mesh_waveform, stiffness_ratio=stiffness_ratio,
            fourier_harmonics=fourier_harmonics if mesh_waveform == "fourier" else None,
            meshes=mesh_info, cp=cp if isinstance(cp, str) else type(cp).__name__,
            air_density_kg_m3=air_density_kg_m3, pitch_deg=pitch_deg,
            wind=spec.to_dict(), wind_fs_hz=wind_fs_hz,
            aero_torque_clipped_samples=int(aero.clipped.sum()),
            dt_s=h, fs_internal_hz=1.0 / h, decimation=dec,
            governing_frequency_hz=choice.governing_frequency_hz,
            period_error=period_error, kept_harmonics=kept_harmonics,
            anti_alias="zero-phase multi-stage Kaiser FIR, 100 dB",
            passband_hz=res.passband_hz, engine=res.engine, steps=res.n_steps),
        kinematics=frame_rows(table), provenance=provenance())
    return Record(channels, fs_hz, metadata=metadata, ground_truth=truth)
