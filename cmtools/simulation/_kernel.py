"""Newmark-beta (average acceleration) stepping kernels: numba (plain loops) and numpy.

Both advance ``M a + C v + (K0 + sum_j dk_j(t) u_j u_j^T) x = B g(t)`` in acceleration form
with precomputed ``W = [-S0^-1 K0, -S0^-1 C, -Z, S0^-1 B]``, ``Z = S0^-1 U``,
``G = U^T Z`` (``S0 = M + h/2 C + h^2/4 K0``) and the exact rank-m Woodbury correction
``a = y - Z (I + D G)^-1 D U^T y``, ``D = diag(h^2/4 dk)``. Each step:

1. predictors ``xt = x + h v + h^2/4 a``, ``vt = v + h/2 a``;
2. ``y = W [xt, vt, dk * U^T xt, g(t)]`` (one matrix-vector product);
3. Woodbury correction (an m x m solve; no pivoting while ``||D G|| < 1/2``, which makes
   the matrix diagonally dominant, partial pivoting otherwise);
4. ``x = xt + h^2/4 a``, ``v = vt + h/2 a``.

Per step the kernel first writes the requested outputs of the current state (time
``k h``) into row ``s`` of the block buffer, then advances to ``(k+1) h``. With ``r1 > 0``
the first (centred, linear-phase) decimation stage is fused into the loop: each output
sample goes into a short ring of the last N samples and every ``r1``-th step one stage-1
output is formed from it; only the decimated rows reach memory (``out1``); ``buf`` is
then a one-row scratch. ``ring`` and ``out1`` may have more columns than there are outputs
(padding to whole vector iterations of the FIR channel loop; the extra columns stay zero and
are not returned). The FIR adds the symmetric tap pairs in order, four per pass over the
channels; rows are written by 2-D indexing (no per-step row views).

Output terms index the flat vector ``[a, v, x, k_j u_j.x, k_j, u_j.x, g]`` (state, mesh
force, mesh stiffness, mesh deflection, load amplitudes); see :func:`flat_offsets`. Term
``r < n_outputs`` is the first term of output ``r`` (assigned), later terms add to output
``t_row[t]`` (unsigned index arrays). The mesh deflections ``U^T x`` of a new state come
from the step's own products, ``U^T xt + h^2/4 (U^T y - G w)``, carried across blocks in
``uxs`` (computed directly only for the initial state).
Mesh modes: 0 constant, 1 periodic table (linear interpolation), 2 rectangular, weighted
by the hat function of the neighbouring steps centred on the step time (a switching
instant between two steps is not rounded to a step, so second-order convergence is kept,
and the wave's harmonics near multiples of the step rate, which the step grid would alias
into the output band, are attenuated by sinc^2).
"""

from __future__ import annotations

import math

import numpy as np

try:  # numba is a core dependency, but the package must work without it
    import numba as _numba
except Exception:  # pragma: no cover - exercised by forcing engine="numpy"
    _numba = None

__all__ = ["HAVE_NUMBA", "step_block_numba", "step_block_numpy", "fir_tail_numba",
           "put_rows_numba", "cholesky_solve_stack_numba",
           "mesh_dk_numpy", "rect_fraction_numpy", "load_numpy", "flat_offsets"]

HAVE_NUMBA = _numba is not None


def _fir_push(vals, h1, r1, hist, out1, fstate):
    """Push the next input sample ``vals`` into the centred FIR decimator (stage 1).

    Output ``m`` is ``sum_i h1[i] x[m r1 + i - K]`` (``N = 2K + 1`` symmetric taps); it is
    computed when its last input ``x[m r1 + K]`` arrives, from the ring ``hist`` of the
    last ``N`` inputs, with the symmetric pairs ``h1[i] (x[t - 2K + i] + x[t - i])``, and
    written to ``out1[fstate[0]]``. State ``fstate = [rows written, ring position,
    pushes so far, push count of the next output]`` (initially ``[0, 0, 0, 2K]``); the
    first push is the sample ``t = -K``.
    """
    nt = h1.shape[0]
    kh = (nt - 1) // 2
    nc = vals.shape[0]
    pos = fstate[1]
    cnt = fstate[2]
    for o in range(nc):
        hist[pos, o] = vals[o]
    if cnt == fstate[3]:
        row = fstate[0]
        im = pos - kh
        if im < 0:
            im += nt
        hc = h1[kh]
        for o in range(nc):
            out1[row, o] = hc * hist[im, o]
        for i in range(kh):
            i_old = pos - 2 * kh + i
            if i_old < 0:
                i_old += nt
            i_new = pos - i
            if i_new < 0:
                i_new += nt
            hi = h1[i]
            for o in range(nc):
                out1[row, o] += hi * (hist[i_old, o] + hist[i_new, o])
        fstate[0] = row + 1
        fstate[3] += r1
    pos += 1
    if pos == nt:
        pos = 0
    fstate[1] = pos
    fstate[2] = cnt + 1


