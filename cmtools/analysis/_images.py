"""Folded images in wavelet-packet node spectra (private): found against the record's own
spectrum and named after the line they come from."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from .spectrum import Spectrum

#: a node-spectrum peak is absent from the record when the record's own spectrum holds less
#: than this fraction of its amplitude there
IMAGE_ABSENT_RATIO = 0.5


def _subset_peaks(pk, keep):
    fields = {k: (v[keep] if isinstance(v, np.ndarray) and v.shape == keep.shape else v)
              for k, v in vars(pk).items()}
    return dataclasses.replace(pk, **fields)


def _packet_images(pk, ref: Spectrum, fs: float, level: int) -> dict:
    """Node-spectrum peaks that are folded images of lines outside their node:
    ``{peak frequency: (source frequency, confidence)}`` (Hz).

    A node of level ``L`` is decimated to ``2 W = fs / 2^L`` (``W`` its width), so a line
    at ``f_s`` leaks into node ``k`` at every ``f`` with ``f = +-f_s (mod 2 W)``. A peak at
    ``f`` is such an image when the record's own amplitude spectrum ``ref`` holds less than
    :data:`IMAGE_ABSENT_RATIO` of its amplitude within two bins of ``f`` (the signal has no
    line there) and a line of ``ref`` at least as strong as the peak sits at a congruent
    ``f_s`` outside the node; confidence ``1 - ref(f) / amplitude``."""
    width = fs / 2 / (1 << level)
    period = 2 * width
    fr, ar = ref.frequency_hz, ref.values
    tol = 2 * max(ref.resolution_hz, float(fr[1] - fr[0]))

    def ref_max(f):
        j0, j1 = np.searchsorted(fr, [f - tol, f + tol])
        return float(ar[j0:j1].max()) if j1 > j0 else 0.0

    out = {}
    for f, a in zip(np.asarray(pk.frequency_hz, float), np.asarray(pk.amplitude, float)):
        here = ref_max(f)
        if here >= IMAGE_ABSENT_RATIO * a:
            continue
        node = np.floor(f / width)
        lo, hi = node * width, (node + 1) * width
        best, best_a = None, a
        for sign in (1.0, -1.0):
            for k in range(-(1 << level) - 1, (1 << level) + 2):
                f_s = sign * f + k * period
                if not 0 < f_s < fs / 2 or lo - tol <= f_s <= hi + tol:
                    continue
                a_s = ref_max(f_s)
                if a_s >= best_a:
                    best, best_a = f_s, a_s
        if best is not None:
            out[float(f)] = (best, float(np.clip(1.0 - here / a, 0.0, 1.0)), tol)
    return out


def _name_packet_images(table: pd.DataFrame, images: dict, ref: Spectrum, threshold: float) -> int:
    """Name the image rows of the peaks table (:func:`_packet_images`) after their source:
    ``match = image:<the source peak's identified name, else its frequency>``, kind
    ``image``; in place. Returns how many."""
    named = {float(f): str(m) for f, m, e in zip(table["frequency_hz"], table["match"],
                                                  table["explained"]) if e and isinstance(m, str)
             and float(f) not in images}
    n = 0
    for i in table.index:
        f = float(table.at[i, "frequency_hz"])
        if f not in images:
            continue
        src_f, conf, tol = images[f]
        src = next((nm for fq, nm in named.items() if abs(fq - src_f) <= tol), f"{src_f:.4f}Hz")
        table.loc[i, ["match", "kind", "harmonic", "line_frequency_hz", "error_hz", "tolerance_hz",
                      "confidence", "explained", "family", "p_coincidence", "family_support"]] = [
            f"image:{src}", "image", 1, f, 0.0, tol, conf, conf >= threshold, "image", np.nan, 0]
        n += 1
    return n
