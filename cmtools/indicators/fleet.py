"""Fleet trends: operating-condition bins, per-turbine baselines and alerts.

Input: one row per record with ``turbine``, ``start_time``, ``speed_rpm`` (optionally
``power_w`` or ``torque_n_m``) and indicator columns ``ind:<indicator>@<source>@<channel>``
(:func:`indicator_columns` of an :class:`IndicatorTable`).

**Bins.** Speed (and load when present) is cut into ``n_speed_bins`` x ``n_load_bins`` bins
at the fleet's quantiles. Per turbine, each bin must hold at least ``min_baseline`` of the
turbine's baseline records; a bin with fewer is merged into its neighbour in speed (load bins
merge first, then speed bins) until every bin has enough, down to a single bin.

**Baseline.** The first ``n_baseline`` records of each turbine (by start time) in each bin.

**Rule** (one-sided Gaussian prediction bound on the shifted log of each indicator). With
``c`` the median of the baseline values ``x_i`` (``n`` records) and ``y_i = ln(x_i + c)``
(mean ``m``, standard deviation ``s``; the shift keeps values at or near 0, such as an
envelope line at its floor, from spreading the logs over decades), a later record of the
same turbine and bin alerts when

    ln(x + c) > m + t_{1 - alpha, n - 1} s sqrt(1 + 1/n),    alpha = false_alert_rate / K

with ``K`` the number of monitored indicators (Bonferroni): under the model a healthy record
raises any alert with probability at most ``false_alert_rate``. The threshold in the
indicator's unit is ``exp(bound) - c``. Only increases alert (every monitored indicator
grows with damage).

**NA4 / NB4.** When the frame has the moment columns of :func:`gear_indicators`
(``residual.moment4`` / ``residual.variance``, ``mesh_envelope.moment4`` / ``.variance``),
``ind:na4@<shaft>@<channel>`` and ``ind:nb4@<mesh>@<channel>`` are added per turbine in time
order (:func:`cmtools.indicators.ensemble_from_moments`: the run ensemble is the turbine's
history). They are trended, not monitored by default (their reference moves with the
history by design).

**Zones.** A zoned overall value alerts when its zone is worse than in the turbine's
previous record (``A/B`` -> ``C`` -> ``D``) or is ``C``/``D`` at its first record.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import scipy.stats

from cmtools.errors import field_error

__all__ = ["MONITORED", "indicator_columns", "FleetAlarms", "fleet_alarms"]

#: indicators a fleet watches by default (the gear-damage, bearing and overall values)
MONITORED = re.compile(r"^ind:(fm4|m6a|energy_ratio|residual\.rms|sideband_level_factor|"
                       r"envelope\.(bpfo|bpfi|bsf|ftf)|kurtosis|acceleration_rms|velocity_rms)@")
_ZONES = {"A/B": 0, "C": 1, "D": 2}


def _band(b):
    return "" if not b else f"[{b[0]:g}-{b[1]:g}]"


def indicator_columns(table) -> dict:
    """``{"ind:<indicator><band>@<source>@<channel>": value}`` and ``{"zone:...": zone}`` of an
    :class:`~cmtools.indicators.IndicatorTable` (one flat row for a fleet table)."""
    out = {}
    for r in table.rows:
        key = f"{r['indicator']}{_band(r.get('band_hz')) if 'zone' in r else ''}@{r['source']}@{r['channel']}"
        v = r["value"]
        out[f"ind:{key}"] = float(v) if v is not None and np.isfinite(v) else np.nan
        if "zone" in r:
            out[f"zone:{key}"] = r["zone"]
    return out


def _bins(values: np.ndarray, n: int) -> np.ndarray:
    """Bin index by the fleet's quantiles (0 .. n-1); NaN -> 0."""
    ok = np.isfinite(values)
    if n <= 1 or ok.sum() < 2:
        return np.zeros(len(values), dtype=int)
    edges = np.quantile(values[ok], np.linspace(0, 1, n + 1)[1:-1])
    out = np.searchsorted(edges, np.where(ok, values, edges[0]), side="right")
    return out.astype(int)


def _merge(labels: np.ndarray, baseline: np.ndarray, minimum: int) -> np.ndarray:
    """Merge adjacent bins (in label order) until each has ``minimum`` baseline records."""
    labels = labels.copy()
    while True:
        uniq = np.unique(labels)
        if len(uniq) <= 1:
            return labels
        counts = {u: int(np.sum(baseline & (labels == u))) for u in uniq}
        small = [u for u in uniq if counts[u] < minimum]
        if not small:
            return labels
        u = min(small, key=lambda v: counts[v])
        i = int(np.flatnonzero(uniq == u)[0])
        # merge with the neighbour that has fewer baseline records (keeps bins narrow)
        nbrs = [uniq[j] for j in (i - 1, i + 1) if 0 <= j < len(uniq)]
        target = min(nbrs, key=lambda v: counts[v])
        labels[labels == u] = target


