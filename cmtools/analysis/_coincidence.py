"""Private helpers of :mod:`cmtools.analysis.identify`: chance-coincidence probability of a
line match and the family support that a high harmonic or a sideband needs.

Coincidence
-----------
A rich drivetrain table holds dense combs (50 harmonics of a 1.45 Hz shaft, a dozen sidebands
around each mesh), so a peak of any origin has a fair chance of falling within the tolerance
of *some* line of a kind. For line ``j`` of kind group ``G`` (the rotation lines of
components -- shaft and rotor orders, planet spin and pass -- form one group; mesh, bearing
and sideband lines one group each; aliases, lines at the very frequency of a line with a
higher prior, are left out) the probability that a peak
at a random frequency near ``f_j`` falls within the tolerance window of any line of ``G``
is the covered fraction of the local window (Poisson approximation for overlapping windows)::

    p_j = 1 - exp(-sum_{k in G, f_k in window_j} 2 tol_k / width(window_j))
    window_j = [max(0, f_j - W_j), f_j + W_j],  W_j = max(0.1 f_j, 20 tol_j)

(line ``j`` itself included, so a lone line has ``p ~ tol / W <= 0.05``).

Family support
--------------
A line is *present* when the current assignment gives it a provisional confidence of at
least half the reporting threshold. A line needs support when it is

- a shaft or rotor harmonic of order ``h >= 4``: its 1x and 2x must be present and, for
  ``h > 5``, at least half of the lower orders of the source in the table too (a harmonic
  comb, as looseness or misalignment make it, not an isolated high order);
- a mesh harmonic of order ``h >= 4``: one of the mesh's 1x to 3x must be present (a
  transfer path may hide the 1x of a mesh whose harmonics are strong), or the mesh's
  harmonic comb must be evident: so many peaks fit it that chance is ruled out
  (:func:`cmtools.analysis._combinations.family_evidence`);
- a bearing-defect harmonic (2x, 3x): the defect line's 1x must be present;
- a sideband: its carrier must be present;
- a combination tone ``m f_a +- n f_b`` (:mod:`._combinations`): its family of products
  must be evident, and each of its two stages present (a mesh 1x-3x, or an evident comb).

An unsupported line keeps :data:`UNSUPPORTED_FACTOR` of its confidence (always below the
default threshold); every other line keeps all of it.
"""

from __future__ import annotations

import re

import numpy as np

#: confidence factor of a line whose family does not support it
UNSUPPORTED_FACTOR = 0.2
#: shaft/rotor and mesh harmonics from this order on need family support
SUPPORT_FROM_ORDER = 4
#: shaft/rotor harmonics above this order need a comb (half the lower orders present)
COMB_ABOVE_ORDER = 5
_GROUP = {"shaft": "rotation", "rotor": "rotation", "planet": "rotation"}
_SUFFIX = re.compile(r"\.(\d+)[xp]$")


def coincidence_probability(frequency_hz, tolerance_hz, kinds, *, counted=None,
                            rel_window: float = 0.1, min_window_tols: float = 20.0) -> np.ndarray:
    """Probability that a random peak near each line falls within the tolerance of any line
    of the same kind group (module notes). Arrays in Hz; ``counted`` (bool per line, default
    all) selects the lines that make up the density. Returns one value per line."""
    f = np.asarray(frequency_hz, float)
    tol = np.asarray(tolerance_hz, float)
    counted = np.ones(len(f), dtype=bool) if counted is None else np.asarray(counted, bool)
    groups = np.array([_GROUP.get(k, k) for k in kinds], dtype=object)
    p = np.zeros(len(f))
    for g in np.unique(groups):
        idx = np.flatnonzero(groups == g)
        src = idx[counted[idx]]
        order = src[np.argsort(f[src])]
        fs, cover = f[order], np.concatenate([[0.0], np.cumsum(2.0 * tol[order])])
        w = np.maximum(rel_window * f[idx], min_window_tols * tol[idx])
        lo, hi = np.maximum(f[idx] - w, 0.0), f[idx] + w
        a = np.searchsorted(fs, lo, side="left")
        b = np.searchsorted(fs, hi, side="right")
        p[idx] = 1.0 - np.exp(-(cover[b] - cover[a]) / np.maximum(hi - lo, 1e-12))
    return p


