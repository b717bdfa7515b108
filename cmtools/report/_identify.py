"""Peak tables of the report (private): :func:`cmtools.analysis.identify` results as rows.

The report has one matcher, :func:`cmtools.analysis.identify` (kinematic lines, their
harmonic and combination families, load-modulation skirts against the record's own load
channel); this module only turns its result into the report's identified-frequency table
(:func:`from_identification`): a peak is ``matched`` exactly when identify explains it, with
identify's name and confidence. An unmatched peak is a *natural-frequency candidate* when it
lies within ``natural_tolerance_rel`` of a natural frequency (given to the report) or is a
broad, damped peak; otherwise it is *unexplained*. Sums and differences of explained lines
that identify lists (``Identification.combinations``) are noted on the peak as tentative.

A simulated record's ground truth only scores: :func:`name_ground_truth` notes each peak's
ground-truth line (``ground_truth_name``) without changing any category, name or confidence,
:func:`compare_ground_truth` lists the lines found and :func:`score_identification` gives
precision, recall and the chance rate.

The detection confidence of a peak is a logistic function of its signal-to-floor ratio in
dB, ``1 / (1 + exp(-(snr_db - 20) / 3))``: 0.5 at 20 dB (10x the local median floor), 0.88
at 26 dB, 0.12 at 14 dB.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

__all__ = ["confidence_from_snr", "from_identification", "note_combinations",
           "add_note", "ground_truth_coverage", "length_for_coverage", "note_unresolved",
           "name_ground_truth", "score_identification", "compare_ground_truth", "PEAK_COLUMNS"]

#: columns of the identified-frequency table
PEAK_COLUMNS = ["channel", "frequency_hz", "amplitude", "unit", "snr_db", "confidence",
                "detection_confidence", "match_confidence", "category", "explained", "match",
                "kind", "harmonic", "line_frequency_hz", "error_hz",
                "tolerance_hz", "also_matches", "natural_frequency_hz", "damping_ratio",
                "source"]

CATEGORIES = ("matched", "natural_candidate", "unexplained")

def confidence_from_snr(snr) -> np.ndarray:
    """Detection confidence (0-1) from the linear signal-to-floor ratio (see module doc)."""
    snr_db = 20.0 * np.log10(np.maximum(np.asarray(snr, dtype=float), 1e-12))
    return 1.0 / (1.0 + np.exp(-(snr_db - 20.0) / 3.0))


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
               "category": "unexplained", "explained": False, "match": None, "kind": None,
               "harmonic": None, "line_frequency_hz": None, "error_hz": None,
               "tolerance_hz": float(p.tolerance_hz) if np.isfinite(p.tolerance_hz)
               else 2.0 * float(res.spectrum.resolution_hz), "also_matches": None,
               "natural_frequency_hz": None, "damping_ratio": damping, "source": "peak"}
        has_match = isinstance(p.match, str) and p.match
        if has_match and bool(p.explained):
            row.update(category="matched", explained=True, confidence=mc, match=str(p.match),
                       kind=str(p.kind),
                       harmonic=None if p.harmonic is None or pd.isna(p.harmonic)
                       else int(p.harmonic),
                       line_frequency_hz=float(p.line_frequency_hz), error_hz=float(p.error_hz))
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
                         "category": "natural_candidate", "explained": False, "match": None,
                         "kind": None, "harmonic": None, "line_frequency_hz": None,
                         "error_hz": None if fn is None else f - fn, "tolerance_hz": bw,
                         "also_matches": None, "natural_frequency_hz": fn,
                         "damping_ratio": float(c.damping_ratio)
                         if np.isfinite(c.damping_ratio) else None, "source": "broad_peak"})
    out = pd.DataFrame(rows, columns=PEAK_COLUMNS)
    return out.sort_values("frequency_hz", kind="stable").reset_index(drop=True)


#: ground-truth kinds that are no line at an exact frequency (damped resonances)
_GT_BROAD_KINDS = ("natural",)


def add_note(table: pd.DataFrame, i, note: str, *, first: bool = True) -> None:
    """Put ``note`` into row ``i``'s ``also_matches``, before (``first``) or after the notes
    already there (``"; "`` between), in place."""
    prev = table.at[i, "also_matches"]
    if isinstance(prev, str):
        note = f"{note}; {prev}" if first else f"{prev}; {note}"
    table.at[i, "also_matches"] = note


def note_combinations(ident: pd.DataFrame, combinations: pd.DataFrame) -> pd.DataFrame:
    """Note identify's sum/difference products (``Identification.combinations``) on the
    unexplained peaks they fit, as tentative (``also_matches``); categories are unchanged."""
    out = ident.copy()
    if combinations is None or not len(combinations) or not len(out):
        return out
    pf = out["frequency_hz"].to_numpy(float)
    for c in combinations.itertuples(index=False):
        i = int(np.argmin(np.abs(pf - float(c.frequency_hz))))
        if abs(pf[i] - float(c.frequency_hz)) > 1e-9 * max(1.0, pf[i]) \
                or out.at[i, "category"] == "matched":
            continue
        add_note(out, i, f"combination (identify, tentative): {c.a}{c.operation}{c.b} "
                         f"at {float(c.combination_hz):.4f} Hz", first=False)
    return out


def _in_record(gt: pd.DataFrame) -> pd.Series:
    """Ground-truth rows below Nyquist and excited (when the table says)."""
    use = (gt["below_nyquist"].astype(bool) if "below_nyquist" in gt.columns
           else pd.Series(True, index=gt.index))
    if "excited" in gt.columns:
        use &= gt["excited"].fillna(True).astype(bool)
    return use


def _truth_lines(gt: pd.DataFrame) -> pd.DataFrame:
    """The ground truth's lines in the record (every kind but natural), by frequency."""
    return gt[_in_record(gt) & ~gt["kind"].isin(_GT_BROAD_KINDS)].sort_values("frequency_hz")


