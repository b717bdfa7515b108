"""Load columns of the broadband excitation (see :mod:`cmtools.simulation.excitation`)."""

from __future__ import annotations

import math

import numpy as np

from cmtools.simulation import excitation as _exc


def mesh_teeth(dt, mesh_name: str, stage_no: int):
    """Tooth numbers ``(Z_a, Z_b)`` of a mesh's two members and the planet index (or None)."""
    st = dt.stages[stage_no - 1]
    if getattr(st, "type", "") == "planetary":
        import re

        m = re.search(r"planet(\d+)$", mesh_name)
        p = int(m.group(1)) - 1 if m else 0
        big = st.ring if "ring" in mesh_name else st.sun
        return (int(big), int(st.planet)), p
    return (int(st.gear), int(st.pinion)), None


def planet_angles_rad(st) -> np.ndarray:
    """Planet positions of a planetary stage on the carrier, rad (planet 1 at 0)."""
    if st.planet_angles_deg:
        return np.radians(np.asarray(st.planet_angles_deg, float))
    return 2 * np.pi * np.arange(int(st.planets)) / int(st.planets)


def mesh_phase(t_s, info, angle_fn=None) -> np.ndarray:
    """Mesh phase in cycles at the instants ``t_s``: ``f_mesh t - delay``, or with a speed
    profile ``cycles_per_rev * angle_fn(t) - delay`` (``angle_fn``: rotor revolutions)."""
    if angle_fn is not None:
        return info["cycles_per_rev"] * angle_fn(t_s) - info["delay_cycles"]
    return info["frequency_hz"] * t_s - info["delay_cycles"]


def tooth_te(excitation, seed, j, dt, info, stage_no, t_s, angle_fn=None):
    """Pitch + profile TE of mesh ``j`` at ``t_s`` (m) and its description."""
    (za, zb), planet = mesh_teeth(dt, info["name"], stage_no)
    offsets = (0, 0)
    if planet is not None:
        ang = planet_angles_rad(dt.stages[stage_no - 1])[planet]
        offsets = (int(round(za * ang / (2 * np.pi))) % za, 0)
    rng_p = _exc.rng_for(seed, _exc.STREAM_PITCH, j)
    rng_f = _exc.rng_for(seed, _exc.STREAM_PROFILE, j)
    sp, sf = excitation.pitch_deviation_rms_m, excitation.profile_deviation_rms_m
    pitch = (rng_p.normal(0.0, sp, za) if sp > 0 else np.zeros(za),
             rng_p.normal(0.0, sp, zb) if sp > 0 else np.zeros(zb))
    prof = ((rng_f.normal(0.0, sf, za), rng_f.normal(0.0, sf, zb)) if sf > 0 else None)
    e = _exc.tooth_transmission_error(mesh_phase(t_s, info, angle_fn), (za, zb), pitch, prof,
                                      offsets)
    desc = dict(mesh=info["name"], teeth=[za, zb], offsets=list(offsets),
                hunting_cycles=int(math.lcm(za, zb)),
                hunting_frequency_hz=info["frequency_hz"] / math.lcm(za, zb))
    return e, desc


def broadband_loads(excitation, B, G, wind_fs_hz, fs_hz, duration_s, seed, model, dt,
                    tv_meshes, mesh_info, fault_te=None, angle_fn=None):
    """Loads at the load rate: resampled wind columns + one TE column per mesh + bearing noise.

    ``fault_te(t_s) -> {mesh index: e}`` adds the tooth faults' TE. Every mesh gets its TE
    column whatever the levels (a fault of severity 0 then changes no bit).
    Returns ``(B, G, load_fs_hz, te_info, fault_rows)``.
    """
    fs_l = _exc.load_rate_hz(fs_hz, wind_fs_hz)
    up = int(round(fs_l / wind_fs_hz))
    if excitation.wind_interpolation == "bandlimited":
        # an all-zero column (the generator column of T_G = T_R / G) resamples to exact
        # zeros: skip its FFT (0.14 s of CPU per column for a 20 s record at 25.6 kHz)
        G = np.stack([_exc.bandlimited_resample(G[:, i], up) if G[:, i].any() else
                      np.zeros(up * (G.shape[0] - 1) + 1) for i in range(G.shape[1])], axis=1)
    else:
        tw = np.arange(G.shape[0]) / wind_fs_hz
        tl = np.arange(up * (G.shape[0] - 1) + 1) / fs_l
        G = np.stack([np.interp(tl, tw, G[:, i]) for i in range(G.shape[1])], axis=1)
    n_l = int(math.ceil(duration_s * fs_l)) + 2
    G = np.ascontiguousarray(G[:n_l])
    n_l = G.shape[0]
    t_l = np.arange(n_l) / fs_l
    cols_b, cols_g, te_info = [], [], []
    extra, fault_rows = (fault_te(t_l) if fault_te is not None else ({}, []))
    if True:
        for j, (tm, info) in enumerate(zip(tv_meshes, mesh_info)):
            stage_no = int(info["stage"][5:])
            e = np.zeros(n_l)
            desc = dict(mesh=info["name"])
            if excitation.pitch_deviation_rms_m > 0 or excitation.profile_deviation_rms_m > 0:
                e_t, desc = tooth_te(excitation, seed, j, dt, info, stage_no, t_l, angle_fn)
                e = e + e_t
            if excitation.te_noise_rms_m > 0:
                e = e + _exc.rng_for(seed, _exc.STREAM_TE_NOISE, j).normal(
                    0.0, excitation.te_noise_rms_m, n_l)
            desc["rms_m"] = float(np.sqrt(np.mean(e**2)))
            if j in extra:
                e = e + extra[j]
            te_info.append(desc)
            cols_b.append(tm.stiffness.mean_n_m * np.asarray(tm.vector, float))
            cols_g.append(e)
    if excitation.bearing_noise_rms_n > 0:
        k = 0
        for s in model.springs:
            if s.kind != "bearing":
                continue
            for c in range(s.pattern.shape[1]):
                vec = s.pattern[:, c]
                i = int(np.argmax(np.abs(vec)))
                if model.dof_kinds[i] == "rotation":
                    continue
                u = np.zeros(B.shape[0])
                u[i] = 1.0
                cols_b.append(u)
                cols_g.append(_exc.rng_for(seed, _exc.STREAM_BEARING, k).normal(
                    0.0, excitation.bearing_noise_rms_n, n_l))
                k += 1
    if cols_b:
        B = np.hstack([B, np.array(cols_b).T])
        # one row-major array filled column by column (np.hstack of the transposed stack
        # made three copies of the ~1e6 x 11 samples of a 20 s record at 25.6 kHz)
        full = np.empty((n_l, G.shape[1] + len(cols_g)))
        full[:, :G.shape[1]] = G
        for i, col in enumerate(cols_g):
            full[:, G.shape[1] + i] = col
        G = full
    return B, np.ascontiguousarray(G), fs_l, te_info, fault_rows