def _hat_cdf(z):
    """Integral of the unit hat ``max(0, 1 - |s|)`` from -1 to ``z`` (clipped to [-1, 1])."""
    if z <= -1.0:
        return 0.0
    if z >= 1.0:
        return 1.0
    if z <= 0.0:
        return 0.5 * (1.0 + z) * (1.0 + z)
    return 1.0 - 0.5 * (1.0 - z) * (1.0 - z)


def _rect_fraction(ph, fh, d):
    """Weight of the high level of a rectangular mesh wave seen by a step.

    The wave is high on ``[0, d)`` of each period (phase units) and the step at phase ``ph``
    (step length ``fh`` periods) sees it through the hat function of width ``2 fh``
    centred on ``ph``, the linear-interpolation basis of the step grid. Against the plain
    step-window average this keeps a switching instant between two steps to second order
    and, unlike it, attenuates the wave's harmonics near multiples of the step rate (which
    the step grid aliases into the output band) by sinc^2 instead of sinc.
    """
    w = 0.0
    for sh in range(-1, 2):
        w += _hat_cdf((sh + d - ph) / fh) - _hat_cdf((sh - ph) / fh)
    return w


def rect_fraction_numpy(ph, fh, d):
    """:func:`_rect_fraction` for an array of phases ``ph``."""
    ph = np.asarray(ph, float)
    w = np.zeros(ph.shape)
    for sh in (-1.0, 0.0, 1.0):
        for edge, sign in ((sh + d, 1.0), (sh, -1.0)):
            z = np.clip((edge - ph) / fh, -1.0, 1.0)
            w += sign * np.where(z <= 0.0, 0.5 * (1.0 + z) ** 2, 1.0 - 0.5 * (1.0 - z) ** 2)
    return w


def _fir_tail(count, vals, h1, r1, ring, out1, fstate):
    """Push the edge value ``vals`` ``count`` times (end-of-record padding)."""
    for _ in range(count):
        _fir_push(vals, h1, r1, ring, out1, fstate)


