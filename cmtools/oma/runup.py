"""Run-ups and coast-downs: measured Campbell diagram, order tracks and resonances.

The record's speed comes from a tacho channel (quantity ``pulse``, :func:`tacho_speed`: exact
on a constant acceleration, a slow rotor tacho included), else a speed channel, and is
referred to the drivetrain's reference shaft; the analysis covers only the span where the
speed is known (first to last pulse), never an extrapolation. A short-time spectrum (Hann,
75 % overlap) of a vibration channel against speed is the measured Campbell diagram. Each
excitation line ``f = s n`` is tracked through a short-time spectrum whose window suits its
own sweep rate (the line moves two bins per window, in octave steps; a slow shaft order gets
a long window, a fast mesh line a short one), and its amplitude against its own frequency is
the order track. A resonance is a peak of an order track (``prominence_db`` over the track's
power-law trend in speed, the excitation's growth, and ``snr`` over the map's broadband
floor): its frequency and damping come from a single-mode fit of the detrended, unsmoothed
track over the samples above half the peak (started from the parabolic peak and the
half-power width ``(f2 - f1) / (2 f_n)``, which stand when the fit does not converge). Peaks
of different lines (and, with ``channel="all"`` or a list, of different channels) within
``merge_tol`` in frequency are one resonance. Every crossing of a model mode with an
excitation line inside the analysed speed range and band that no resonance row of that line
shows (within ``speed_tol`` and ``frequency_tol``) is reported ``not observed``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.ndimage
import scipy.signal

from cmtools.errors import field_error

__all__ = ["RunupResult", "runup", "order_tracks", "tacho_speed"]

COLUMNS = ["frequency_hz", "damping_ratio", "speed_rpm", "order", "excitation", "amplitude",
           "model_mode", "model_frequency_hz", "predicted_speed_rpm", "label", "channel",
           "sweep_ratio"]


@dataclass(eq=False)
class RunupResult:
    """Measured Campbell map, order tracks, resonances and predicted crossings.

    Attributes
    ----------
    time_s, frequency_hz : ndarray
        Axes of the short-time spectrum. Units: s, Hz.
    speed_rpm : ndarray
        Reference-shaft speed at each time. Units: rpm.
    amplitude : ndarray, shape (n_freq, n_time)
        Short-time amplitude spectrum (channel units).
    tracks : dict
        Excitation name -> ``(slope_hz_per_rpm, amplitude per time)``.
    rows : list of dict
        Resonances (``label="resonance"``) and unobserved predicted crossings
        (``label="not observed"``), keys :data:`COLUMNS`. ``damping_ratio`` is the group's,
        from its slowest-sweeping line; ``sweep_ratio`` is the row's line sweep rate over
        ``(zeta f_n)^2`` (Hz/s over Hz^2): well under 1 the track is the steady-state
        response, near or over 1 the sweep widens the peak and the damping reads high.
    channel : str
    """

    time_s: np.ndarray
    frequency_hz: np.ndarray
    speed_rpm: np.ndarray
    amplitude: np.ndarray
    tracks: dict
    rows: list
    channel: str = ""
    notes: tuple = field(default_factory=tuple)

    def to_frame(self):
        """Resonances and unobserved crossings, columns :data:`COLUMNS`."""
        import pandas as pd

        return pd.DataFrame(self.rows, columns=COLUMNS)

    def to_records(self) -> list[dict]:
        from cmtools._json import clean

        return [clean(r) for r in self.rows]

    def resonances(self):
        df = self.to_frame()
        return df[df.label == "resonance"].reset_index(drop=True)

    def plot(self, ax=None, *, max_lines: int = 12, lines=None):
        """Measured Campbell diagram: speed x frequency map (dB), order lines, resonances.

        Parameters
        ----------
        ax : matplotlib Axes, optional
        max_lines : int
            Most order lines drawn (default: the lines reaching at least 5 % of the
            frequency axis, steepest first).
        lines : iterable of str, optional
            Names of the order lines to draw instead.
        """
        if ax is None:
            import matplotlib.pyplot as plt

            _, ax = plt.subplots(figsize=(10, 6))
        db = 20 * np.log10(np.maximum(self.amplitude, 1e-30))
        top = np.nanpercentile(db, 99.9)
        order = np.argsort(self.speed_rpm)
        mesh = ax.pcolormesh(self.speed_rpm[order], self.frequency_hz, db[:, order],
                             shading="nearest", cmap="viridis", vmin=top - 60, vmax=top)
        ax.figure.colorbar(mesh, ax=ax, label="amplitude [dB re 1 channel unit]")
        n = np.array([self.speed_rpm.min(), self.speed_rpm.max()])
        f_top = self.frequency_hz[-1]
        if lines is None:
            drawn = sorted(((name, s) for name, (s, _) in self.tracks.items()
                            if s * n[1] >= 0.05 * f_top), key=lambda v: -v[1])
            drawn = [v for v in drawn if v[1] * n[0] <= f_top][:max_lines]
        else:
            want = set(lines)
            drawn = [(name, s) for name, (s, _) in self.tracks.items() if name in want]
        for name, s in drawn:
            ax.plot(n, s * n, color="w", lw=0.6, alpha=0.7)
            # label inside the axes, at the line's right end (or where it leaves the top)
            x_end = min(n[1], f_top / s)
            ax.text(x_end - 0.01 * (n[1] - n[0]), s * x_end, name, color="w", fontsize=7,
                    va="bottom" if x_end == n[1] else "top", ha="right", clip_on=True)
        df = self.to_frame()
        for fm in sorted(set(df.model_frequency_hz.dropna())):
            ax.axhline(fm, color="0.85", lw=0.5, ls=":")
        res = self.resonances()
        paired = res[res.model_mode.notna()]
        other = res[res.model_mode.isna()]
        if len(paired):
            ax.plot(paired.speed_rpm, paired.frequency_hz, "o", mfc="none", mec="r", ms=9,
                    mew=1.5, label="resonance paired with a model mode")
        if len(other):
            ax.plot(other.speed_rpm, other.frequency_hz, "o", mfc="none", mec="0.7", ms=7,
                    label="resonance, no model mode within 3 %")
        nob = df[df.label == "not observed"]
        if len(nob):
            ax.plot(nob.predicted_speed_rpm, nob.model_frequency_hz, "x", color="orange",
                    ms=9, mew=2, label="predicted crossing, not observed")
        ax.set_xlabel("reference-shaft speed [rpm]")
        ax.set_ylabel("frequency [Hz]")
        ax.set_ylim(0, f_top)
        ax.set_title(f"measured Campbell diagram: {self.channel}")
        if len(res) or len(nob):
            ax.legend(loc="upper left", fontsize=8)
        return ax


def tacho_speed(pulses, fs, *, pulses_per_rev: int = 1, resolution: float = 1e-3):
    """Speed from a tacho channel, exact on a linear ramp, for slow and fast shafts alike.

    The mean speed over ``m`` pulse intervals, ``60 m / (ppr (t[k+m] - t[k]))``, is the speed
    at the interval's mid-time when the acceleration is constant (the angle is quadratic in
    time). ``m`` is the least number of intervals over which the pulse-time quantisation (one
    sample, ``1 / fs``) stays under ``resolution`` of the interval: ~15 for a 1800 rpm shaft at
    2 kHz; for a rotor tacho (seconds between pulses) ``m = 1`` and the speed is the derivative
    of a not-a-knot cubic spline through the pulses' angles, which reproduces a constant
    acceleration exactly and spans the first to the last pulse.

    Parameters
    ----------
    pulses : array_like
        Tacho samples.
    fs : float
        Sample rate. Units: Hz.
    pulses_per_rev : int
    resolution : float
        Largest relative speed error from the pulse-time quantisation.

    Returns
    -------
    time_s, speed_rpm : ndarray
        Mid-times of the ``m``-interval spans and their mean speeds, or (``m = 1``) the pulse
        times and mid-times with the spline's speed. Units: s, rpm. The speed is known only
        between the first and the last of these times.
    """
    from cmtools.analysis.orders import speed_from_tacho

    prof = speed_from_tacho(pulses, fs, pulses_per_rev=pulses_per_rev)
    tp = np.asarray(prof.pulse_times_s)
    dt = float(np.median(np.diff(tp)))
    m = int(np.clip(np.ceil(1.0 / (fs * dt * resolution)), 1, max(1, (len(tp) - 1) // 3)))
    if m == 1 and len(tp) >= 4:
        # pulses far apart: the angle (revolutions at the pulses) through a not-a-knot cubic
        # spline, exact for a quadratic angle; its derivative covers first to last pulse
        import scipy.interpolate

        spl = scipy.interpolate.CubicSpline(tp, np.arange(len(tp)) / pulses_per_rev)
        t = np.sort(np.concatenate([tp, 0.5 * (tp[1:] + tp[:-1])]))
        return t, 60.0 * spl(t, 1)
    span = tp[m:] - tp[:-m]
    return 0.5 * (tp[m:] + tp[:-m]), 60.0 * m / (pulses_per_rev * span)


def _speed(record, drivetrain, pulses_per_rev):
    for ch in record.channels:
        if ch.quantity == "pulse":
            t, v = tacho_speed(ch.data, record.fs_hz, pulses_per_rev=pulses_per_rev)
            return t, v * _ratio(drivetrain, ch.component), ch.name
    for ch in record.channels:
        if ch.quantity == "speed":
            ratio = _ratio(drivetrain, ch.component)
            return record.time_s(), np.abs(ch.data) * ratio, ch.name
    raise field_error("record", "must have a tacho (pulse) or speed channel for a run-up",
                      list(record.names))


def _ratio(drivetrain, component):
    """Reference-shaft rpm per rpm of ``component``'s shaft (1 when unknown)."""
    if drivetrain is None or component not in (getattr(drivetrain, "shaft_keys", ()) or ()):
        return 1.0
    from cmtools.kinematics import shaft_speeds

    t = shaft_speeds(drivetrain, 1.0, shaft=component)
    ref = t[t.shaft == drivetrain.reference]
    return abs(float(ref.speed_rpm.iloc[0])) if len(ref) else 1.0