def _coverage(f_sorted: np.ndarray, tolerance_hz: float, f_max_hz: float) -> float:
    if not f_sorted.size or f_max_hz <= 0:
        return 0.0
    lo = np.clip(f_sorted - tolerance_hz, 0.0, f_max_hz)
    hi = np.clip(f_sorted + tolerance_hz, 0.0, f_max_hz)
    covered, end = 0.0, 0.0
    for a, b in zip(lo, hi):
        a = max(a, end)
        if b > a:
            covered += b - a
            end = b
    return covered / f_max_hz


def ground_truth_coverage(ground_truth: pd.DataFrame, *, tolerance_hz: float,
                          f_max_hz: float) -> float:
    """Fraction of 0 .. ``f_max_hz`` within ``tolerance_hz`` of a ground-truth line (every
    excited kind but natural, below Nyquist): the chance that a frequency picked at random
    is "explained" by the ground truth at that tolerance."""
    return _coverage(_truth_lines(ground_truth)["frequency_hz"].to_numpy(float),
                     tolerance_hz, f_max_hz)


def length_for_coverage(ground_truth: pd.DataFrame, *, tolerance_bins: float,
                        f_max_hz: float, coverage: float) -> float:
    """Record length (s) from which a tolerance of ``tolerance_bins`` bins of 1/T covers at
    most ``coverage`` of 0 .. ``f_max_hz`` (:func:`ground_truth_coverage`; bisection on T)."""
    f = _truth_lines(ground_truth)["frequency_hz"].to_numpy(float)
    lo, hi = 1e-3, 1e6
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        if _coverage(f, tolerance_bins / mid, f_max_hz) > coverage:
            lo = mid
        else:
            hi = mid
    return hi


#: Hann window: two lines closer than this many resolution bins show as one peak
UNRESOLVED_BINS = 2.0


