"""Removal of the parts of a record that repeat with a known period (private).

A drivetrain at constant speed repeats each gear's tooth deviations once per revolution of
that gear relative to its mesh partner, and each mesh harmonic is a harmonic of a shaft's
rotation; the response to them is periodic with those periods. Subtracting the synchronous
average of each period (phase-binned at four bins per sample period, linear interpolation
back onto the samples) removes every harmonic of that period and nothing else but the
broadband response's own average at those exact harmonics (a ``1/M`` share of it after
``M`` periods). Non-synchronous content leaks into an average as ``~1/sqrt(M)`` of itself.
"""

from __future__ import annotations

import numpy as np

__all__ = ["remove_periodic", "drivetrain_periods"]


def remove_periodic(y: np.ndarray, fs_hz: float, periods_s, *, min_periods: int = 8,
                    passes: int = 2, upsample: int = 8):
    """``y`` (channels x samples) with the synchronous average of every period subtracted.

    Estimator (per period ``P``, ``M`` periods in the record): ``nb = floor(P fs)`` phase
    bins, so that every bin holds one sample of (nearly) every period and its average has
    the variance ``sigma^2 / M`` of a true synchronous average. A bin average is the
    periodic part smoothed over the bin's width (the samples' phases fill it uniformly):
    harmonic ``k`` comes out multiplied by ``sinc(k / nb)``, which is divided out; the
    harmonics at or above ``fs / 2`` are dropped. The band-limited period is evaluated
    at the samples' phases from an ``upsample``-times finer table (exact trigonometric
    interpolation, then linear: ``sinc^2(1 / (2 upsample))`` at the Nyquist frequency).
    Bins of a quarter sample (the previous estimator) hold ``M / 4`` samples drawn from
    different periods: their averages scatter from bin to bin, and the subtracted
    estimate put a comb of the period's harmonics over the whole band (a record of
    narrowband noise at 55 Hz, 120 s: 0.3 Hz-spaced lines up to 650 times the floor at
    900-1000 Hz).
    The periods are fitted in turn ``passes`` times (back-fitting: each pass averages the
    record less every other period's current estimate), so that a strong line of one period
    does not leak into another period's average. Periods covered fewer than
    ``min_periods`` times are skipped. Returns the cleaned copy and the periods used.
    """
    y = np.array(y, dtype=float, copy=True)
    n = y.shape[1]
    t = np.arange(n) / fs_hz
    plans = []
    for P in periods_s:
        if not np.isfinite(P) or P <= 0 or n / fs_hz < min_periods * P:
            continue
        nb = max(8, int(np.floor(P * fs_hz)))
        phase = np.mod(t / P, 1.0)
        k = np.minimum((phase * nb).astype(int), nb - 1)
        cnt = np.bincount(k, minlength=nb).astype(float)
        kmax = min(int(np.ceil(P * fs_hz / 2)) - 1, (nb - 1) // 2)     # k / P < fs / 2
        h = np.arange(kmax + 1)
        gain = np.sinc(h / nb)
        L = nb * upsample
        pos = np.mod(phase - 0.5 / nb, 1.0) * L     # fine-table sample i: phase i/L + 0.5/nb
        j = np.floor(pos).astype(int)
        w = pos - j
        plans.append((float(P), nb, k, cnt, kmax, gain, L, j % L, w))
    for c in range(y.shape[0]):
        est = np.zeros((len(plans), n))
        total = np.zeros(n)
        for _ in range(max(1, passes)):
            for a, (P, nb, k, cnt, kmax, gain, L, j, w) in enumerate(plans):
                r = y[c] - total + est[a]
                avg = np.bincount(k, weights=r, minlength=nb)
                ok = cnt > 0
                avg = avg / np.where(ok, cnt, 1)
                if not ok.all():
                    idx = np.flatnonzero(ok)
                    avg = np.interp(np.arange(nb), idx, avg[idx], period=nb)
                A = np.fft.rfft(avg)[:kmax + 1] / gain
                fine = np.fft.irfft(A, L) * (L / nb)
                fine = np.append(fine, fine[0])
                new = (1 - w) * fine[j] + w * fine[j + 1]
                total += new - est[a]
                est[a] = new
        y[c] -= total
    return y, [p[0] for p in plans]


def drivetrain_periods(drivetrain, speed_rpm, shaft=None):
    """Rotation periods whose repetitions a drivetrain puts into a record, s.

    Every shaft's revolution; per planetary stage also the planets' spin and the sun's
    revolution relative to the carrier (their teeth meet the ring and sun teeth once per
    relative revolution).
    """
    from cmtools.kinematics import frequency_table

    t = frequency_table(drivetrain, speed_rpm, shaft=shaft, sidebands=0)
    freqs = list(t[(t.kind.isin(["shaft"])) & (t.harmonic == 1)].frequency_hz)
    freqs += list(t[(t.kind == "rotor") & (t.harmonic == 1)].frequency_hz)
    freqs += list(t[t.name.str.endswith("planet.spin_rel")].frequency_hz)
    fault = t[t.name.str.endswith("sun.fault")]
    stages = list(getattr(drivetrain, "stages", ()))
    for _, row in fault.iterrows():
        try:
            n_pl = int(stages[int(row["name"].split(".")[0][5:]) - 1].planets)
        except (ValueError, IndexError, AttributeError, TypeError):
            continue
        freqs.append(float(row["frequency_hz"]) / n_pl)      # sun relative to the carrier
    out = sorted({round(1.0 / f, 12) for f in freqs if f > 0})
    return out