def aliases(frequency_hz, prior) -> np.ndarray:
    """Lines at the frequency (within 1e-6 relative) of a line with a higher prior, e.g. the
    32nd order of a 32-tooth gear's shaft (its mesh) or the planet pass of three planets (the
    rotor's 3P). The kept line names the frequency; the aliases are no candidates."""
    f = np.asarray(frequency_hz, float)
    prior = np.asarray(prior, float)
    order = np.argsort(f, kind="stable")
    fs = f[order]
    out = np.zeros(len(f), dtype=bool)
    start = 0
    for k in range(1, len(fs) + 1):
        if k == len(fs) or fs[k] - fs[start] > 1e-6 * max(fs[start], 1e-12):
            group = order[start:k]
            if len(group) > 1:    # keep the highest prior (first in table order on a tie)
                out[group] = True
                out[group[np.argmax(prior[group])]] = False
            start = k
    return out


def family_support(table, *, present_from: float, resolution_hz: float, locked_tolerance: float):
    """Support of each assigned peak by the other matches of its family (identify's notes).

    ``table``: the provisional peaks table (``family``, ``confidence`` before support,
    ``p_coincidence`` = p_j, ``_gate``, ``error_hz``, ``line_frequency_hz``). A member is a
    match of the family with confidence >= ``present_from``; it supports line ``j`` (gate 1)
    when their relative errors agree within ``hypot(res / f_j, res / f_m, locked_tolerance)``
    (one speed, one slip per family). Returns ``(k, p_eff)``: the number of supporters used
    (at most two, those with the highest ``p_m``) and ``p_j * prod p_m``.
    """
    pre = table["confidence"].to_numpy(float)
    pj = np.clip(np.nan_to_num(table["p_coincidence"].to_numpy(float), nan=1.0), 1e-12, 1.0)
    fam = table["family"].to_numpy(object)
    member = table["family"].notna().to_numpy() & (pre >= present_from)
    supported = table["_gate"].to_numpy(float) == 1.0
    f_line = table["line_frequency_hz"].to_numpy(float)
    rel_err = table["error_hz"].to_numpy(float) / f_line
    k = np.zeros(len(pre), dtype=int)
    p_eff = pj.copy()
    for f in set(fam[member]):
        rows = np.flatnonzero(member & (fam == f))
        for j in np.flatnonzero(supported & (fam == f)):
            m = rows[rows != j]
            agree = np.abs(rel_err[m] - rel_err[j]) <= np.sqrt(
                (resolution_hz / f_line[j]) ** 2 + (resolution_hz / f_line[m]) ** 2 + locked_tolerance ** 2)
            others = np.sort(pj[m[agree]])[::-1][:2]
            k[j] = len(others)
            p_eff[j] = pj[j] * float(np.prod(others))
    return k, p_eff


def _order(h) -> int:
    """Harmonic order of a table row (1 where the table has none)."""
    try:
        return int(h) if np.isfinite(float(h)) else 1
    except (TypeError, ValueError):
        return 1


def family_key(name: str) -> str:
    """Harmonic family of a line name: ``shaft1.30x -> shaft1``, ``stage1.mesh.2x -> stage1.mesh``."""
    return _SUFFIX.sub("", name)


