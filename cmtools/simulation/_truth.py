"""Ground-truth table of a simulated record: the lines the simulation actually excites.

Families (every line below the output Nyquist frequency; mesh harmonics up to 10x are also
listed above it, marked ``below_nyquist=False``). Each row says its kind, its source (why)
and a relative ``amplitude``:

``mesh``
    Every harmonic ``h f_i`` of stage ``i``'s mesh frequency that the stiffness waveform
    carries (a rectangular wave carries all of them, ``|k_h| / |k_1| = |sin(pi h d)| /
    (h |sin(pi d)|)``, ``d = eps - 1``). *Planet mesh phasing* (Parker & Lin): planet meshes
    acting on planets lumped in phase add up with their phases ``delta_p``; harmonic ``h``
    drives the bodies with ``|sum_p exp(-2 pi i h delta_p)| / N_p`` (torsion) or, on a
    floating sun, ``|sum_p exp(-2 pi i h delta_p +- i psi_p)| / N_p`` (translation).
    ``amplitude`` is that net value; a harmonic it cancels (below
    :data:`MIN_RELATIVE_AMPLITUDE`) is ``excited=False`` although each planet mesh's own
    internal torque carries it (the note says so).
``intermodulation``
    Combination tones of the stage meshes: the meshes are time-varying stiffnesses of one
    coupled system, so the response at ``h_i f_i`` is multiplied again by ``k_j(t)``
    (parametric excitation). Second order: ``h_i f_i +- h_j f_j`` for every pair of excited
    harmonics of two stages (any harmonic the waveform carries, also above Nyquist);
    third order: ``h_1 f_1 +- h_2 f_2 +- h_3 f_3`` up to total order :data:`INTERMOD_ORDER`
    (44: a 60 s record of ``srikanth2016`` shows products such as ``12 f_1 + f_2 + f_3`` =
    712.757 Hz, ``6 f_3 - 12 f_2`` = 953.087 Hz and ``33 f_1 - f_2 - f_3`` = 421.243 Hz, found
    within 0.3 mHz; going from order 32 to 44 takes the demo's unexplained confident peaks
    from 10 to 3 of 2601 while the chance that a random frequency falls on a line rises
    from 17 % to 21 %).
    Named like ``stage1.mesh.2x+stage3.mesh.1x`` or ``stage3.mesh.4x-stage2.mesh.5x``;
    ``amplitude`` is the product of the factors' relative amplitudes.
``gust``, ``rotor``, ``natural``
    The 1 - cos gust (``wind.gust``) and the lobes of the torque transient themselves
    (``load.lobeK``, carried by the torque channels), rotor nP of the rotational sampling
    filter, the elastic natural frequencies of the mean model.

Not listed, because the model cannot produce them: sidebands at the carrier rotation or
planet-spin frequency (the model is written in a fixed frame with constant lines of action
and constant planet mesh phases: nothing in it rotates with the carrier, so no
transfer-path or phasing modulation at the carrier frequency), and shaft-order lines (no
eccentricity or tooth error). Intermodulation products that fall on shaft orders (e.g.
``4 f_2 - f_3 = 2 f_shaft2``) are listed as intermodulation. Nor the load-modulation skirts
of the lines: a mesh force carries the torque it transmits, so every line has the windowed
spectrum of ``T(t) / mean(T)`` around it (the report tests its skirt peaks against that
spectrum itself, :mod:`cmtools.report._skirt`). Listing the skirt's lobes as sideband lines
(as this table did) tripled it, and with it the chance that a random frequency matches a
line at a quarter bin (22 % against 7 % without them on a 60 s record).

``excited`` is False for a line the model excites too weakly (relative amplitude below
:data:`MIN_RELATIVE_AMPLITUDE`) or that the output anti-alias filter removes (relative
amplitude times the filter's gain below :data:`MIN_OUTPUT_LEVEL_DB` for mesh harmonics,
:data:`MIN_PRODUCT_OUTPUT_LEVEL_DB` for products, in the transition band just
below Nyquist); ``note`` says which. Deterministic: the table depends only on the
model, the settings and the simulated torque.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd

__all__ = ["ground_truth_table", "INTERMOD_ORDER",
           "MIN_RELATIVE_AMPLITUDE", "MIN_OUTPUT_LEVEL_DB", "MIN_PRODUCT_OUTPUT_LEVEL_DB",
           "intermodulation_lines", "modulation_offsets"]

TRUTH_COLUMNS = ["name", "kind", "frequency_hz", "below_nyquist", "in_passband", "excited",
                 "source", "harmonic", "amplitude", "note"]

#: highest total order sum |h_i| of the intermodulation lines listed
INTERMOD_ORDER = 44
#: relative excitation amplitude (to the stage's fundamental) below which a line is not excited
MIN_RELATIVE_AMPLITUDE = 0.01
#: relative amplitude x output anti-alias filter gain below which a line is not in the record
#: (dB re the stage fundamental's excitation)
MIN_OUTPUT_LEVEL_DB = -60.0
#: the same for products, whose ``amplitude`` (a product of relative stiffness
#: amplitudes) under-predicts the response: 6 f_3 - 12 f_2 = 953.09 Hz is predicted at -50 dB
#: re the fundamental (-66 dB after the filter) and found 51 dB under the strongest line of
#: the stage-2 internal torque
MIN_PRODUCT_OUTPUT_LEVEL_DB = -80.0


def _combo_name(parts):
    """``[(stage, h), ...]`` (h signed, first positive) -> ``stage1.mesh.2x-stage3.mesh.1x``."""
    out = ""
    for k, (stage, h) in enumerate(parts):
        sign = "-" if h < 0 else ("+" if k else "")
        out += f"{sign}{stage}.mesh.{abs(h)}x"
    return out


def intermodulation_lines(stage_hz: dict, stage_amplitudes: dict, *, max_hz: float,
                          order: int = INTERMOD_ORDER,
                          min_amplitude: float = MIN_RELATIVE_AMPLITUDE,
                          pair_amplitudes: dict | None = None) -> list:
    """Combination tones of two or three stages' mesh harmonics (see module notes).

    Two stages: ``h_i f_i +- h_j f_j`` for every pair of excited harmonics (second order in
    the stiffness variations: one harmonic of each mesh, any order the waveform carries).
    Three stages: ``h_1 f_1 +- h_2 f_2 +- h_3 f_3`` up to total order ``order`` (third order).

    Parameters
    ----------
    stage_hz : dict
        ``{"stage1": f1, ...}``, mesh fundamentals, Hz.
    stage_amplitudes : dict
        ``{"stage1": array}``, relative amplitude of harmonic ``h`` at index ``h - 1``
        (every harmonic the table lists, also above Nyquist).
    max_hz : float
        Highest frequency listed, Hz.
    order : int
        Highest total order ``sum |h_i|`` of the three-stage products.
    pair_amplitudes : dict, optional
        Amplitudes for the two-stage products instead of ``stage_amplitudes`` (the
        simulator adds a stage's second-order self-products there).

    Returns
    -------
    list of dict
        ``name, frequency_hz, harmonic (total order), amplitude, note`` per line, by frequency.
    """
    stages = list(stage_hz)
    rows = {}

    pair = pair_amplitudes or stage_amplitudes

    def excited(s, table=stage_amplitudes):
        a = np.asarray(table[s], float)
        return [h for h in range(1, len(a) + 1) if a[h - 1] >= min_amplitude]

    def add(combo, hs, n_st):
        f = sum(h * stage_hz[s] for h, s in zip(hs, combo))
        if f < 0:                             # -f is the same line
            f, hs = -f, tuple(-h for h in hs)
        if not (1e-9 < f < max_hz):
            return
        table = pair if n_st == 2 else stage_amplitudes
        amps = [float(table[s][abs(h) - 1]) for h, s in zip(hs, combo)]
        parts = sorted(zip(combo, hs), key=lambda p: (p[1] < 0, p[0]))
        key = round(f, 9)
        if key not in rows:
            o = int(sum(abs(h) for h in hs))
            rows[key] = dict(name=_combo_name(parts), frequency_hz=float(f), harmonic=o,
                             amplitude=float(np.prod(amps)),
                             note=f"order {o}, {n_st} meshes")

    for a, b in itertools.combinations(stages, 2):
        for ha in excited(a, pair):
            for hb in excited(b, pair):
                for sign in (1, -1):
                    add((a, b), (ha, sign * hb), 2)
    for combo in itertools.combinations(stages, 3):
        ex = [[h for h in excited(s) if h <= order] for s in combo]
        for hs in itertools.product(*ex):
            if sum(hs) > order:
                continue
            for s2, s3 in itertools.product((1, -1), repeat=2):
                add(combo, (hs[0], s2 * hs[1], s3 * hs[2]), 3)
    return [rows[k] for k in sorted(rows)]


def modulation_offsets(load, fs_hz: float, duration_s: float, *, max_offset_hz: float = 2.0,
                       min_level_db: float = -70.0) -> list:
    """Lobes of the load modulation: ``[(frequency_hz, level_db)]``, level re the mean.

    The mesh forces carry the transmitted torque, so every mesh line is amplitude-modulated
    by the aerodynamic torque ``T(t) / mean(T)``, and the torque channels carry ``T(t)``
    itself. The ramp and 1 - cos gust inside the record make that modulation a transient;
    a Hann-windowed spectrum of the record (the report's window) shows it as lobes at fixed
    offsets (about 0.51, 0.87, 1.1-1.3 Hz ... for the 2.5-7.5 s gust of a 10 s record).
    Returned: the local maxima of ``|FFT(hann * T / mean T)|`` (16 x zero padding, parabolic
    interpolation in dB) above ``1 / duration`` up to ``max_offset_hz``, at least
    ``min_level_db``.
    """
    x = np.asarray(load, float)
    n = min(len(x), int(round(duration_s * fs_hz)))
    x = x[:n]
    if n < 8 or not np.all(np.isfinite(x)) or np.mean(x) == 0:
        return []
    w = np.hanning(n)
    nfft = 16 * n
    spec = np.abs(np.fft.rfft(w * x / np.mean(x), nfft))
    spec /= spec[0]
    f = np.fft.rfftfreq(nfft, 1.0 / fs_hz)
    out = []
    for k in range(1, len(f) - 1):
        if f[k] > max_offset_hz:
            break
        if f[k] > 1.0 / duration_s and spec[k] >= spec[k - 1] and spec[k] > spec[k + 1]:
            a, b, c = (20 * np.log10(max(v, 1e-300)) for v in spec[k - 1:k + 2])
            den = a - 2 * b + c
            p = 0.5 * (a - c) / den if den != 0 else 0.0    # parabolic peak, bins
            lev = b - 0.25 * (a - c) * p
            if lev >= min_level_db:
                out.append((float(f[k] + p * (f[1] - f[0])), float(lev)))
    return out


def ground_truth_table(*, mesh_lines, rotor_np_hz, n_blades, gust_hz, gust_in_record,
                       natural_hz, fs_hz, passband_hz, intermodulation=(),
                       modulation=(), output_gain=None, resolution_hz=0.0) -> pd.DataFrame:
    """Rows for mesh harmonics, intermodulation, rotor nP, the gust and the natural frequencies.

    Parameters
    ----------
    mesh_lines : list of dict
        ``{"stage": "stage2", "frequency_hz": f, "harmonic": h, "amplitude": rel, "note": s}``
        for every harmonic the stiffness waveform carries (``frequency_hz`` is the stage's
        fundamental, Hz; ``amplitude`` relative to the fundamental).
    rotor_np_hz : float
        Rotational-sampling frequency N * rotor speed, Hz.
    n_blades : int
        N (names the line ``rotor.<N>p``).
    gust_hz : float
        1/(Ts - Ti), Hz (0: no gust).
    gust_in_record : bool
        Whether the gust happens inside the record.
    natural_hz : array_like
        Elastic natural frequencies of the mean model, Hz.
    fs_hz, passband_hz : float
        Output sample rate and upper edge of the anti-alias filter's flat band, Hz.
    intermodulation : list of dict
        Rows of :func:`intermodulation_lines`.
    modulation : dict or list
        ``{stage: [(offset_hz, level_db)]}`` (:func:`modulation_offsets` of the stage's
        transmitted torque) or one list for all: the lobes of the torque transient, listed
        once each as kind ``gust`` (``load.lobeK``).
    resolution_hz : float
        1 / record length, Hz: lobes of the stages within a hundredth of it are one lobe.
    output_gain : callable, optional
        ``output_gain(frequency_hz) -> gain`` of the output anti-alias filter (linear).
    """
    rows = []
    for ln in mesh_lines:
        h = int(ln["harmonic"])
        amp = float(ln["amplitude"])
        rows.append(dict(name=f"{ln['stage']}.mesh.{h}x", kind="mesh",
                         frequency_hz=float(ln["frequency_hz"]) * h,
                         excited=amp >= MIN_RELATIVE_AMPLITUDE,
                         _level=max(amp, float(ln.get("own", amp))),
                         source="time-varying mesh stiffness", harmonic=h, amplitude=amp,
                         note=ln.get("note") or "relative amplitude of the stiffness harmonic"))
    for ln in intermodulation:
        rows.append(dict(name=ln["name"], kind="intermodulation",
                         frequency_hz=float(ln["frequency_hz"]), excited=True,
                         source="parametric coupling of the time-varying mesh stiffnesses",
                         _level=float(ln["amplitude"]),
                         harmonic=int(ln["harmonic"]), amplitude=float(ln["amplitude"]),
                         note=ln["note"]))
    if not isinstance(modulation, dict):
        modulation = {"": list(modulation)}
    # one row per lobe: the stages' torques share the transient, so their lobes coincide
    # (to well inside a hundredth of a bin); the strongest member gives offset and level
    groups = []
    same = 0.01 * resolution_hz if resolution_hz > 0 else 1e-9
    for off, st, lev in sorted((o, st, v) for st in modulation for o, v in modulation[st]):
        if groups and off - groups[-1][0][0] <= same:
            groups[-1].append((off, st, lev))
        else:
            groups.append([(off, st, lev)])
    for k, members in enumerate(groups, start=1):
        off, _, lev = max(members, key=lambda m: m[2])
        who = ", ".join(sorted(st for _, st, _ in members if st)) or "the"
        rows.append(dict(name=f"load.lobe{k}", kind="gust", frequency_hz=float(off),
                         excited=True,
                         source="transmitted torque: wind ramp and gust inside the record",
                         harmonic=k, amplitude=10 ** (lev / 20), _level=1.0,
                         note=f"lobe of the {who} torque transient, up to {lev:.0f} dB re "
                              "the mean (Hann window over the record)"))
    if rotor_np_hz > 0:
        rows.append(dict(name=f"rotor.{n_blades}p", kind="rotor", frequency_hz=rotor_np_hz,
                         excited=True, source="rotational sampling filter H2", harmonic=n_blades,
                         amplitude=math.nan, note="turbulence amplified around N x rotor speed"))
    if gust_hz > 0:
        rows.append(dict(name="wind.gust", kind="gust", frequency_hz=gust_hz,
                         excited=bool(gust_in_record), source="1 - cos gust (seed 003 eq 3)",
                         harmonic=1, amplitude=math.nan,
                         note="" if gust_in_record else "gust outside the record"))
    for i, f in enumerate(np.asarray(natural_hz, float), start=1):
        rows.append(dict(name=f"mode{i}", kind="natural", frequency_hz=float(f), excited=True,
                         source="natural frequency of the mean model", harmonic=1,
                         amplitude=math.nan, note=""))
    df = pd.DataFrame(rows)
    df["below_nyquist"] = df["frequency_hz"] < fs_hz / 2.0
    df["in_passband"] = df["frequency_hz"] <= passband_hz
    if output_gain is not None:
        lines = df["kind"].isin(["mesh", "intermodulation"]) & df["below_nyquist"] \
            & ~df["in_passband"]
        if lines.any():
            g_db = 20 * np.log10(np.maximum(np.asarray(
                output_gain(df.loc[lines, "frequency_hz"].to_numpy(float)), float), 1e-300))
            for idx, g in zip(df.index[lines], g_db):
                a = float(df.at[idx, "_level"])
                level = g + 20 * np.log10(max(a, 1e-300))
                floor_db = MIN_OUTPUT_LEVEL_DB if df.at[idx, "kind"] == "mesh" \
                    else MIN_PRODUCT_OUTPUT_LEVEL_DB
                if level < floor_db and df.at[idx, "excited"]:
                    df.at[idx, "excited"] = False
                    df.at[idx, "note"] = (f"removed by the output anti-alias filter "
                                          f"(gain {g:.0f} dB, {level:.0f} dB re the fundamental)")
    return df[TRUTH_COLUMNS]