@dataclass(eq=False)
class FleetAlarms:
    """Alerts of a fleet.

    Attributes
    ----------
    alarms : pandas.DataFrame
        One row per alert: ``turbine, record, start_time, indicator, kind`` (``baseline`` or
        ``zone``), ``value, threshold, baseline_n, bin, zone``.
    thresholds : pandas.DataFrame
        Per turbine, bin and indicator: ``baseline_n, log_mean, log_std, threshold``.
    frame : pandas.DataFrame
        The input with ``bin`` and ``baseline`` columns added.
    monitored : list of str
        The indicator columns watched.
    settings : dict
    """

    alarms: pd.DataFrame
    thresholds: pd.DataFrame
    frame: pd.DataFrame
    monitored: list
    settings: dict = field(default_factory=dict)

    def first_alert(self, turbine, indicator_pattern: str = ".") -> int | None:
        """Position (0-based, time order) of the turbine's first alerting record whose
        indicator matches the regular expression, or None."""
        a = self.alarms[(self.alarms["turbine"] == turbine)
                        & self.alarms["indicator"].str.contains(indicator_pattern, regex=True)]
        if a.empty:
            return None
        f = self.frame[self.frame["turbine"] == turbine].sort_values("start_time")
        pos = {r: i for i, r in enumerate(f["record"])}
        return min(pos[r] for r in a["record"])

    def to_frame(self) -> pd.DataFrame:
        return self.alarms

    def plot(self, indicator: str, ax=None):
        """One indicator's trend per turbine (by start time), its alert thresholds as steps
        and the alerts marked."""
        from cmtools.analysis._plot import axes

        ax = axes(ax)
        f = self.frame.sort_values("start_time")
        t = pd.to_datetime(f["start_time"], utc=True, errors="coerce")
        for k, (turb, g) in enumerate(f.groupby("turbine", sort=True)):
            tt = t.loc[g.index]
            c = f"C{k % 10}"
            ax.plot(tt, g[indicator], "o-", ms=2.5, lw=0.7, color=c, label=str(turb))
            th = self.thresholds[(self.thresholds["turbine"] == turb)
                                 & (self.thresholds["indicator"] == indicator)]
            if not th.empty:
                lim = g["bin"].map(dict(zip(th["bin"], th["threshold"])))
                ax.step(tt, lim, where="mid", color=c, lw=0.8, ls="--", alpha=0.7)
            al = self.alarms[(self.alarms["turbine"] == turb) & (self.alarms["indicator"] == indicator)]
            if not al.empty:
                sel = g[g["record"].isin(al["record"])]
                ax.plot(t.loc[sel.index], sel[indicator], "x", color="#cf222e", ms=7, mew=1.5)
        ax.plot([], [], ls="--", color="0.4", label="alert threshold (baseline)")
        ax.plot([], [], "x", color="#cf222e", label="alert")
        name, _, rest = indicator[4:].partition("@")
        ax.set_title(f"{name} @ {rest}", fontsize=9, loc="left")
        ax.set_xlabel("record start time (UTC)")
        ax.set_ylabel(name)
        ax.set_yscale("log")
        ax.legend(loc="upper left", fontsize=6, ncol=2)
        return ax


def _ensemble_columns(f: pd.DataFrame) -> pd.DataFrame:
    """NA4 / NB4 columns from the moment columns, per turbine in time order."""
    from .gear import ensemble_from_moments

    new = {}
    for c in f.columns:
        for prefix, name in (("ind:residual.moment4@", "na4"), ("ind:mesh_envelope.moment4@", "nb4")):
            if c.startswith(prefix):
                var = c.replace(".moment4@", ".variance@")
                if var not in f:
                    continue
                out = np.full(len(f), np.nan)
                for _, idx in f.groupby("turbine").groups.items():
                    idx = np.asarray(idx)
                    m4, v = f.loc[idx, c].to_numpy(float), f.loc[idx, var].to_numpy(float)
                    ok = np.isfinite(m4) & np.isfinite(v)
                    out[idx[ok]] = ensemble_from_moments(m4[ok], v[ok])
                new[f"ind:{name}@{c[len(prefix):]}"] = out
    return pd.concat([f, pd.DataFrame(new, index=f.index)], axis=1) if new else f


