"""Streaming, zero-phase anti-alias decimation (multi-stage linear-phase FIR).

Each stage is a symmetric (linear-phase) Kaiser-window FIR of odd length ``2K + 1``
evaluated *centred* on the kept samples: ``y[m] = sum_i h[i] x[m r + i - K]``. That is the
linear-phase filter with its group delay removed, so outputs are time-aligned with the
input (zero phase: no lag between channels or against the wind input) while the record is
still processed block by block with a look-ahead of ``K`` samples. The record ends are
padded with their edge values. Memory per stage: one block plus ``2K`` samples.

Stage design: the last stage (factor 2 when possible) has its pass band up to
``passband_fraction * fs_out`` and its stop band from the output Nyquist frequency
``fs_out/2``; earlier stages only need to keep their aliases out of ``[0, fs_out/2]``
(stop band from ``fs_stage_out - fs_out/2``). Attenuation: ``attenuation_db`` (default
100 dB) in every stop band.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from cmtools.simulation._kernel import HAVE_NUMBA

__all__ = ["StreamingDecimator", "plan_stages"]

if HAVE_NUMBA:
    import numba

    @numba.njit(cache=True, fastmath=True, nogil=True)
    def _fir_numba(buf, h, r, start, nout, out):
        # symmetric taps (linear phase): h[i] = h[N-1-i], half the multiplications; the
        # pairs with a non-zero tap are added in order of i, four per pass over the
        # channels (the same sums as one per pass over all pairs: a zero pair adds an
        # exact 0; a quarter of the loads and stores of the output row)
        nt = h.shape[0]
        kh = (nt - 1) // 2
        nc = buf.shape[1]
        act = np.empty(max(kh, 1), np.int64)     # pairs with a non-zero tap, in order
        npair = 0
        for i in range(kh):
            if h[i] != 0.0:
                act[npair] = i
                npair += 1
        for mi in range(nout):
            base = start + mi * r
            hc = h[kh]
            for c in range(nc):
                out[mi, c] = hc * buf[base + kh, c]
            q = 0
            while q + 4 <= npair:
                ia, ib, ic, idd = act[q], act[q + 1], act[q + 2], act[q + 3]
                ha, hb, hc4, hd = h[ia], h[ib], h[ic], h[idd]
                a0, a1 = base + ia, base + nt - 1 - ia
                b0, b1 = base + ib, base + nt - 1 - ib
                c0, c1 = base + ic, base + nt - 1 - ic
                d0, d1 = base + idd, base + nt - 1 - idd
                for c in range(nc):
                    acc = out[mi, c]
                    acc += ha * (buf[a0, c] + buf[a1, c])
                    acc += hb * (buf[b0, c] + buf[b1, c])
                    acc += hc4 * (buf[c0, c] + buf[c1, c])
                    acc += hd * (buf[d0, c] + buf[d1, c])
                    out[mi, c] = acc
                q += 4
            while q < npair:
                i = act[q]
                hi = h[i]
                r0 = base + i
                r1 = base + nt - 1 - i
                for c in range(nc):
                    out[mi, c] += hi * (buf[r0, c] + buf[r1, c])
                q += 1
else:  # pragma: no cover
    _fir_numba = None


def _fir_numpy(buf, h, r, start, nout, out):
    out[:] = 0.0
    stop = start + (nout - 1) * r + 1
    for i, hi in enumerate(h):
        out += hi * buf[start + i:stop + i:r]


def plan_stages(factor: int) -> list[int]:
    """Split an integer decimation ``factor`` into stage factors, last stage small."""
    if factor < 1:
        raise ValueError("factor must be >= 1")
    if factor == 1:
        return []
    last = 2 if factor % 2 == 0 else min(p for p in range(2, factor + 1) if factor % p == 0)
    rest, stages = factor // last, []
    while rest > 1:
        d = max(q for q in range(2, min(rest, 10) + 1) if rest % q == 0) if any(
            rest % q == 0 for q in range(2, min(rest, 10) + 1)) else rest
        stages.append(d)
        rest //= d
    return stages + [last]


class _Stage:
    def __init__(self, h, r, engine):
        self.h = np.ascontiguousarray(h, dtype=float)
        self.r = int(r)
        self.K = (len(h) - 1) // 2
        self.buf = None
        self.buf_start = 0
        self.m_next = 0
        self.n_in = 0
        self.fir = _fir_numba if (engine == "numba" and HAVE_NUMBA) else _fir_numpy

    def _run(self, m_max):
        nout = m_max - self.m_next + 1
        if nout <= 0:
            return np.zeros((0, self.buf.shape[1]))
        out = np.empty((nout, self.buf.shape[1]))
        start = self.m_next * self.r - self.K - self.buf_start
        self.fir(self.buf, self.h, self.r, start, nout, out)
        self.m_next = m_max + 1
        keep = self.m_next * self.r - self.K
        self.buf = self.buf[keep - self.buf_start:]
        self.buf_start = keep
        return out

    def process(self, x):
        if x.shape[0] == 0:
            return np.zeros((0, x.shape[1]))
        if self.buf is None:
            self.buf = np.concatenate([np.repeat(x[:1], self.K, axis=0), x])
            self.buf_start = -self.K
        else:
            self.buf = np.concatenate([self.buf, x])
        self.n_in += x.shape[0]
        end = self.buf_start + self.buf.shape[0]
        m_max = (end - 1 - self.K) // self.r
        return self._run(m_max)

    def finish(self):
        if self.buf is None:
            return None
        m_final = -(-self.n_in // self.r) - 1
        end = self.buf_start + self.buf.shape[0]
        need = m_final * self.r + self.K + 1 - end
        if need > 0:
            self.buf = np.concatenate([self.buf, np.repeat(self.buf[-1:], need, axis=0)])
        return self._run(m_final)


class StreamingDecimator:
    """Block-by-block anti-alias decimation of several channels by an integer factor.

    Parameters
    ----------
    fs_in_hz : float
        Input sample rate, Hz.
    factor : int
        Integer decimation factor; output rate ``fs_in_hz / factor``.
    attenuation_db : float
        Stop-band attenuation, dB.
    passband_fraction : float
        Pass-band edge as a fraction of the output rate (0.4: flat to 0.4 fs_out).
    engine : {"numba", "numpy"}
        Implementation of the FIR loops.
    """

    def __init__(self, fs_in_hz, factor, *, attenuation_db=100.0, passband_fraction=0.4,
                 engine="numba"):
        self.factor = int(factor)
        self.fs_in_hz = float(fs_in_hz)
        self.fs_out_hz = self.fs_in_hz / self.factor
        self.passband_hz = passband_fraction * self.fs_out_hz if self.factor > 1 else 0.5 * self.fs_in_hz
        self.stages = []
        fs = self.fs_in_hz
        plan = plan_stages(self.factor)
        for i, r in enumerate(plan):
            fs_o = fs / r
            if i == len(plan) - 1:
                f_pass, f_stop = self.passband_hz, 0.5 * self.fs_out_hz
            else:
                f_pass, f_stop = 0.5 * self.fs_out_hz, fs_o - 0.5 * self.fs_out_hz
            n, beta = signal.kaiserord(attenuation_db, (f_stop - f_pass) / (0.5 * fs))
            n = n + 1 if n % 2 == 0 else n
            h = signal.firwin(n, 0.5 * (f_pass + f_stop), window=("kaiser", beta), fs=fs)
            # a stage cut at a quarter of its input rate is a half-band filter: every
            # second tap is sin(k pi) = 0 up to rounding (~1e-17 of the centre tap); exact
            # zeros let the FIR loops skip those pairs (half the work of such a stage)
            h[np.abs(h) <= 1e-14 * np.abs(h).max()] = 0.0
            self.stages.append(_Stage(h, r, engine))
            fs = fs_o

    @property
    def taps(self) -> list[int]:
        """Number of taps of each stage."""
        return [len(s.h) for s in self.stages]

    def process(self, block: np.ndarray, start: int = 0) -> np.ndarray:
        """Feed ``block`` (n_samples x n_channels) to stage ``start`` onwards; return the
        outputs now complete (``start=1`` when the first stage runs elsewhere)."""
        y = np.asarray(block, dtype=float)
        for st in self.stages[start:]:
            y = st.process(y)
        return y

    def finish(self, start: int = 0, carry=None) -> np.ndarray:
        """Flush the look-ahead at the end of the record; return the last outputs.

        ``carry``: the final outputs of stage ``start - 1`` when it ran elsewhere.
        """
        for st in self.stages[start:]:
            head = st.process(carry) if carry is not None and carry.shape[0] else None
            tail = st.finish()
            parts = [p for p in (head, tail) if p is not None and p.shape[0]]
            carry = np.concatenate(parts) if parts else None
        return carry if carry is not None else np.zeros((0, 0))

    def response(self, frequency_hz) -> np.ndarray:
        """Overall magnitude response (before aliasing) at ``frequency_hz`` (Hz)."""
        f = np.asarray(frequency_hz, float)
        out = np.ones_like(f)
        fs = self.fs_in_hz
        for st in self.stages:
            _, hh = signal.freqz(st.h, worN=f, fs=fs)
            out = out * np.abs(hh)
            fs = fs / st.r
        return out