def order_tracks(amplitude, frequency_hz, speed_rpm, lines, track_bins=1):
    """Amplitude of each line ``(name, slope_hz_per_rpm)`` at every time of the map."""
    df = frequency_hz[1] - frequency_hz[0]
    out = {}
    cols = np.arange(amplitude.shape[1])
    for name, s in lines:
        f = s * speed_rpm
        k = np.rint(f / df).astype(int)
        ok = (k >= track_bins) & (k < len(frequency_hz) - track_bins)
        a = np.full(len(f), np.nan)
        if ok.any():
            win = np.stack([amplitude[np.clip(k + d, 0, len(frequency_hz) - 1), cols]
                            for d in range(-track_bins, track_bins + 1)])
            # power over the Hann main lobe (1 + 2 x 0.25 of a tone's peak power): no
            # scalloping as the line moves across bins
            a[ok] = np.sqrt(np.sum(win ** 2, axis=0) / 1.5)[ok]
        out[name] = (s, a)
    return out


def _fit_sdof(f, r, k, peak, f0, z0):
    """Least-squares single-mode fit of a detrended order track around its peak ``k``.

    ``log r = c + b log x - log sqrt((1 - x^2)^2 + (2 zeta x)^2)``, ``x = f / f_n``, over the
    contiguous samples above half the (smoothed) peak amplitude (-6 dB, about 1.7 half-power
    bandwidths), on the unsmoothed track (smoothing widens the peak); ``b`` absorbs what the
    power-law detrending left. Starts from the parabolic peak and the half-power width; kept
    only when it converges inside the fitted span. Returns ``(f_n, zeta)`` or None.
    """
    import scipy.optimize

    lo, hi = k, k
    while lo > 0 and r[lo - 1] > 0.5 * peak:
        lo -= 1
    while hi < len(f) - 1 and r[hi + 1] > 0.5 * peak:
        hi += 1
    sl = slice(lo, hi + 1)
    ff, rr = f[sl], r[sl]
    good = np.isfinite(rr) & (rr > 0)
    if good.sum() < 7 or not (np.isfinite(z0) and z0 > 0):
        return None
    ff, lr = ff[good], np.log(rr[good])

    def resid(q):
        fn, z, c, b = q
        x = ff / fn
        return c + b * np.log(x) - 0.5 * np.log((1 - x * x) ** 2 + (2 * z * x) ** 2) - lr

    q0 = [f0, z0, float(np.max(lr)) + np.log(2 * z0), 0.0]
    try:
        sol = scipy.optimize.least_squares(
            resid, q0, bounds=([ff[0], 1e-4, -np.inf, -20], [ff[-1], 0.5, np.inf, 20]),
            x_scale=[z0 * f0, z0, 1.0, 1.0])
    except (ValueError, np.linalg.LinAlgError):
        return None
    fn, z = float(sol.x[0]), float(sol.x[1])
    # a fit pinned at a bound (the span's ends, zeta 0.5) is no estimate
    if not sol.success or not (ff[0] < fn < ff[-1]) or not (1e-4 < z < 0.4):
        return None
    return fn, z