def _step_block(k0, nsteps, h, x, v, a, W, Z, UT, G, gabs, loads, lstep, kmean, grp,
                mode, fh, delay, tables, duty, dhi, dlo, phase, cyc, t_row, t_off, t_coef,
                need_mesh, uxs, buf, h1, r1, ring, out1, fstate, ptab, pw, Wp, fcol,
                u_ptr, u_idx, u_val):
    n = x.shape[0]
    m = UT.shape[0]          # rank-1 terms (meshes with identical vectors share one)
    mm = mode.shape[0]       # meshes
    nw = W.shape[1]
    p = nw - 2 * n - m
    nl = loads.shape[0]
    ntab = tables.shape[1]
    nterm = t_row.shape[0]
    nout = buf.shape[1]
    nt1 = h1.shape[0]
    kh1 = (nt1 - 1) // 2
    iold = np.empty(max(kh1, 1), np.uint64)   # ring rows of the symmetric tap pairs
    inew = np.empty(max(kh1, 1), np.uint64)
    # pairs with a non-zero tap, in order (a half-band stage has every second tap 0: a
    # zero pair only adds an exact 0, so skipping it changes no bit)
    act = np.empty(max(kh1, 1), np.int64)
    hact = np.empty(max(kh1, 1))
    npair = 0
    for i in range(kh1):
        if h1[i] != 0.0:
            act[npair] = i
            hact[npair] = h1[i]
            npair += 1
    ncp = ring.shape[1]      # FIR channels: nout padded for whole vector iterations
    bh = 0.25 * h * h
    gh = 0.5 * h
    sv = np.empty(nw)
    y = np.empty(n)
    g = np.empty(p)
    dk = np.empty(m)
    dkm = np.empty(mm)
    uxp = np.empty(m)        # U^T xt (predictor)
    uty = np.empty(m)        # U^T y (before the Woodbury correction)
    c = np.empty(m)
    w = np.empty(m)
    A = np.empty((m, m))
    acol = phase[0]
    rcol = phase[1]
    npat = ptab.shape[0]     # level matrices (0: Woodbury at every step)
    nwp = Wp.shape[2]
    sv2 = np.empty(nwp)
    f_row = fstate[0]
    f_pos = fstate[1]
    f_cnt = fstate[2]
    f_due = fstate[3]
    # flat state [a, v, x, k u.x, k, u.x, g]: outputs index it without branches
    st = np.zeros(3 * n + 3 * mm + p)
    for i in range(n):
        st[i] = a[i]
        st[n + i] = v[i]
        st[2 * n + i] = x[i]
    n2 = 2 * n
    n3 = 3 * n
    for s in range(nsteps + 1):
        k = k0 + s
        # loads at time k h
        if nl > 0:
            q = k * lstep
            i0 = int(q)
            fr = q - i0
            if i0 >= nl - 1:
                i0 = nl - 1
                fr = 0.0
                for i in range(p):
                    g[i] = loads[i0, i]
            else:
                for i in range(p):
                    g[i] = loads[i0, i] * (1.0 - fr) + loads[i0 + 1, i] * fr
        else:
            for i in range(p):
                g[i] = 0.0
        # mesh stiffness variation at time k h: mesh phase from the step (constant speed)
        # or from the reference angle carried as load column phase[0] (revolutions, its
        # rate in phase[1], rev/s; cyc = mesh cycles per revolution)
        code = 0
        at_level = npat > 0
        for j in range(mm):
            md = mode[j]
            if md == 0:
                dkm[j] = 0.0
            else:
                if acol >= 0:
                    ph = g[acol] * cyc[j] - delay[j]
                    fj = g[rcol] * cyc[j] * h
                else:
                    ph = k * fh[j] - delay[j]
                    fj = fh[j]
                ph -= math.floor(ph)
                if ph >= 1.0:
                    ph = 0.0
                if md == 1:
                    q = ph * ntab
                    i0 = int(q)
                    fr = q - i0
                    i1 = i0 + 1
                    if i1 == ntab:
                        i1 = 0
                    dkm[j] = tables[j, i0] * (1.0 - fr) + tables[j, i1] * fr
                    at_level = False
                else:
                    # rectangle weighted by the hat of the neighbouring steps (see
                    # _rect_fraction); the window [ph - fh, ph + fh] is mostly inside
                    # one level
                    d = duty[j]
                    if ph >= fj and ph + fj <= d:
                        dkm[j] = dhi[j]
                        code += pw[j]
                    elif ph >= d + fj and ph + fj <= 1.0:
                        dkm[j] = dlo[j]
                    else:                          # the window holds a switching instant
                        dkm[j] = dlo[j] + (dhi[j] - dlo[j]) * _rect_fraction(ph, fj, d)
                        at_level = False
        for j in range(m):
            dk[j] = 0.0
        for j in range(mm):
            dk[grp[j]] += dkm[j]
        if s > 0 and at_level:
            # ---- every rectangular mesh at one of its levels: the step matrix of this
            # level pattern, y = Wp[q] [xt, vt, g] (no Woodbury correction)
            q = ptab[code]
            for i in range(n):
                ai = st[i]
                vi = st[n + i]
                sv2[i] = st[n2 + i] + h * vi + bh * ai
                sv2[n + i] = vi + gh * ai
            for i in range(fcol.shape[0]):      # load columns with a non-zero vector
                sv2[n2 + i] = g[fcol[i]]
            for r in range(n):
                acc = 0.0
                for i in range(nwp):
                    acc += Wp[q, r, i] * sv2[i]
                y[r] = acc
            for i in range(n):
                st[i] = y[i]
                st[n2 + i] = sv2[i] + bh * y[i]
                st[n + i] = sv2[n + i] + gh * y[i]
            if need_mesh:                  # U^T x of the new state, sparse rows of U^T
                for j in range(m):
                    acc = 0.0
                    for e in range(u_ptr[j], u_ptr[j + 1]):
                        acc += u_val[e] * st[n2 + u_idx[e]]
                    uxs[j] = acc
        elif s > 0:
            # ---- advance from (k-1) h to k h: y = W [xt, vt, dk * U^T xt, g]
            for i in range(n):
                ai = st[i]
                vi = st[n + i]
                sv[i] = st[n2 + i] + h * vi + bh * ai
                sv[n + i] = vi + gh * ai
            for j in range(m):
                acc = 0.0
                for i in range(n):
                    acc += UT[j, i] * sv[i]
                uxp[j] = acc
                sv[2 * n + j] = acc * dk[j]
            for i in range(p):
                sv[2 * n + m + i] = g[i]
            for r in range(n):
                acc = 0.0
                for i in range(nw):
                    acc += W[r, i] * sv[i]
                y[r] = acc
            if m > 0:
                for j in range(m):
                    acc = 0.0
                    for i in range(n):
                        acc += UT[j, i] * y[i]
                    uty[j] = acc
                    dj = bh * dk[j]
                    c[j] = dj * acc
                    for l in range(m):
                        A[j, l] = dj * G[j, l]
                    A[j, j] += 1.0
                # ||D G||_inf < 1/2 makes I + D G strictly diagonally dominant: Gaussian
                # elimination without pivoting is then stable (the usual case: h^2/4 dk
                # is small against the effective mass); otherwise partial pivoting
                nrm = 0.0
                for j in range(m):
                    e = abs(bh * dk[j]) * gabs[j]
                    if e > nrm:
                        nrm = e
                if nrm < 0.5:
                    for col in range(m):
                        inv = 1.0 / A[col, col]
                        for r in range(col + 1, m):
                            f = A[r, col] * inv
                            for l in range(col, m):
                                A[r, l] -= f * A[col, l]
                            c[r] -= f * c[col]
                else:
                    for col in range(m):
                        piv = col
                        best = abs(A[col, col])
                        for r in range(col + 1, m):
                            if abs(A[r, col]) > best:
                                best = abs(A[r, col])
                                piv = r
                        if piv != col:
                            for l in range(m):
                                tmp = A[col, l]
                                A[col, l] = A[piv, l]
                                A[piv, l] = tmp
                            tmp = c[col]
                            c[col] = c[piv]
                            c[piv] = tmp
                        inv = 1.0 / A[col, col]
                        for r in range(col + 1, m):
                            f = A[r, col] * inv
                            for l in range(col, m):
                                A[r, l] -= f * A[col, l]
                            c[r] -= f * c[col]
                for col in range(m - 1, -1, -1):
                    acc = c[col]
                    for l in range(col + 1, m):
                        acc -= A[col, l] * w[l]
                    w[col] = acc / A[col, col]
                for r in range(n):
                    acc = y[r]
                    for j in range(m):
                        acc -= Z[r, j] * w[j]
                    y[r] = acc
                if need_mesh:
                    # mesh deflections of the new state from the products above:
                    # U^T x = U^T xt + h^2/4 U^T (y - Z w) = U^T xt + h^2/4 (U^T y - G w)
                    for j in range(m):
                        acc = uty[j]
                        for l in range(m):
                            acc -= G[j, l] * w[l]
                        uxs[j] = uxp[j] + bh * acc
            for i in range(n):
                st[i] = y[i]
                st[n2 + i] = sv[i] + bh * y[i]
                st[n + i] = sv[n + i] + gh * y[i]
        if s == nsteps:
            break
        # ---- outputs of the state at time k h
        if need_mesh:
            if k == 0:                   # initial state: no step yet, the product itself
                for j in range(m):
                    acc = 0.0
                    for i in range(n):
                        acc += UT[j, i] * st[n2 + i]
                    uxs[j] = acc
            for j in range(mm):
                kt = kmean[j] + dkm[j]
                ux = uxs[grp[j]]
                st[n3 + j] = kt * ux
                st[n3 + mm + j] = kt
                st[n3 + 2 * mm + j] = ux
        for i in range(p):
            st[n3 + 3 * mm + i] = g[i]
        # the output row: the fused FIR's ring slot, else the block buffer (explicit 2-D
        # indexing, no row views). Term r < nout is the first term of row r (assigned),
        # later terms add to row t_row[t]; unsigned indices: no negative-index fix-up
        if r1 > 0 and k > 0:
            for r in range(nout):
                ring[f_pos, r] = t_coef[r] * st[t_off[r]]
            for t in range(nout, nterm):
                ring[f_pos, t_row[t]] += t_coef[t] * st[t_off[t]]
        else:
            brow = 0 if r1 > 0 else s
            for r in range(nout):
                buf[brow, r] = t_coef[r] * st[t_off[r]]
            for t in range(nout, nterm):
                buf[brow, t_row[t]] += t_coef[t] * st[t_off[t]]
        if r1 > 0:
            # first decimation stage fused (same arithmetic as _fir_push, inlined with
            # the state in locals): ring of the last N samples, one output every r1 steps
            if k == 0:
                vals = buf[0]
                for _ in range(kh1):                      # start padding: first value
                    _fir_push(vals, h1, r1, ring, out1, fstate)
                f_pos, f_cnt, f_due, f_row = fstate[1], fstate[2], fstate[3], fstate[0]
                for o in range(nout):
                    ring[f_pos, o] = buf[0, o]
            if f_cnt == f_due:
                im = f_pos - kh1
                if im < 0:
                    im += nt1
                hc = h1[kh1]
                for o in range(ncp):
                    out1[f_row, o] = hc * ring[im, o]
                # symmetric pairs h1[i] (x[t - 2K + i] + x[t - i]) with a non-zero tap, in
                # order of i, four per pass over the channels (same sums as one per pass
                # over all pairs, a quarter of the loads and stores of the output row)
                for q in range(npair):
                    i = act[q]
                    i_old = f_pos - 2 * kh1 + i
                    if i_old < 0:
                        i_old += nt1
                    i_new = f_pos - i
                    if i_new < 0:
                        i_new += nt1
                    iold[q] = i_old
                    inew[q] = i_new
                i = 0
                while i + 4 <= npair:
                    ja, jb, jc, jd = iold[i], inew[i], iold[i + 1], inew[i + 1]
                    je, jf, jg, jh = iold[i + 2], inew[i + 2], iold[i + 3], inew[i + 3]
                    ha, hb, hc_, hd = hact[i], hact[i + 1], hact[i + 2], hact[i + 3]
                    for o in range(ncp):
                        acc = out1[f_row, o]
                        acc += ha * (ring[ja, o] + ring[jb, o])
                        acc += hb * (ring[jc, o] + ring[jd, o])
                        acc += hc_ * (ring[je, o] + ring[jf, o])
                        acc += hd * (ring[jg, o] + ring[jh, o])
                        out1[f_row, o] = acc
                    i += 4
                while i < npair:
                    ja, jb, ha = iold[i], inew[i], hact[i]
                    for o in range(ncp):
                        out1[f_row, o] += ha * (ring[ja, o] + ring[jb, o])
                    i += 1
                f_row += 1
                f_due += r1
            f_pos += 1
            if f_pos == nt1:
                f_pos = 0
            f_cnt += 1
    for i in range(n):
        a[i] = st[i]
        v[i] = st[n + i]
        x[i] = st[n2 + i]
    if r1 > 0:
        fstate[0] = f_row
        fstate[1] = f_pos
        fstate[2] = f_cnt
        fstate[3] = f_due
        lp = f_pos - 1                      # last sample, for the end-of-record padding
        if lp < 0:
            lp += nt1
        for o in range(nout):
            buf[0, o] = ring[lp, o]


