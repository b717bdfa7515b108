"""Bearing defect families of identify (private): the envelope path's band and lines, one
slip factor per family, and the per-bearing result table."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
from scipy.stats import binom

_HARM = re.compile(r"\.(\d+)[xp]$")

#: relative tolerance of a bearing family's lines once its slip factor is fitted (the slip
#: varies with load over a record; the family support test uses the same 0.2 %)
FAMILY_SLIP_TOLERANCE = 0.002
#: rolling slip lowers a defect family's frequencies by at most this (1-2 % is typical)
MAX_ROLLING_SLIP = 0.02
#: speed uncertainty allowed on top of the slip when a family's factor is fitted
SLIP_SPEED_UNCERTAINTY = 0.005


def _fit_slips(fpk, lines, lf, tol, resolution_hz, bins, speed_tolerance, weight=None):
    """One slip factor per bearing defect family (``de.bpfi``: its 1x-3x, and its sidebands
    ``f_c c +- k f_shaft``): the factor ``c`` within ``[1 - MAX_ROLLING_SLIP - u, 1 + u]``
    (``u = min(speed_tolerance, SLIP_SPEED_UNCERTAINTY)``: slip only lowers them) that puts the
    most of the family's harmonics within ``hypot(bins * res, FAMILY_SLIP_TOLERANCE * f)``
    of a peak (among factors placing as many, the one whose nearest peaks have the largest
    summed ``weight``, the peaks' SNR: a jittered impact train leaves weak side peaks around
    each harmonic, and the family is where its strong lines are); with at least two, the
    family's lines move to ``c f`` and take that tolerance. Returns the line frequencies and
    tolerances (Hz) to match against."""
    lf_m, tol_m = lf.copy(), tol.copy()
    kinds = lines["kind"].to_numpy()
    if fpk.size < 2 or not np.any(kinds == "bearing"):
        return lf_m, tol_m
    names = lines["name"].astype(str).to_numpy()
    index = {n: j for j, n in enumerate(names)}
    carriers = lines["carrier"].to_numpy() if "carrier" in lines else np.full(len(names), None)
    mods = lines["modulation"].to_numpy() if "modulation" in lines else np.full(len(names), None)
    orders = lines["order"].to_numpy() if "order" in lines else np.full(len(names), None)
    fam = np.array([_HARM.sub("", n) if k == "bearing" else None for n, k in zip(names, kinds)],
                   dtype=object)

    def tight(f):
        return np.hypot(bins * resolution_hz, FAMILY_SLIP_TOLERANCE * f)

    for F in pd.unique(fam[fam != None]):  # noqa: E711  (object array)
        idx = np.flatnonzero(fam == F)
        cands = [fp / lf[j] for j in idx for fp in fpk[np.abs(fpk - lf[j]) <= tol[j]]]
        best_n, best_w, best_c = 0, 0.0, None
        u = min(speed_tolerance, SLIP_SPEED_UNCERTAINTY)
        w_pk = np.ones(fpk.size) if weight is None else np.asarray(weight, float)
        for c in cands:
            if not 1.0 - MAX_ROLLING_SLIP - u <= c <= 1.0 + u:
                continue
            n, w = 0, 0.0
            for j in idx:
                d = np.abs(fpk - c * lf[j])
                k = int(np.argmin(d))
                if d[k] <= tight(c * lf[j]):
                    n, w = n + 1, w + float(w_pk[k])
            if n > best_n or (n == best_n and w > best_w) or (
                    n == best_n and w == best_w and best_c is not None
                    and abs(c - 1) < abs(best_c - 1)):
                best_n, best_w, best_c = n, w, c
        if best_n < 2:
            continue
        pairs = [(fpk[np.argmin(np.abs(fpk - best_c * lf[j]))], lf[j]) for j in idx
                 if np.any(np.abs(fpk - best_c * lf[j]) <= tight(best_c * lf[j]))]
        c = float(np.sum([p * f for p, f in pairs]) / np.sum([f * f for _, f in pairs]))
        lf_m[idx] = c * lf[idx]
        tol_m[idx] = tight(lf_m[idx])
        members = set(names[idx])
        for j in np.flatnonzero((kinds == "sideband") & np.isin(carriers.astype(str), list(members))):
            jc, jm = index.get(str(carriers[j])), index.get(str(mods[j]))
            if jc is None or jm is None or orders[j] is None or pd.isna(orders[j]):
                continue
            lf_m[j] = c * lf[jc] + float(orders[j]) * lf[jm]
            tol_m[j] = np.hypot(tight(lf_m[j]), tol[jm] * abs(float(orders[j])))
    return lf_m, tol_m


#: a bearing defect family is claimed only when chance explains it with at most this
#: probability, over every defect family of the drivetrain tested (see
#: :func:`family_chance`)
BEARING_CHANCE_MAX = 0.01


def family_chance(table: pd.DataFrame, lines: pd.DataFrame, peak_snr, band_hz, resolution_hz,
                  bins: float) -> dict:
    """Chance probability of each bearing defect family the matcher explained (family-wise:
    over all the drivetrain's defect families).

    A family is its 1x-3x harmonics at one fitted slip factor. Under chance the envelope
    spectrum's peaks lie anywhere in the searched band: with ``n`` peaks at least as strong
    (SNR) as the family's weakest matched harmonic, ``k`` of its harmonics matched, and
    windows covering the fraction ``q`` of the band (``2 hypot(bins res, 0.2 % f)`` per
    harmonic), the chance of ``k`` or more of those peaks in the windows at one slip factor
    is ``binom.sf(k - 1, n, q)``; the slip search (2.5 % of the fundamental, in steps of one
    window) multiplies it, and so does the number of defect families tested. A real defect
    puts its harmonics among the strongest peaks (``n`` small); coincidences with a dense
    gearbox envelope spectrum (mesh-harmonic differences) sit among weak ones. Returns
    ``{family: probability}``.
    """
    ex = table[table["explained"].astype(bool) & (table["kind"] == "bearing")]
    if not len(ex):
        return {}
    snr = np.asarray(peak_snr, float)
    lo, hi = float(band_hz[0]), float(band_hz[1])
    width = max(hi - lo, 1e-12)
    bl = lines[lines["kind"] == "bearing"]
    keys = np.array([_HARM.sub("", str(n)) for n in bl["name"]], dtype=object)
    n_families = max(len(pd.unique(keys)), 1)
    out = {}
    for fam, g in ex.groupby("family"):
        k = int(g["harmonic"].nunique())
        n = int(np.count_nonzero(snr >= float(g["snr"].min())))
        ratio = float(np.median(g["frequency_hz"].to_numpy(float)
                                / g["line_frequency_hz"].to_numpy(float)))
        mine = bl[keys == str(fam)]
        f = ratio * mine["frequency_hz"].to_numpy(float)
        f = f[(f >= lo) & (f <= hi)]
        win = 2.0 * np.hypot(bins * resolution_hz, FAMILY_SLIP_TOLERANCE * f)
        q = min(1.0, float(win.sum()) / width)
        f1 = float(f.min()) if f.size else float(g["line_frequency_hz"].min())
        w1 = 2.0 * float(np.hypot(bins * resolution_hz, FAMILY_SLIP_TOLERANCE * f1))
        trials = max(1.0, (MAX_ROLLING_SLIP + 2 * SLIP_SPEED_UNCERTAINTY) * f1 / w1)
        p = float(binom.sf(k - 1, max(n, k), q))
        out[str(fam)] = min(1.0, p * trials * n_families)
    return out


#: the envelope band must carry a defect family up to this harmonic (plus a shaft sideband)
ENVELOPE_HARMONICS = 3
#: the kurtogram of identify's envelope path analyses at most this many central samples
#: (2^18: 10.2 s at 25.6 kHz, 21.8 s at 12 kHz, hundreds of impacts of any race defect; the
#: same kurtogram levels as any longer record); on a 60 s channel at 25.6 kHz the whole
#: record's kurtogram took 3.5 s of the 4.5 s bearing path. CWRU and MFPT results unchanged
#: (2^17 moved the band of the 48 kHz healthy CWRU record and lost its motor.1x line)
KURTOGRAM_MAX_SAMPLES = 1 << 18
#: identify searches the plain envelope spectrum: the squared one (an option of
#: envelope_spectrum) made cross-family claims on real records (fe.bpfi and de.ftf next to
#: the CWRU drive-end outer-race fault, test.bpfo on an MFPT inner-race record)
SQUARED_ENVELOPE = False


def _defect_band_hz(lines: pd.DataFrame) -> float:
    """Narrowest envelope band that carries the highest race defect line (BPFO/BPFI 1x, else
    any bearing line) up to :data:`ENVELOPE_HARMONICS` plus one shaft 1x sideband, Hz."""
    bl = lines[lines["kind"] == "bearing"]
    race = bl[bl["name"].str.contains(r"\.bpf[oi]$", regex=True)]["frequency_hz"]
    f_def = float(race.max()) if len(race) else float(bl["frequency_hz"].max())
    sh = lines[lines["kind"].isin(["shaft", "rotor"]) & (lines["harmonic"] == 1)]["frequency_hz"]
    return ENVELOPE_HARMONICS * f_def + (float(sh.max()) if len(sh) else 0.0)


def _envelope_lines(lines: pd.DataFrame) -> pd.DataFrame:
    """The lines an envelope spectrum can hold: bearing defect families, shaft and rotor
    orders, and the sidebands of bearing lines (no mesh, planet or gear sideband lines)."""
    kinds = lines["kind"]
    bearing_names = set(lines.loc[kinds == "bearing", "name"])
    keep = kinds.isin(["bearing", "shaft", "rotor"]) | (
        (kinds == "sideband") & lines["carrier"].isin(bearing_names))
    return lines[keep].reset_index(drop=True)


def bearing_families(table: pd.DataFrame, lines: pd.DataFrame) -> pd.DataFrame:
    """Per bearing defect family (``de.bpfi`` ...) with an explained line: the harmonics and
    sidebands explained, their frequencies, the best confidence and the family's slip (mean
    relative shortfall of its peaks under the nominal lines: one rolling slip per family,
    fitted by the matcher within the speed tolerance, 2 %).

    Returns
    -------
    pandas.DataFrame
        ``bearing, defect, family, harmonics, sidebands, frequency_hz, confidence, slip``.
    """
    cols = ["bearing", "defect", "family", "harmonics", "sidebands", "frequency_hz", "confidence",
            "slip"]
    ex = table[table["explained"]] if len(table) else table
    if not len(ex):
        return pd.DataFrame(columns=cols)
    rows = []
    b = ex[ex["kind"] == "bearing"]
    sb = ex[ex["kind"] == "sideband"]
    for fam, g in b.groupby("family"):
        fam = str(fam)
        mine = sb[sb["family"] == fam]
        nominal = g["match"].map(dict(zip(lines["name"], lines["frequency_hz"]))).to_numpy(float)
        rel = (g["frequency_hz"].to_numpy(float) - nominal) / nominal
        bearing, _, defect = fam.rpartition(".")
        rows.append({"bearing": bearing, "defect": defect, "family": fam,
                     "harmonics": sorted(int(h) for h in g["harmonic"]),
                     "sidebands": sorted(str(m) for m in mine["match"]),
                     "frequency_hz": g.sort_values("harmonic")["frequency_hz"].round(4).tolist(),
                     "confidence": float(g["confidence"].max()),
                     "slip": float(-np.mean(rel))})
    return pd.DataFrame(rows, columns=cols)