def note_unresolved(ident: pd.DataFrame, ground_truth: pd.DataFrame | None, *,
                    resolution_hz: float) -> None:
    """Note on each unexplained peak that sits between two ground-truth lines closer than
    :data:`UNRESOLVED_BINS` (the window cannot separate them, so the peak's frequency is
    neither's) which record length would separate them, in place. The peak stays
    unexplained: a pair of lines a bin apart reproduces a tone anywhere between them."""
    if ground_truth is None or not len(ground_truth) or not len(ident):
        return
    lines = _truth_lines(ground_truth)
    f = lines["frequency_hz"].to_numpy(float)
    names = lines["name"].astype(str).to_numpy()
    todo = ident.index[(ident["category"] == "unexplained") & ident["ground_truth_name"].isna()]
    for i in todo:
        fp = float(ident.at[i, "frequency_hz"])
        j = int(np.searchsorted(f, fp))
        if j == 0 or j == f.size:
            continue
        sep = f[j] - f[j - 1]
        if sep >= UNRESOLVED_BINS * resolution_hz:
            continue
        note = (f"unresolved: ground-truth lines {names[j - 1]} ({f[j - 1]:.4f} Hz) and "
                f"{names[j]} ({f[j]:.4f} Hz) are {sep / resolution_hz:.2f} bins apart around "
                f"it (the window separates {UNRESOLVED_BINS:g}); a record of at least "
                f"{UNRESOLVED_BINS / sep:.0f} s would")
        add_note(ident, i, note)


def name_ground_truth(ident: pd.DataFrame, ground_truth: pd.DataFrame | None, *,
                      resolution_hz: float, line_tolerance_bins: float,
                      natural_tolerance_rel: float) -> pd.DataFrame:
    """Put each peak's ground-truth line into ``ground_truth_name``, for scoring only.

    ``ground_truth_name`` is the nearest excited line below Nyquist within
    ``line_tolerance_bins * resolution_hz`` (every kind but ``natural``), or, for a damped
    peak, a natural frequency within ``natural_tolerance_rel``. No category, name or
    confidence changes: the ground truth scores the identification, it never labels a peak.
    Without a ground truth the column is None throughout.
    """
    out = ident.copy()
    out["ground_truth_name"] = None
    if ground_truth is None or not len(ground_truth) or not len(out):
        return out
    gt = ground_truth
    use = _in_record(gt)
    lines = gt[use & ~gt["kind"].isin(_GT_BROAD_KINDS)]
    nat = gt[use & (gt["kind"] == "natural")]
    lf, nf = lines["frequency_hz"].to_numpy(float), nat["frequency_hz"].to_numpy(float)
    tol = float(line_tolerance_bins) * float(resolution_hz)
    for i in range(len(out)):
        f = float(out.at[i, "frequency_hz"])
        if lf.size:
            j = int(np.argmin(np.abs(lf - f)))
            if abs(lf[j] - f) <= tol:
                out.at[i, "ground_truth_name"] = str(lines["name"].iloc[j])
                continue
        damping = out.at[i, "damping_ratio"]
        if nf.size and damping is not None and np.isfinite(float(damping)):
            j = int(np.argmin(np.abs(nf - f)))
            if abs(nf[j] - f) <= natural_tolerance_rel * nf[j]:
                out.at[i, "ground_truth_name"] = str(nat["name"].iloc[j])
    return out


def family_lines(ground_truth: pd.DataFrame, *, f_max_hz: float) -> np.ndarray:
    """The ground truth's lines and the families they predict, sorted (Hz): every line in
    the record plus the sums and differences ``|f_a +- f_b|`` of every two mesh lines (a
    parametrically excited gear pair multiplies its stiffness harmonics, so their products
    are what the inputs predict), within 0 .. ``f_max_hz``."""
    lines = _truth_lines(ground_truth)
    f = lines["frequency_hz"].to_numpy(float)
    mesh = np.unique(lines.loc[lines["kind"] == "mesh", "frequency_hz"].to_numpy(float))
    prods = np.abs(np.concatenate([(mesh[:, None] + mesh[None, :]).ravel(),
                                   (mesh[:, None] - mesh[None, :]).ravel()]))
    allf = np.unique(np.concatenate([f, prods]))
    return allf[(allf > 0) & (allf <= f_max_hz)]