def _peaks(f, a, n, prominence_db, f_lo, f_hi, floor=None, snr=3.16):
    """Peaks of one order track: (f_n, zeta, n at peak, amplitude)."""
    ok = np.isfinite(a) & (a > 0) & (f >= f_lo) & (f <= f_hi)
    if ok.sum() < 9:
        return []
    o = np.argsort(f[ok])
    f, a, n = f[ok][o], a[ok][o], n[ok][o]
    fl = floor[ok][o] if floor is not None else np.zeros(len(f))
    a_raw = a
    # smooth over 5 windows, divide out the power-law trend (excitation growth)
    a = np.convolve(np.pad(a, 2, mode="edge"), np.ones(5) / 5, mode="valid")
    lf, la = np.log(f), np.log(a)
    p = np.polyfit(lf, la, 1)
    low = la - np.polyval(p, lf) < np.log(1.5)        # refit without the resonance peaks
    if low.sum() > 5:
        p = np.polyfit(lf[low], la[low], 1)
    r = a / np.exp(np.polyval(p, lf))
    r_raw = a_raw / np.exp(np.polyval(p, lf))
    db = 20 * np.log10(r)
    pk, _ = scipy.signal.find_peaks(db, prominence=prominence_db)
    out = []
    for k in pk:
        if k == 0 or k == len(f) - 1 or a[k] < snr * fl[k]:
            continue
        y0, y1, y2 = db[k - 1], db[k], db[k + 1]
        den = y0 - 2 * y1 + y2
        d = 0.5 * (y0 - y2) / den if den != 0 else 0.0
        fk = np.interp(k + d, np.arange(len(f)), f)
        half = r[k] / np.sqrt(2)
        lo = k
        while lo > 0 and r[lo] > half:
            lo -= 1
        hi = k
        while hi < len(f) - 1 and r[hi] > half:
            hi += 1
        zeta = np.nan
        if r[lo] <= half and r[hi] <= half and lo < k < hi:
            f1 = np.interp(half, [r[lo], r[lo + 1]], [f[lo], f[lo + 1]])
            f2 = np.interp(half, [r[hi], r[hi - 1]], [f[hi], f[hi - 1]])
            zeta = (f2 - f1) / (2 * fk)
            fit = _fit_sdof(f, r_raw, k, r[k], fk, zeta)
            if fit is not None:
                fk, zeta = fit
                d = np.interp(fk, f, np.arange(len(f))) - k
        out.append((float(fk), float(zeta), float(np.interp(k + d, np.arange(len(f)), n)),
                    float(a[k]), float(fl[k])))
    return out