def _put_rows(piece, umap, ulam, data, row0):
    """``data[row0 + r, c] = piece[r, umap[c]] * ulam[c]`` (``data`` column-major), in
    tiles of 64 rows so the strided reads of ``piece`` stay in cache (the same products
    as numpy's ``np.multiply(piece[:, umap], ulam)``, bit for bit)."""
    nr = piece.shape[0]
    nc = umap.shape[0]
    for r0 in range(0, nr, 64):
        r1 = min(r0 + 64, nr)
        for c in range(nc):
            u = umap[c]
            lam = ulam[c]
            for r in range(r0, r1):
                data[row0 + r, c] = piece[r, u] * lam


def _cholesky_solve_stack(S, R, out):
    """``out[q] = S[q]^-1 R[q]`` for a stack of SPD matrices (Cholesky ``S = L L^T``, forward
    and back substitution); returns False if a matrix is not positive definite. Plain loops,
    single-threaded (a threaded BLAS took 11 ms per 30 x 30 solve on the loaded machine)."""
    npat, n, _ = S.shape
    nc = R.shape[2]
    L = np.empty((n, n))
    for q in range(npat):
        for j in range(n):
            d = S[q, j, j]
            for k in range(j):
                d -= L[j, k] * L[j, k]
            if not d > 0.0:
                return False
            d = math.sqrt(d)
            L[j, j] = d
            for i in range(j + 1, n):
                acc = S[q, i, j]
                for k in range(j):
                    acc -= L[i, k] * L[j, k]
                L[i, j] = acc / d
        for c in range(nc):
            for i in range(n):                  # L z = r
                acc = R[q, i, c]
                for k in range(i):
                    acc -= L[i, k] * out[q, k, c]
                out[q, i, c] = acc / L[i, i]
            for i in range(n - 1, -1, -1):      # L^T w = z
                acc = out[q, i, c]
                for k in range(i + 1, n):
                    acc -= L[k, i] * out[q, k, c]
                out[q, i, c] = acc / L[i, i]
    return True


