"""Combination tones and harmonic combs as hypothesis families of the matcher (private).

Rectangular mesh stiffness makes every mesh a comb of harmonics, and the meshes of one
gearbox modulate each other: the vibration holds the two-mesh products
``m f_a +- n f_b`` (``f_a``, ``f_b`` the first-harmonic mesh frequencies of two stages,
``m, n >= 1``). Each product is a line of kind ``combination`` named
``stageA.mesh.<m>x+stageB.mesh.<n>x`` (or ``-``), matched like every other line: its prior
(:data:`COMBINATION_PRIOR`, below a sideband), the same tolerance, the chance-coincidence
probability of its own kind group (the density of products near it) and a gate (below).

Family evidence
---------------
A family is the set of products of one pair of stages (``stageA.mesh*stageB.mesh``), or
the harmonic comb of one mesh (``stageN.mesh``). Over the searched band its lines cover the
fraction ``q`` (union of the windows where a peak fits a line with closeness >= 0.5);
``N`` peaks were searched and ``k`` of them fit a line of the family. If chance alone placed
the peaks, ``k`` would be binomial ``(N, q)``; the family's collective chance probability is
the tail ``P(X >= k)``. A family is *evident* when ``k >= 2`` and
``P <= FAMILY_CHANCE_MAX``. Gates: a combination line needs its family evident and both of
its stages present (a mesh 1x-3x present, or the stage's comb evident); a mesh harmonic of
order >= 4 needs a 1x-3x of its mesh present or its comb evident (a transfer path can hide
a mesh's low harmonics). ``Identification.family_evidence`` lists every family with
``lines, coverage, peaks, fits, chance_probability, evident``.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
from scipy.stats import binom

#: prior of a combination line (a mesh harmonic or a sideband at the same place wins)
COMBINATION_PRIOR = 0.4
#: a family whose collective chance probability exceeds this explains no peak
FAMILY_CHANCE_MAX = 1e-3
_MESH = re.compile(r"^(?P<stage>.+)\.mesh\.(?P<h>\d+)x$")


def combination_lines(lines: pd.DataFrame, f_hi: float) -> pd.DataFrame:
    """Two-mesh product lines in ``(0, f_hi]`` from the mesh harmonics of a line table.

    Columns as the kinematic table (``name, kind="combination", source, harmonic`` (m + n),
    ``frequency_hz, carrier`` (stage A's harmonic), ``modulation`` (stage B's harmonic),
    ``order`` (+-n)) plus ``family`` (``stageA.mesh*stageB.mesh``)."""
    mesh = lines[lines["kind"] == "mesh"]
    by_stage: dict = {}
    for name, f in zip(mesh["name"], mesh["frequency_hz"].to_numpy(float)):
        m = _MESH.match(str(name))
        if m and f > 0:
            by_stage.setdefault(m.group("stage"), []).append((int(m.group("h")), str(name), float(f)))
    stages = sorted(by_stage, key=lambda s: min(f for h, _, f in by_stage[s] if h == 1)
                    if any(h == 1 for h, _, _ in by_stage[s]) else np.inf)
    rows = []
    for ia, a in enumerate(stages):
        for b in stages[ia + 1:]:
            fam = f"{a}.mesh*{b}.mesh"
            for ha, na, fa in by_stage[a]:
                for hb, nb, fb in by_stage[b]:
                    for sign, fc in (("+", fa + fb), ("-", abs(fa - fb))):
                        if 0 < fc <= f_hi:
                            first, second = (na, nb) if sign == "+" or fa >= fb else (nb, na)
                            rows.append({"name": f"{first}{sign}{second}", "kind": "combination",
                                         "source": fam, "harmonic": ha + hb, "frequency_hz": fc,
                                         "carrier": first, "modulation": second,
                                         "order": hb if sign == "+" else -hb, "alias": None,
                                         "family": fam})
    cols = list(lines.columns) + (["family"] if "family" not in lines.columns else [])
    out = pd.DataFrame(rows)
    if not len(out):
        return pd.DataFrame(columns=cols)
    for c in cols:
        if c not in out:
            out[c] = None
    return out[cols]


def stage_of(name: str) -> str | None:
    """Stage of a mesh-harmonic name (``stage2.mesh.7x -> stage2``), else None."""
    m = _MESH.match(str(name))
    return m.group("stage") if m else None


def _union_coverage(f: np.ndarray, tol: np.ndarray, lo: float, hi: float) -> float:
    if not f.size or hi <= lo:
        return 0.0
    order = np.argsort(f)
    a = np.clip(f[order] - tol[order], lo, hi)
    b = np.clip(f[order] + tol[order], lo, hi)
    covered, end = 0.0, lo
    for x, y in zip(a, b):
        x = max(x, end)
        if y > x:
            covered += y - x
            end = y
    return covered / (hi - lo)


def family_keys(lines: pd.DataFrame) -> np.ndarray:
    """Evidence family of every line: ``stageN.mesh`` for mesh harmonics, the pair family for
    combination lines, None for the rest."""
    out = np.full(len(lines), None, dtype=object)
    kinds = lines["kind"].to_numpy()
    names = lines["name"].astype(str).to_numpy()
    fam = lines["family"].to_numpy(object) if "family" in lines else np.full(len(lines), None)
    for j, (k, nm) in enumerate(zip(kinds, names)):
        if k == "combination":
            out[j] = fam[j]
        elif k == "mesh":
            st = stage_of(nm)
            out[j] = f"{st}.mesh" if st else None
    return out


def family_evidence(peak_hz, line_hz, tolerance_hz, keys, *, band_hz, exclude=None):
    """Collective chance of each family (module notes): per family ``(lines, coverage, fits,
    chance_probability, evident)`` and per line whether its family is evident.

    A peak fits a family when it lies within ``tolerance_hz / sqrt(2 ln 2)`` (closeness >= 0.5)
    of one of its lines; ``exclude`` (bool per line) drops lines from a family (aliases)."""
    fp = np.asarray(peak_hz, float)
    lf = np.asarray(line_hz, float)
    tol = np.asarray(tolerance_hz, float) / np.sqrt(2.0 * np.log(2.0))
    keys = np.asarray(keys, dtype=object)
    use = np.array([k is not None for k in keys]) if exclude is None else \
        np.array([k is not None for k in keys]) & ~np.asarray(exclude, bool)
    lo, hi = float(band_hz[0]), float(band_hz[1])
    n = fp.size
    rows, evident = [], np.zeros(lf.size, dtype=bool)
    for fam in pd.unique(keys[use]):
        sel = use & (keys == fam)
        inside = sel & (lf >= lo) & (lf <= hi)
        q = _union_coverage(lf[inside], tol[inside], lo, hi)
        fits = int(np.count_nonzero(np.any(np.abs(fp[:, None] - lf[None, sel]) <= tol[None, sel],
                                           axis=1))) if n else 0
        p = float(binom.sf(fits - 1, n, q)) if fits > 0 else 1.0
        ok = bool(fits >= 2 and p <= FAMILY_CHANCE_MAX)
        evident[sel] = ok
        rows.append({"family": fam, "lines": int(inside.sum()), "coverage": q, "peaks": n,
                     "fits": fits, "chance_probability": p, "evident": ok})
    return pd.DataFrame(rows, columns=EVIDENCE_COLUMNS), evident


EVIDENCE_COLUMNS = ["family", "lines", "coverage", "peaks", "fits", "chance_probability", "evident"]


def combination_products(peaks_table: pd.DataFrame, lines: pd.DataFrame, *, resolution_hz: float,
                         tolerance_bins: float = 0.5) -> pd.DataFrame:
    """Unexplained peaks at ``a + b`` or ``|a - b|`` of two explained lines.

    The basis is every explained non-sideband match (its line frequency) plus the slow
    modulators of the table (rotor and planet lines, shaft 1X), which may modulate a mesh
    without a peak of their own. A peak is a combination when it is within
    ``tolerance_bins`` resolution bins of one; the closest combination is reported.

    Returns
    -------
    pandas.DataFrame
        ``frequency_hz, a, b, operation ("+" or "-"), combination_hz, error_hz`` (Hz).
    """
    cols = ["frequency_hz", "a", "b", "operation", "combination_hz", "error_hz"]
    if not len(peaks_table):
        return pd.DataFrame(columns=cols)
    ex = peaks_table[peaks_table["explained"] & (peaks_table["kind"] != "sideband")]
    slow = lines[lines["kind"].isin(["rotor", "planet"])
                 | ((lines["kind"] == "shaft") & (lines["harmonic"] == 1))]
    names = list(ex["match"]) + list(slow["name"])
    freqs = np.concatenate([ex["line_frequency_hz"].to_numpy(float), slow["frequency_hz"].to_numpy(float)])
    names, idx = np.unique(np.asarray(names, dtype=object), return_index=True)
    freqs = freqs[idx]
    un = peaks_table[~peaks_table["explained"]]
    if len(freqs) < 2 or not len(un):
        return pd.DataFrame(columns=cols)
    i, j = np.triu_indices(len(freqs), k=0)
    plus = freqs[i] + freqs[j]
    ii, jj = np.triu_indices(len(freqs), k=1)
    minus = np.abs(freqs[ii] - freqs[jj])
    combo = np.concatenate([plus, minus])
    ia = np.concatenate([i, ii])
    ib = np.concatenate([j, jj])
    op = np.array(["+"] * len(plus) + ["-"] * len(minus))
    tol = tolerance_bins * resolution_hz
    rows = []
    for f in un["frequency_hz"].to_numpy(float):
        d = np.abs(combo - f)
        k = int(np.argmin(d))
        if d[k] <= tol:
            a, b = (ia[k], ib[k]) if op[k] == "+" or freqs[ia[k]] >= freqs[ib[k]] else (ib[k], ia[k])
            rows.append({"frequency_hz": f, "a": names[a], "b": names[b], "operation": op[k],
                         "combination_hz": combo[k], "error_hz": f - combo[k]})
    return pd.DataFrame(rows, columns=cols)