def runup(record, drivetrain=None, *, channel: str | None = None, lines=None,
          window_s: float | None = None, prominence_db: float = 6.0, snr: float = 10.0,
          merge_tol: float = 0.01,
          band_hz=None, pulses_per_rev: int = 1, model=None, speed_tol: float = 0.02,
          frequency_tol: float = 0.01) -> RunupResult:
    """Measured Campbell diagram, order tracks and resonances of a run-up record.

    Parameters
    ----------
    record : cmtools.records.Record
        With a tacho (``*/pulse``) or speed channel.
    drivetrain : Drivetrain or str, optional
        Its excitation lines (rotor nP, shaft, mesh, planet) and model modes; without it
        ``lines`` must be given.
    channel : str or sequence of str, optional
        Vibration channel, a list of them, or ``"all"`` (every acceleration, angular
        acceleration and velocity channel); peaks of several channels are merged, strongest
        over its channel's floor first, and each resonance row names its ``channel``. The
        map (``amplitude``) is the first channel's. Default: the first acceleration channel.
    lines : sequence of (name, slope_hz_per_rpm), optional
        Excitation lines to track instead of the drivetrain's. Units: Hz per rpm.
    window_s : float, optional
        Short-time window for every line. Default: per line, the window ``w`` during which
        the line moves two bins (``w = sqrt(2 / sweep rate)``), within 0.25 s .. min(8 s,
        T/16), in octave steps from the fastest in-band line's (the map's window). Units: s.
    prominence_db : float
        Peak prominence on an order track, dB.
    snr : float
        Least ratio (amplitude) of a track's peak over the map's broadband floor (running
        median over +-20 bins); default 10 (20 dB).
    merge_tol : float
        Relative frequency within which peaks of different lines are one resonance.
    band_hz : (float, float), optional
        Frequencies searched (default 1 Hz .. 0.4 fs). Units: Hz.
    pulses_per_rev : int
    model : str or modal result, optional
        Model whose crossings are predicted (default: the drivetrain's, see
        :func:`cmtools.oma.natural_frequencies`); any object with ``frequency_hz`` and
        ``rigid`` arrays.
    speed_tol, frequency_tol : float
        A predicted crossing is observed when a resonance of that line is within these
        relative tolerances in speed and frequency.

    Returns
    -------
    RunupResult
    """
    from cmtools.oma.record import _model

    dt = None
    if drivetrain is not None:
        from cmtools.drivetrain import Drivetrain, load_drivetrain

        dt = drivetrain if isinstance(drivetrain, Drivetrain) else load_drivetrain(drivetrain)
    if lines is None:
        if dt is None:
            raise field_error("lines", "must be given without a drivetrain", None)
        from cmtools.screening import excitation_lines

        lines = [(e.name, e.slope_hz_per_rpm) for e in excitation_lines(dt)]
    lines = [(str(n), float(s)) for n, s in lines]
    if not lines:
        raise field_error("lines", "must hold at least one excitation line", lines)
    vib = [c.name for c in record.channels
           if c.quantity in ("acceleration", "angular_acceleration", "velocity")]
    if channel is None or (isinstance(channel, str) and channel == "all"):
        if not vib:
            raise field_error("channel", "must be given (no acceleration channel)",
                              list(record.names))
        chans = vib if channel == "all" else vib[:1]
    else:
        chans = [channel] if isinstance(channel, str) else [str(c) for c in channel]
        if not chans:
            raise field_error("channel", "must name at least one vibration channel", channel)
        for c in chans:
            if c not in record.names:
                raise field_error("channel", f"must be a channel of the record ({vib})", c)
    channel = chans[0]
    fs = record.fs_hz
    lo, hi = band_hz if band_hz is not None else (1.0, 0.4 * fs)
    t_sp, n_sp, speed_source = _speed(record, dt, pulses_per_rev)
    T = record.duration_s
    span = float(t_sp[-1] - t_sp[0]) if len(t_sp) > 1 else 0.0
    rate = float(np.ptp(n_sp)) / span if span > 0 else 0.0       # mean sweep, rpm/s
    w_max = min(8.0, T / 16)

    def _window(slope):
        # the line moves at most two bins (2 / w) during one window w
        sweep = rate * slope
        return float(np.clip(np.sqrt(2.0 / sweep) if sweep > 0 else T / 16, 0.25, w_max))

    if window_s is None:
        slopes = [s for _, s in lines if s * np.max(n_sp) <= hi] or [min(s for _, s in lines)]
        w = _window(max(slopes))
    else:
        w = float(window_s)
    if int(round(w * fs)) < 16:
        raise field_error("window_s", "must hold at least 16 samples", w)

    # each line through the window its own sweep rate asks for (a slow shaft order needs a long
    # window for its resolution, a fast mesh line a short one), in octave steps of w
    groups_w = {}
    for name, s in lines:
        wl = w if window_s is not None else w * 2.0 ** np.round(np.log2(_window(s) / w))
        groups_w.setdefault(min(float(wl), max(w, w_max)), []).append((name, s))
    snr = float(snr)

    def _map(x, win):
        nper = int(round(win * fs))
        f, t, Z = scipy.signal.stft(x, fs, window="hann", nperseg=nper, noverlap=3 * nper // 4,
                                    boundary=None, padded=False, scaling="spectrum")
        # only where the speed is known (a rotor tacho: from the first pulse to the last),
        # never extrapolated
        keep = (t >= t_sp[0]) & (t <= t_sp[-1])
        return f, t[keep], 2 * np.abs(Z[:, keep])

    x0 = record.channel(chans[0]).data
    f, t, A = _map(x0, w)
    n = np.interp(t, t_sp, n_sp)
    tracks = {}
    cand = []
    for ch_name in chans:
        x = record.channel(ch_name).data
        for wl, group in sorted(groups_w.items()):
            fg, tg, Ag = (f, t, A) if ch_name == chans[0] and abs(wl - w) < 1e-9 * w \
                else _map(x, wl)
            if Ag.shape[1] < 9:
                continue
            ng = np.interp(tg, t_sp, n_sp)
            tr = order_tracks(Ag, fg, ng, group)
            # broadband floor: running median over +-20 bins at every time
            floor = scipy.ndimage.median_filter(Ag, size=(41, 1), mode="nearest")
            cols = np.arange(Ag.shape[1])
            for name, (s, a) in tr.items():
                if ch_name == chans[0]:
                    tracks[name] = (s, np.interp(t, tg, a, left=np.nan, right=np.nan))
                kk = np.clip(np.rint(s * ng / (fg[1] - fg[0])).astype(int), 0, len(fg) - 1)
                for fk, zk, nk, ak, flk in _peaks(s * ng, a, ng, prominence_db, lo, hi,
                                                  floor[kk, cols], snr):
                    cand.append({"frequency_hz": fk, "damping_ratio": zk, "speed_rpm": nk,
                                 "excitation": name, "slope": s, "amplitude": ak,
                                 "ratio": ak / flk if flk > 0 else np.inf,
                                 "channel": ch_name})
    tracks = {name: tracks[name] for name, _ in lines if name in tracks}
    # merge peaks of different lines (and channels) at one frequency, strongest over its
    # channel's floor first; one line's peak seen on several channels counts once
    cand.sort(key=lambda c: -c["ratio"])
    groups = []
    for c in cand:
        for g in groups:
            if abs(c["frequency_hz"] - g[0]["frequency_hz"]) <= merge_tol * g[0]["frequency_hz"]:
                if not any(o["excitation"] == c["excitation"] and abs(
                        o["speed_rpm"] - c["speed_rpm"]) <= speed_tol * o["speed_rpm"]
                        for o in g):
                    g.append(c)
                break
        else:
            groups.append([c])
    model_res = None
    notes = [f"speed from {speed_source}, known over {t_sp[0]:.3g}-{t_sp[-1]:.3g} s",
             "windows " + ", ".join(f"{v:.3g}" for v in sorted(groups_w)) + " s"]
    if dt is not None or model is not None:
        try:
            model_res = _model(dt, model)
        except Exception as exc:  # noqa: BLE001 - reported, the run-up stands without a model
            notes.append(f"no model modes ({exc})")
    mf = np.asarray(model_res.frequency_hz)[~np.asarray(model_res.rigid)] \
        if model_res is not None else np.zeros(0)
    mnum = np.flatnonzero(~np.asarray(model_res.rigid)) + 1 if model_res is not None else []
    rows = []
    for g in groups:
        fn = float(np.average([c["frequency_hz"] for c in g],
                              weights=[min(c["ratio"], 1e6) for c in g]))
        # damping from the line sweeping slowest through the mode (the most nearly steady
        # order track; a sweep rate near (zeta f_n)^2 per second widens and shifts the peak)
        zc = [c for c in g if np.isfinite(c["damping_ratio"])]
        s_min = min((c["slope"] for c in zc), default=None)
        zs = [c["damping_ratio"] for c in zc if c["slope"] <= s_min * (1 + 1e-9)]
        zeta_g = float(np.median(zs)) if zs else np.nan
        j = int(np.argmin(np.abs(mf - fn))) if mf.size else None
        paired = j is not None and abs(mf[j] - fn) / mf[j] <= 0.03
        for c in g:
            sweep = rate * c["slope"] / (zeta_g * fn) ** 2 if zeta_g > 0 else np.nan
            rows.append({"frequency_hz": fn, "damping_ratio": zeta_g,
                         "speed_rpm": c["speed_rpm"], "order": c["slope"] * 60.0,
                         "excitation": c["excitation"], "amplitude": c["amplitude"],
                         "model_mode": int(mnum[j]) if paired else None,
                         "model_frequency_hz": float(mf[j]) if paired else None,
                         "predicted_speed_rpm": float(mf[j] / c["slope"]) if paired else None,
                         "label": "resonance", "channel": c["channel"],
                         "sweep_ratio": float(sweep)})
    nmin, nmax = float(np.min(n)), float(np.max(n))
    for name, s in lines:
        for j, fm in enumerate(mf):
            ns = fm / s
            if not (nmin < ns < nmax and lo <= fm <= hi):
                continue
            seen = any(r["excitation"] == name and abs(r["speed_rpm"] - ns) <= speed_tol * ns
                       and abs(r["frequency_hz"] - fm) <= frequency_tol * fm for r in rows
                       if r["label"] == "resonance")
            if not seen:
                rows.append({"frequency_hz": None, "damping_ratio": None, "speed_rpm": None,
                             "order": s * 60.0, "excitation": name, "amplitude": None,
                             "model_mode": int(mnum[j]), "model_frequency_hz": float(fm),
                             "predicted_speed_rpm": float(ns), "label": "not observed",
                             "channel": None, "sweep_ratio": None})
    rows.sort(key=lambda r: (r["label"] != "resonance",
                             r["frequency_hz"] if r["frequency_hz"] is not None
                             else r["model_frequency_hz"]))
    return RunupResult(time_s=t, frequency_hz=f, speed_rpm=n, amplitude=A, tracks=tracks,
                       rows=rows, channel=channel, notes=tuple(notes))