if HAVE_NUMBA:
    cholesky_solve_stack_numba = _numba.njit(cache=True, nogil=True)(_cholesky_solve_stack)
    put_rows_numba = _numba.njit(cache=True, nogil=True)(_put_rows)
    _hat_cdf = _numba.njit(cache=True, fastmath=True, nogil=True)(_hat_cdf)
    _rect_fraction = _numba.njit(cache=True, fastmath=True, nogil=True)(_rect_fraction)
    _fir_push = _numba.njit(cache=True, fastmath=True, nogil=True)(_fir_push)
    fir_tail_numba = _numba.njit(cache=True, fastmath=True, nogil=True)(_fir_tail)
    step_block_numba = _numba.njit(cache=True, fastmath=True, nogil=True)(_step_block)
else:  # pragma: no cover
    step_block_numba = None
    fir_tail_numba = None
    put_rows_numba = None
    cholesky_solve_stack_numba = None


def mesh_dk_numpy(k, mode, fh, delay, tables, duty, dhi, dlo, phase_fh=None):
    """Mesh stiffness variations dk_j at step(s) ``k``, N/m: shape ``(m,)`` or ``(len(k), m)``.

    ``phase_fh = (ph, fhs)``: mesh phases (cycles) and phase steps of every step and mesh
    (``(len(k), m)`` each) instead of ``k fh - delay`` and ``fh`` (varying speed).
    """
    kk = np.atleast_1d(np.asarray(k, dtype=float))[:, None]
    m = mode.shape[0]
    dk = np.zeros((kk.shape[0], m))
    if phase_fh is None:
        ph = kk * fh - delay
        fhs = np.broadcast_to(fh, ph.shape)
    else:
        ph, fhs = phase_fh
    ph = ph - np.floor(ph)
    ph[ph >= 1.0] = 0.0
    ntab = tables.shape[1]
    for j in range(m):
        pj = ph[:, j]
        if mode[j] == 1:
            q = pj * ntab
            i0 = q.astype(np.int64)
            fr = q - i0
            i1 = (i0 + 1) % ntab
            dk[:, j] = tables[j, i0] * (1.0 - fr) + tables[j, i1] * fr
        elif mode[j] == 2:
            dk[:, j] = dlo[j] + (dhi[j] - dlo[j]) * rect_fraction_numpy(pj, fhs[:, j], duty[j])
    return dk[0] if np.ndim(k) == 0 else dk