class SupportRules:
    """Which lines need support, and from which other lines ((line, supporter) index pairs)."""

    def __init__(self, names, kinds, harmonics, carriers, modulations=None):
        n = len(names)
        modulations = carriers if modulations is None else modulations
        self.n = n
        harm = np.array([_order(h) for h in harmonics], dtype=int)
        index = {nm: j for j, nm in enumerate(names)}
        by_family: dict = {}
        for j, (nm, k) in enumerate(zip(names, kinds)):
            if k != "sideband":
                by_family.setdefault((family_key(nm), k), {})[harm[j]] = j
        self.needs = np.zeros(n, dtype=bool)
        self.missing = np.zeros(n, dtype=bool)       # a required line is not in the table
        self.n_required = np.zeros(n)
        self.n_comb = np.zeros(n)
        self.is_mesh = np.zeros(n, dtype=bool)
        req, any_of, comb = ([], []), ([], []), ([], [])   # (row, column) pairs
        any_b = ([], [])            # a combination's second stage: one of its 1x-3x
        self.is_combination = np.zeros(n, dtype=bool)

        def add(rel, j, cols):
            rel[0].extend([j] * len(cols))
            rel[1].extend(cols)

        for j, (nm, k) in enumerate(zip(names, kinds)):
            h = harm[j]
            if k == "combination":   # both stages: one of their mesh 1x-3x present
                self.needs[j] = True
                self.is_combination[j] = True
                for rel, parent in ((any_of, carriers[j]), (any_b, modulations[j])):
                    fam = by_family.get((family_key(str(parent)), "mesh"), {})
                    add(rel, j, [i for o, i in fam.items() if o <= 3])
                continue
            if k == "sideband":
                c = index.get(carriers[j]) if isinstance(carriers[j], str) else None
                self.needs[j] = True
                self.missing[j] = c is None
                add(req, j, [c] if c is not None else [])
                self.n_required[j] = 1
            elif k == "bearing" and h >= 2:    # a defect line's harmonic needs its 1x
                one = by_family.get((family_key(nm), k), {}).get(1)
                self.needs[j] = True
                self.missing[j] = one is None
                add(req, j, [one] if one is not None else [])
                self.n_required[j] = 1
            elif k in ("shaft", "rotor", "mesh") and h >= SUPPORT_FROM_ORDER:
                fam = by_family.get((family_key(nm), k), {})
                self.needs[j] = True
                if k == "mesh":       # no 1x-3x in the table: never supported
                    self.is_mesh[j] = True
                    add(any_of, j, [i for o, i in fam.items() if o <= 3])
                    continue
                base = [fam.get(1), fam.get(2)]
                self.missing[j] = None in base
                add(req, j, [i for i in base if i is not None])
                self.n_required[j] = 2
                if h > COMB_ABOVE_ORDER:
                    lower = [i for o, i in fam.items() if o < h]
                    add(comb, j, lower)
                    self.n_comb[j] = len(lower)

        self._rel = [(np.asarray(r, dtype=np.intp), np.asarray(c, dtype=np.intp))
                     for r, c in (req, any_of, comb, any_b)]

    def _count(self, which: int, x: np.ndarray) -> np.ndarray:
        rows, cols = self._rel[which]
        return np.bincount(rows, weights=x[cols], minlength=self.n)

    def factor(self, present: np.ndarray, evident: np.ndarray | None = None) -> np.ndarray:
        """Gate factor per line (1 or :data:`UNSUPPORTED_FACTOR`) given the present lines and
        the lines whose family is evident (its collective chance probability is small)."""
        x = np.asarray(present, float)
        e = np.zeros(self.n, dtype=bool) if evident is None else np.asarray(evident, bool)
        xe = np.maximum(x, e.astype(float))
        ok = ~self.missing & (self._count(0, x) >= self.n_required)
        ok &= ~self.is_mesh | (self._count(1, x) > 0) | e
        ok &= ~self.is_combination | (e & (self._count(1, xe) > 0) & (self._count(3, xe) > 0))
        ok &= self._count(2, x) >= 0.5 * self.n_comb
        return np.where(self.needs & ~ok, UNSUPPORTED_FACTOR, 1.0)
