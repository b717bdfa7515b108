"""Peak identification for the report (private): peaks matched to the kinematic table.

Used when :mod:`cmtools.analysis` offers no ``identify`` function; the rules are written out
here so that the report states exactly what it did.

A peak is *matched* when a kinematic line lies within the tolerance
``max(tolerance_bins * resolution_hz, tolerance_rel * f)`` of it (the nearest line wins; on
a tie the kind listed first in :data:`cmtools.kinematics.KIND_ORDER`). An unmatched peak is a
*natural-frequency candidate* when it lies within ``natural_tolerance_rel`` of a natural
frequency given to the report, or when its half-power width is resolvably wider than the
window's main lobe (a damped resonance rather than a line); otherwise it is *unexplained*.

The confidence of a peak is a logistic function of its signal-to-floor ratio in dB,
``1 / (1 + exp(-(snr_db - 20) / 3))``: 0.5 at 20 dB (10x the local median floor), 0.88 at
26 dB, 0.12 at 14 dB.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from cmtools.kinematics import KIND_ORDER

__all__ = ["confidence_from_snr", "match_peaks", "from_identification", "rematch",
           "match_combinations",
           "compare_ground_truth",
           "PEAK_COLUMNS"]

#: columns of the identified-frequency table
PEAK_COLUMNS = ["channel", "frequency_hz", "amplitude", "unit", "snr_db", "confidence",
                "detection_confidence", "match_confidence", "category", "match_name",
                "match_kind", "match_harmonic", "match_frequency_hz", "error_hz",
                "tolerance_hz", "also_matches", "natural_frequency_hz", "damping_ratio",
                "source"]

CATEGORIES = ("matched", "natural_candidate", "unexplained")


def confidence_from_snr(snr) -> np.ndarray:
    """Detection confidence (0-1) from the linear signal-to-floor ratio (see module doc)."""
    snr_db = 20.0 * np.log10(np.maximum(np.asarray(snr, dtype=float), 1e-12))
    return 1.0 / (1.0 + np.exp(-(snr_db - 20.0) / 3.0))


def match_peaks(peaks_frame: pd.DataFrame, table: pd.DataFrame, *, channel: str, unit: str,
                resolution_hz: float, tolerance_bins: float, tolerance_rel: float,
                natural_frequencies_hz=(), natural_tolerance_rel: float = 0.03) -> pd.DataFrame:
    """Match the peaks of one spectrum against the kinematic table.

    Parameters
    ----------
    peaks_frame : pandas.DataFrame
        ``Peaks.to_frame()``: frequency_hz, amplitude, snr, damping_ratio.
    table : pandas.DataFrame
        Kinematic frequency table at one speed (``frequency_table``).
    channel, unit : str
        Channel name and amplitude unit, copied into every row.
    resolution_hz : float
        Spectrum resolution, Hz.
    tolerance_bins, tolerance_rel : float
        Matching tolerance: ``max(tolerance_bins * resolution_hz, tolerance_rel * f)``.
    natural_frequencies_hz : sequence of float
        Natural frequencies (Hz) that explain an unmatched peak.
    natural_tolerance_rel : float
        Relative tolerance for the natural-frequency match.

    Returns
    -------
    pandas.DataFrame
        Columns :data:`PEAK_COLUMNS`, sorted by frequency.
    """
    kind_rank = {k: i for i, k in enumerate(KIND_ORDER)}
    lines = table[table["frequency_hz"] > 0].copy()
    lines["_rank"] = lines["kind"].map(kind_rank).fillna(len(kind_rank))
    lf = lines["frequency_hz"].to_numpy(float)
    nat = np.asarray(list(natural_frequencies_hz), dtype=float)
    rows = []
    for p in peaks_frame.itertuples(index=False):
        f = float(p.frequency_hz)
        tol = max(tolerance_bins * resolution_hz, tolerance_rel * f)
        err = np.abs(lf - f)
        near = np.flatnonzero(err <= tol)
        det = float(confidence_from_snr(p.snr))
        row = {"channel": channel, "frequency_hz": f, "amplitude": float(p.amplitude),
               "unit": unit, "snr_db": float(20 * np.log10(max(float(p.snr), 1e-12))),
               "confidence": det, "detection_confidence": det, "match_confidence": None,
               "source": "peak", "category": "unexplained",
               "match_name": None, "match_kind": None, "match_harmonic": None,
               "match_frequency_hz": None, "error_hz": None, "tolerance_hz": tol,
               "also_matches": None, "natural_frequency_hz": None,
               "damping_ratio": None if not np.isfinite(p.damping_ratio) else float(p.damping_ratio)}
        if near.size:
            cand = lines.iloc[near].assign(_err=err[near])
            cand = cand.sort_values(["_err", "_rank"], kind="stable")
            best = cand.iloc[0]
            row.update(category="matched", match_name=str(best["name"]),
                       match_kind=str(best["kind"]), match_harmonic=float(best["harmonic"]),
                       match_frequency_hz=float(best["frequency_hz"]),
                       error_hz=f - float(best["frequency_hz"]))
            others = [str(n) for n in cand["name"].iloc[1:4]]
            row["also_matches"] = ", ".join(others) if others else None
        else:
            if nat.size:
                j = int(np.argmin(np.abs(nat - f)))
                if abs(nat[j] - f) <= natural_tolerance_rel * nat[j]:
                    row.update(category="natural_candidate", natural_frequency_hz=float(nat[j]),
                               error_hz=f - float(nat[j]))
            if row["category"] == "unexplained" and row["damping_ratio"] is not None:
                row["category"] = "natural_candidate"
        rows.append(row)
    out = pd.DataFrame(rows, columns=PEAK_COLUMNS)
    return out.sort_values("frequency_hz", kind="stable").reset_index(drop=True)


def _near_natural(f, nat, rel):
    if not nat.size:
        return None
    j = int(np.argmin(np.abs(nat - f)))
    return float(nat[j]) if abs(nat[j] - f) <= rel * nat[j] else None


def from_identification(res, *, channel: str, unit: str, natural_frequencies_hz=(),
                        natural_tolerance_rel: float = 0.03) -> pd.DataFrame:
    """The identified-frequency table from a :class:`cmtools.analysis.identify` result.

    A peak the identification explains (its match confidence at or above the reporting
    threshold) is ``matched`` with ``confidence`` = the match confidence. Any other peak
    is ``natural_candidate`` when it lies within ``natural_tolerance_rel`` of a given natural
    frequency or is a broad (not tone-like) peak, else ``unexplained``; its ``confidence``
    is the detection confidence (:func:`confidence_from_snr`), and a weak match is kept in
    ``also_matches`` as tentative. The identification's broad-peak natural-frequency
    candidates (smoothed Welch spectrum) are added as rows with ``source="broad_peak"``.
    """
    nat = np.asarray(list(natural_frequencies_hz), dtype=float)
    rows = []
    for p in res.peaks.itertuples(index=False):
        f = float(p.frequency_hz)
        det = float(confidence_from_snr(p.snr))
        mc = None if p.confidence is None or not np.isfinite(p.confidence) else float(p.confidence)
        damping = None if p.damping_ratio is None or not np.isfinite(p.damping_ratio) \
            else float(p.damping_ratio)
        row = {"channel": channel, "frequency_hz": f, "amplitude": float(p.amplitude),
               "unit": unit, "snr_db": float(20 * np.log10(max(float(p.snr), 1e-12))),
               "confidence": det, "detection_confidence": det, "match_confidence": mc,
               "category": "unexplained", "match_name": None, "match_kind": None,
               "match_harmonic": None, "match_frequency_hz": None, "error_hz": None,
               "tolerance_hz": float(p.tolerance_hz) if np.isfinite(p.tolerance_hz)
               else 2.0 * float(res.spectrum.resolution_hz), "also_matches": None,
               "natural_frequency_hz": None, "damping_ratio": damping, "source": "peak"}
        has_match = isinstance(p.match, str) and p.match
        if has_match and bool(p.explained):
            row.update(category="matched", confidence=mc, match_name=str(p.match),
                       match_kind=str(p.kind), match_harmonic=float(p.harmonic),
                       match_frequency_hz=float(p.line_frequency_hz), error_hz=float(p.error_hz))
        else:
            if has_match:
                row["also_matches"] = f"tentative: {p.match} (match confidence {mc:.2f})"
            fn = _near_natural(f, nat, natural_tolerance_rel)
            if fn is not None:
                row.update(category="natural_candidate", natural_frequency_hz=fn, error_hz=f - fn)
            elif not bool(getattr(p, "tone_like", True)) and damping is not None:
                row["category"] = "natural_candidate"
        rows.append(row)
    nfc = getattr(res, "natural_frequency_candidates", None)
    if nfc is not None and len(nfc):
        for c in nfc.itertuples(index=False):
            f = float(c.frequency_hz)
            det = float(confidence_from_snr(c.snr))
            fn = _near_natural(f, nat, natural_tolerance_rel)
            bw = float(c.half_power_bandwidth_hz) if np.isfinite(c.half_power_bandwidth_hz) \
                else res.spectrum.resolution_hz
            rows.append({"channel": channel, "frequency_hz": f, "amplitude": None, "unit": unit,
                         "snr_db": float(20 * np.log10(max(float(c.snr), 1e-12))),
                         "confidence": det, "detection_confidence": det, "match_confidence": None,
                         "category": "natural_candidate", "match_name": None, "match_kind": None,
                         "match_harmonic": None, "match_frequency_hz": None,
                         "error_hz": None if fn is None else f - fn, "tolerance_hz": bw,
                         "also_matches": None, "natural_frequency_hz": fn,
                         "damping_ratio": float(c.damping_ratio)
                         if np.isfinite(c.damping_ratio) else None, "source": "broad_peak"})
    out = pd.DataFrame(rows, columns=PEAK_COLUMNS)
    return out.sort_values("frequency_hz", kind="stable").reset_index(drop=True)


def rematch(ident: pd.DataFrame, table: pd.DataFrame, *, resolution_hz: float,
            tolerance_bins: float, tolerance_rel: float, threshold: float = 0.0) -> pd.DataFrame:
    """Give unexplained peaks a second chance against the report's own kinematic table.

    The report's table may hold lines the identification did not search (mesh harmonics up
    to Nyquist, sidebands of every harmonic). A peak within
    ``max(tolerance_bins * resolution_hz, tolerance_rel * f)`` of such a line becomes
    ``matched``, with ``match_confidence = exp(-2 (error / tolerance)^2)`` and
    ``confidence = detection_confidence * match_confidence``; ``also_matches`` says so.
    A match whose confidence stays below ``threshold`` is only noted as tentative.
    """
    out = ident.copy()
    lines = table[table["frequency_hz"] > 0]
    lf = lines["frequency_hz"].to_numpy(float)
    kind_rank = {k: i for i, k in enumerate(KIND_ORDER)}
    for i, row in out.iterrows():
        if row["category"] != "unexplained" or row["source"] != "peak" or not lf.size:
            continue
        f = float(row["frequency_hz"])
        tol = max(tolerance_bins * resolution_hz, tolerance_rel * f)
        err = np.abs(lf - f)
        near = np.flatnonzero(err <= tol)
        if not near.size:
            continue
        order = sorted(near, key=lambda j: (err[j], kind_rank.get(lines["kind"].iloc[j], 9)))
        best = lines.iloc[order[0]]
        mc = float(np.exp(-2.0 * (err[order[0]] / tol) ** 2))
        if float(row["detection_confidence"]) * mc < threshold:
            out.loc[i, "also_matches"] = (f"tentative: {best['name']} (report table, match "
                                          f"confidence {mc:.2f})")
            continue
        out.loc[i, ["category", "match_name", "match_kind", "match_harmonic",
                    "match_frequency_hz", "error_hz", "tolerance_hz", "match_confidence",
                    "confidence", "also_matches"]] = [
            "matched", str(best["name"]), str(best["kind"]), float(best["harmonic"]),
            float(best["frequency_hz"]), f - float(best["frequency_hz"]), tol, mc,
            float(row["detection_confidence"]) * mc, "matched in the report's kinematic table"]
    return out


#: kinds of line whose peaks may combine (sum and difference frequencies)
_COMBINING = ("rotor", "shaft", "mesh", "planet")


def match_combinations(ident: pd.DataFrame, table: pd.DataFrame, *, resolution_hz: float,
                       threshold: float, tolerance_bins: float = 0.2,
                       tolerance_rel: float = 1e-4) -> pd.DataFrame:
    """Explain unexplained peaks as sum or difference frequencies of explained lines.

    Gear meshes with time-varying stiffness modulate each other: a peak at ``a + b`` or
    ``|a - b|``, where ``a`` and ``b`` are confidently matched peaks of the same channel
    (measured frequencies; lines of kind rotor, shaft, mesh, planet, not sidebands) or slow
    kinematic lines (rotor nP, shaft 1X, planet lines, as modulators ``b`` even without a
    peak), is ``matched`` with ``match_kind="combination"`` and ``match_name`` such as
    ``stage1.mesh.4x+stage2.mesh.1x``. The tolerance is tight,
    ``max(tolerance_bins * resolution_hz, tolerance_rel * f)`` (0.2 bin): peak frequencies
    are read to a small fraction of a bin. With many lines a chance hit is possible; the
    row says ``combination`` so the reader can judge.
    """
    out = ident.copy()
    thr = float(threshold)
    good = out[(out["category"] == "matched") & (out["confidence"] >= thr)
               & out["match_kind"].isin(_COMBINING)]
    names = list(good["match_name"])
    freqs = list(good["frequency_hz"].astype(float))
    slow = table[(table["frequency_hz"] > 0) & (
        table["kind"].isin(["rotor", "planet"])
        | ((table["kind"] == "shaft") & (table["harmonic"] == 1)))]
    slow = slow[~slow["name"].str.contains("hunting|assembly", regex=True)]
    mod_names = names + list(slow["name"])
    mod_freqs = np.asarray(freqs + list(slow["frequency_hz"].astype(float)))
    if not freqs:
        return out
    a = np.asarray(freqs)
    sums = a[:, None] + mod_freqs[None, :]
    diffs = np.abs(a[:, None] - mod_freqs[None, :])
    for i, row in out.iterrows():
        if row["category"] != "unexplained" or row["source"] != "peak":
            continue
        f = float(row["frequency_hz"])
        tol = max(tolerance_bins * resolution_hz, tolerance_rel * f)
        best = None
        for grid, sign in ((sums, "+"), (diffs, "-")):
            err = np.abs(grid - f)
            j = np.unravel_index(int(np.argmin(err)), err.shape)
            if err[j] <= tol and (best is None or err[j] < best[0]) and mod_freqs[j[1]] > 0 \
                    and not (sign == "-" and j[0] == j[1]):
                best = (float(err[j]), j, sign, float(grid[j]))
        if best is None:
            continue
        e, (ia, ib), sign, fc = best
        mc = float(np.exp(-2.0 * (e / tol) ** 2))
        conf = float(row["detection_confidence"]) * mc
        if conf < thr:
            continue
        label = (f"{names[ia]}{sign}{mod_names[ib]}" if sign == "+" or a[ia] >= mod_freqs[ib]
                 else f"{mod_names[ib]}-{names[ia]}")
        out.loc[i, ["category", "match_name", "match_kind", "match_harmonic",
                    "match_frequency_hz", "error_hz", "tolerance_hz", "match_confidence",
                    "confidence", "also_matches"]] = [
            "matched", label, "combination", None, fc, f - fc, tol, mc, conf,
            "sum/difference of two explained lines"]
    return out


def compare_ground_truth(ground_truth: pd.DataFrame, identified: pd.DataFrame, *,
                         resolution_hz: float, tolerance_bins: float,
                         tolerance_rel: float) -> pd.DataFrame:
    """For each ground-truth line: detected or not, the peak that found it, and the error.

    Parameters
    ----------
    ground_truth : pandas.DataFrame
        The record's ground truth (name, kind, frequency_hz, below_nyquist, ...). Lines with
        an ``amplitude`` of 0 or ``excited`` False are listed as not excited. With a
        ``channel`` column, a line is looked for in that channel (when it was analysed).
    identified : pandas.DataFrame
        The identified-frequency table (all channels).
    resolution_hz : float
        Finest spectrum resolution used, Hz.
    tolerance_bins, tolerance_rel : float
        As for :func:`match_peaks`.

    Returns
    -------
    pandas.DataFrame
        name, kind, frequency_hz, below_nyquist, excited, found, detected_frequency_hz,
        error_hz, amplitude, channel.
    """
    gt = ground_truth.reset_index(drop=True)
    excited = np.ones(len(gt), dtype=bool)
    if "excited" in gt.columns:
        excited &= gt["excited"].fillna(True).astype(bool).to_numpy()
    if "amplitude" in gt.columns:
        amp = pd.to_numeric(gt["amplitude"], errors="coerce").to_numpy(float)
        excited &= ~(np.isfinite(amp) & (amp == 0))
    pf = identified["frequency_hz"].to_numpy(float) if len(identified) else np.zeros(0)
    rows = []
    for i, g in gt.iterrows():
        f = float(g["frequency_hz"])
        below = bool(g["below_nyquist"])
        tol = max(tolerance_bins * resolution_hz, tolerance_rel * f)
        row = {"name": str(g["name"]), "kind": str(g["kind"]), "frequency_hz": f,
               "below_nyquist": below, "excited": bool(excited[i]), "found": False,
               "detected_frequency_hz": None, "error_hz": None, "amplitude": None,
               "channel": None}
        if below and pf.size:
            ok = np.abs(pf - f) <= tol
            ch = g.get("channel") if "channel" in gt.columns else None
            if isinstance(ch, str) and (identified["channel"] == ch).any():
                ok &= (identified["channel"] == ch).to_numpy()   # the channel it was put in
            near = np.flatnonzero(ok)
            if near.size:
                sub = identified.iloc[near]
                best = sub.loc[sub["amplitude"].astype(float).fillna(-np.inf).idxmax()]
                row.update(found=True, detected_frequency_hz=float(best["frequency_hz"]),
                           error_hz=float(best["frequency_hz"]) - f,
                           amplitude=None if pd.isna(best["amplitude"]) else float(best["amplitude"]),
                           channel=str(best["channel"]))
        rows.append(row)
    return pd.DataFrame(rows, columns=["name", "kind", "frequency_hz", "below_nyquist",
                                       "excited", "found", "detected_frequency_hz", "error_hz",
                                       "amplitude", "channel"])