def load_numpy(k, loads, lstep, p):
    """Interpolated load amplitudes g at step(s) ``k``: shape ``(p,)`` or ``(len(k), p)``."""
    kk = np.atleast_1d(np.asarray(k, dtype=float))
    nl = loads.shape[0]
    if nl == 0:
        out = np.zeros((kk.shape[0], p))
    else:
        q = kk * lstep
        i0 = q.astype(np.int64)
        fr = q - i0
        last = i0 >= nl - 1
        i0 = np.where(last, nl - 1, i0)
        fr = np.where(last, 0.0, fr)
        i1 = np.minimum(i0 + 1, nl - 1)
        out = loads[i0] * (1.0 - fr)[:, None] + loads[i1] * fr[:, None]
    return out[0] if np.ndim(k) == 0 else out


def step_block_numpy(k0, nsteps, h, x, v, a, W, Z, UT, G, gabs, loads, lstep, kmean, grp,
                     mode, fh, delay, tables, duty, dhi, dlo, phase, cyc, t_row, t_off, t_coef,
                     need_mesh, uxs, buf, *unused):
    """Same contract and arithmetic as the numba kernel, in numpy.

    Mesh stiffness and loads of the whole block are evaluated at once; the step loop keeps
    only the sequential part; the outputs are formed for the whole block at the end.
    """
    n = x.shape[0]
    m = UT.shape[0]
    p = W.shape[1] - 2 * n - m
    bh, gh = 0.25 * h * h, 0.5 * h
    ks = np.arange(k0, k0 + nsteps + 1)
    g = load_numpy(ks, loads, lstep, p)                                   # (nsteps+1, p)
    pf = None
    if phase[0] >= 0:
        pf = (g[:, phase[0], None] * cyc - delay, g[:, phase[1], None] * cyc * h)
    dkm = mesh_dk_numpy(ks, mode, fh, delay, tables, duty, dhi, dlo, pf)  # (nsteps+1, meshes)
    dk = np.zeros((nsteps + 1, m))                                        # per rank-1 term
    for j, gj in enumerate(grp):
        dk[:, gj] += dkm[:, j]
    states = np.empty((nsteps, 3 * n))
    states[0] = np.concatenate([a, v, x])
    eye = np.eye(m)
    Wx, Wv, Wz, Wg = W[:, :n], W[:, n:2 * n], W[:, 2 * n:2 * n + m], W[:, 2 * n + m:]
    gload = g @ Wg.T if p else np.zeros((nsteps + 1, n))
    for s in range(1, nsteps + 1):
        xt = x + h * v + bh * a
        vt = v + gh * a
        d = dk[s]
        y = Wx @ xt + Wv @ vt + gload[s]
        if m:
            y += Wz @ ((UT @ xt) * d)
            db = bh * d
            y -= Z @ np.linalg.solve(eye + db[:, None] * G, db * (UT @ y))
        a = y
        x = xt + bh * y
        v = vt + gh * y
        if s < nsteps:
            states[s, :n], states[s, n:2 * n], states[s, 2 * n:] = a, v, x
    xs = states[:, 2 * n:]
    ux = (xs @ UT.T)[:, grp]
    kt = kmean + dkm[:nsteps]
    vals = np.hstack([states, kt * ux, kt, ux, g[:nsteps]])
    out = np.zeros((nsteps, buf.shape[1]))
    for row, off, c in zip(t_row, t_off, t_coef):
        out[:, row] += c * vals[:, off]
    buf[:] = out
    return a, v, x


def flat_offsets(src, idx, n, m):
    """Position of each output term in the flat vector ``[a, v, x, force, k, u.x, g]``."""
    base = np.array([0, n, 2 * n, 3 * n, 3 * n + m, 3 * n + 3 * m, 3 * n + 2 * m],
                    dtype=np.int64)
    return base[src] + idx
