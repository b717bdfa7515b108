"""Drivetrain and speed-tracking consistency checks of identify (private): the stage check
behind ``drivetrain_mismatch`` and the tracking quality behind ``speed_tracking_poor``."""

from __future__ import annotations

import numpy as np
import pandas as pd

#: drivetrain_mismatch when the best speed off the speed channel explains this many times
#: (plus 2) the peaks the channel's speed does
MISMATCH_RATIO = 1.5
#: drivetrain_mismatch when a geared drivetrain explains less than this fraction of the 30
#: strongest peaks
MISMATCH_MIN_FRACTION = 1.0 / 3.0


def _stage_check(table: pd.DataFrame, lines: pd.DataFrame) -> str | None:
    """drivetrain_mismatch message when a drivetrain with gear stages explains fewer than
    :data:`MISMATCH_MIN_FRACTION` of the strongest (at most 30, by SNR; at least 10) peaks,
    naming the stages no explained peak belongs to (a mesh harmonic of the stage or a
    combination tone of it); None otherwise."""
    from ._combinations import stage_of

    mesh = lines[lines["kind"] == "mesh"]
    stages = sorted({s for s in map(stage_of, mesh["name"]) if s})
    if not stages or len(table) < 10:
        return None
    top = table.nlargest(30, "snr")
    frac = float(top["explained"].mean())
    if frac >= MISMATCH_MIN_FRACTION:
        return None
    ex = table[table["explained"]]
    found = {stage_of(m) for m in ex.loc[ex["kind"] == "mesh", "match"].dropna()} - {None}
    for fam in ex.loc[ex["kind"] == "combination", "family"].dropna():
        found |= {part.removesuffix(".mesh") for part in str(fam).split("*")}
    lost = [s for s in stages if s not in found]
    return (f"the declared drivetrain explains {100 * frac:.0f} % of the {len(top)} strongest peaks "
            f"(less than {100 * MISMATCH_MIN_FRACTION:.0f} %) at the record's speed; stages with no "
            f"explained mesh harmonic or combination tone: {', '.join(lost) or 'none'}: the "
            "declared teeth do not fit the record")


def _tracking_quality(x, fs, f_line_hz, rel_range):
    """Fraction of spectrogram frames (about 0.5 s) in which the strongest bin of the tracking
    band ``f_line_hz * (1 +- rel_range)`` stands at least 3 dB above every bin of the band
    farther than 3 bins from it (the tracked line is unambiguous there)."""
    from .timefreq import spectrogram

    nper = int(min(len(x) // 4, 1 << int(np.round(np.log2(fs / 2)))))
    sg = spectrogram(x, fs, nperseg=nper, overlap=0.75, window="hann", nfft=4 * nper)
    f = sg.frequency_hz
    band = np.flatnonzero((f >= f_line_hz * (1 - rel_range)) & (f <= f_line_hz * (1 + rel_range)))
    if band.size < 8:
        return 1.0
    a = sg.amplitude[:, band]
    k = np.argmax(a, axis=1)
    idx = np.arange(band.size)[None, :]
    away = np.abs(idx - k[:, None]) > 12           # 3 bins of the unpadded frame (nfft 4x)
    second = np.max(np.where(away, a, 0.0), axis=1)
    best = a[np.arange(a.shape[0]), k]
    return float(np.mean(best >= np.sqrt(2.0) * second))