def score_identification(identified: pd.DataFrame, compared: pd.DataFrame, *,
                         chance_rate: float, threshold: float, families=None,
                         tolerance_hz: float | None = None, f_max_hz: float | None = None
                         ) -> dict:
    """Precision, recall and chance rate of the identification against a ground truth.

    - ``precision``: of the explained peaks (``category`` matched, confidence at or above
      ``threshold``) that claim a line (``line_claims``: every kind but ``load``; the
      ground truth lists no load-modulation skirt, ``load_explained`` counts those), the
      fraction with a ground-truth line (``ground_truth_name``);
    - ``recall``: of the excited ground-truth lines below Nyquist of the input kinds
      (:data:`INPUT_KINDS`: the mesh stiffness harmonics, rotor and shaft lines the
      simulator is driven by), the fraction found by an explained peak
      (:func:`compare_ground_truth`'s ``found``, restricted to explained peaks);
      ``recall_all``: the same over every line kind but natural;
    - ``chance_rate``: the fraction of 0 .. Nyquist within the tolerance of a ground-truth
      line, i.e. the precision a random peak would reach.

    With ``families`` (:func:`family_lines`), ``tolerance_hz`` and ``f_max_hz``, a line claim
    is also right when it falls within ``tolerance_hz`` of a family line of the inputs:
    ``precision`` and ``chance_rate`` are then over the inputs and their predicted families
    (``precision_inputs`` and ``chance_rate_inputs`` keep the inputs alone).
    """
    ex = identified[(identified["category"] == "matched")
                    & (identified["confidence"] >= threshold)]
    n_ex = int(len(ex))
    claims = ex[ex["kind"] != "load"]
    on_input = claims["ground_truth_name"].notna().to_numpy()
    precision_inputs = float(on_input.mean()) if len(claims) else float("nan")
    precision, chance_inputs = precision_inputs, float(chance_rate)
    if families is not None and tolerance_hz is not None and f_max_hz:
        fam = np.sort(np.asarray(families, float))
        cf = claims["frequency_hz"].to_numpy(float)
        if fam.size and cf.size:
            k = np.clip(np.searchsorted(fam, cf), 1, fam.size - 1) if fam.size > 1 else np.zeros(cf.size, int)
            near = np.minimum(np.abs(fam[k] - cf), np.abs(fam[np.maximum(k - 1, 0)] - cf))
            on_family = on_input | (near <= tolerance_hz)
        else:
            on_family = on_input
        precision = float(on_family.mean()) if len(claims) else float("nan")
        chance_rate = _coverage(fam, tolerance_hz, f_max_hz)
    use = compared[compared["below_nyquist"].astype(bool) & compared["excited"].astype(bool)
                   & (compared["kind"] != "natural")]
    pf = ex["frequency_hz"].to_numpy(float)
    det = use["detected_frequency_hz"].to_numpy(object)
    found = np.array([d is not None and not pd.isna(d) and bool(np.any(np.abs(pf - float(d)) < 1e-9))
                      for d in det], dtype=bool)
    inputs = use["kind"].isin(INPUT_KINDS).to_numpy()
    return {"explained_peaks": n_ex, "line_claims": int(len(claims)),
            "load_explained": n_ex - int(len(claims)), "precision": precision,
            "recall": float(found[inputs].mean()) if inputs.any() else float("nan"),
            "input_lines": int(inputs.sum()),
            "recall_all": float(found.mean()) if found.size else float("nan"),
            "lines": int(found.size), "chance_rate": float(chance_rate),
            "precision_inputs": precision_inputs, "chance_rate_inputs": chance_inputs}


#: ground-truth kinds that are inputs of the simulation (recall is reported over these)
INPUT_KINDS = ("mesh", "rotor", "shaft")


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
        Tolerance ``max(tolerance_bins * resolution_hz, tolerance_rel * f)``.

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
                # the nearest peak (a stronger sideband within tolerance is not the line)
                best = sub.loc[(sub["frequency_hz"].astype(float) - f).abs().idxmin()]
                row.update(found=True, detected_frequency_hz=float(best["frequency_hz"]),
                           error_hz=float(best["frequency_hz"]) - f,
                           amplitude=None if pd.isna(best["amplitude"]) else float(best["amplitude"]),
                           channel=str(best["channel"]))
        rows.append(row)
    return pd.DataFrame(rows, columns=["name", "kind", "frequency_hz", "below_nyquist",
                                       "excited", "found", "detected_frequency_hz", "error_hz",
                                       "amplitude", "channel"])