def fleet_alarms(frame: pd.DataFrame, *, n_baseline: int = 8, min_baseline: int = 5,
                 n_speed_bins: int = 3, n_load_bins: int = 2, false_alert_rate: float = 0.01,
                 monitored=None) -> FleetAlarms:
    """Bins, per-turbine baselines and alerts of a fleet (see the module docstring).

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per record: ``turbine``, ``record``, ``start_time``, ``speed_rpm``, optional
        ``power_w`` / ``torque_n_m``, and ``ind:`` / ``zone:`` columns.
    n_baseline : int
        First records of each turbine that form its baseline.
    min_baseline : int
        Baseline records each bin needs (bins merge until they have them); >= 3.
    n_speed_bins, n_load_bins : int
        Initial bins.
    false_alert_rate : float
        Probability that a healthy record raises any baseline alert, under the rule's model.
    monitored : sequence of str, optional
        Indicator columns to watch (default: those matching :data:`MONITORED`).

    Returns
    -------
    FleetAlarms
    """
    for name in ("turbine", "record", "start_time", "speed_rpm"):
        if name not in frame:
            raise field_error("frame", f"must have a column {name!r}", list(frame.columns)[:8])
    if int(min_baseline) < 3 or int(n_baseline) < int(min_baseline):
        raise field_error("min_baseline", "must be >= 3 and <= n_baseline", (min_baseline, n_baseline))
    if not 0 < float(false_alert_rate) < 0.5:
        raise field_error("false_alert_rate", "must be in (0, 0.5)", false_alert_rate)
    f = frame.copy().reset_index(drop=True)
    f["_t"] = pd.to_datetime(f["start_time"], utc=True, errors="coerce")
    f = f.sort_values(["turbine", "_t", "record"], kind="mergesort").reset_index(drop=True)
    f = _ensemble_columns(f)
    cols = list(monitored) if monitored is not None else [c for c in f.columns if MONITORED.match(c)]
    cols = [c for c in cols if c in f and np.isfinite(f[c].to_numpy(float)).any()]
    load_col = next((c for c in ("power_w", "torque_n_m") if c in f and f[c].notna().any()), None)
    sb = _bins(f["speed_rpm"].to_numpy(float), n_speed_bins)
    lb = _bins(f[load_col].to_numpy(float), n_load_bins) if load_col else np.zeros(len(f), int)
    f["baseline"] = f.groupby("turbine").cumcount() < int(n_baseline)
    f["bin"] = -1
    for turb, idx in f.groupby("turbine").groups.items():
        idx = np.asarray(idx)
        base = f.loc[idx, "baseline"].to_numpy(bool)
        lab = sb[idx] * max(n_load_bins, 1) + lb[idx]
        # load bins merge within a speed bin first (labels adjacent), then speed bins
        f.loc[idx, "bin"] = _merge(lab, base, int(min_baseline))
    alpha = float(false_alert_rate) / max(len(cols), 1)
    th_rows, alarms = [], []
    for (turb, b), g in f.groupby(["turbine", "bin"], sort=True):
        base = g[g["baseline"]]
        n = len(base)
        for c in cols:
            raw = base[c].to_numpy(float)
            pos = raw[np.isfinite(raw) & (raw > 0)]
            if len(pos) < 3:
                continue
            shift = float(np.median(pos))          # ln(x + median): values at or near 0 (a
            y = np.log(np.maximum(raw[np.isfinite(raw)], 0.0) + shift)   # line at its floor)
            m, s = float(np.mean(y)), float(np.std(y, ddof=1))
            bound = m + scipy.stats.t.ppf(1 - alpha, len(y) - 1) * s * math.sqrt(1 + 1 / len(y))
            thr = float(np.exp(bound) - shift)
            th_rows.append({"turbine": turb, "bin": int(b), "indicator": c, "baseline_n": len(y),
                            "log_mean": m, "log_std": s, "threshold": thr})
            later = g[~g["baseline"]]
            hit = later[later[c].to_numpy(float) > thr]
            for _, r in hit.iterrows():
                alarms.append({"turbine": turb, "record": r["record"], "start_time": r["start_time"],
                               "indicator": c, "kind": "baseline", "value": float(r[c]),
                               "threshold": thr, "baseline_n": len(y), "bin": int(b), "zone": None})
        del n
    zcols = [c for c in f.columns if c.startswith("zone:")]
    for turb, g in f.groupby("turbine", sort=True):
        for c in zcols:
            prev = 0
            for _, r in g.iterrows():
                z = r[c]
                if not isinstance(z, str) or z not in _ZONES:
                    continue
                if _ZONES[z] > prev:
                    ind = "ind:" + c[5:]
                    alarms.append({"turbine": turb, "record": r["record"],
                                   "start_time": r["start_time"], "indicator": ind, "kind": "zone",
                                   "value": float(r[ind]) if ind in r else np.nan,
                                   "threshold": np.nan, "baseline_n": None, "bin": int(r["bin"]),
                                   "zone": z})
                prev = _ZONES[z]
    acols = ["turbine", "record", "start_time", "indicator", "kind", "value", "threshold",
             "baseline_n", "bin", "zone"]
    al = pd.DataFrame(alarms, columns=acols)
    th = pd.DataFrame(th_rows, columns=["turbine", "bin", "indicator", "baseline_n", "log_mean",
                                        "log_std", "threshold"])
    settings = {"n_baseline": int(n_baseline), "min_baseline": int(min_baseline),
                "n_speed_bins": int(n_speed_bins), "n_load_bins": int(n_load_bins),
                "load_column": load_col, "false_alert_rate": float(false_alert_rate),
                "alpha_per_indicator": alpha,
                "rule": "ln(x + c) > mean + t(1-alpha, n-1) std sqrt(1 + 1/n) of ln(x_i + c) over the "
                        "turbine's baseline x_i in its operating bin, c = median(x_i); "
                        "in its operating bin; zone worse than the previous record"}
    return FleetAlarms(al, th, f.drop(columns="_t"), cols, settings)
