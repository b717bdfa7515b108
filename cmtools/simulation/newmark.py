"""Newmark-beta (average acceleration) integration of linear systems with time-varying meshes.

Solves ``M a + C v + K(t) x = B g(t)`` with ``K(t) = K + sum_j dk_j(t) u_j u_j^T``: ``K`` is
the mean stiffness (it must already contain every mesh's mean term ``k_mean,j u_j u_j^T``),
``u_j`` is mesh ``j``'s line-of-action vector (base radii on rotations, direction cosines
on translations; ``u_j . x`` is its deflection / dynamic transmission error, m) and
``dk_j(t) = k_j(t) - k_mean,j`` its stiffness variation (N/m) at the mesh frequency.

Method (gamma = 1/2, beta = 1/4: unconditionally stable, second order, no numerical
damping, exact energy conservation for constant linear systems), solved for the new
*accelerations*: ``(M + h/2 C + h^2/4 K(t)) a = B g - C vt - K(t) xt``. The effective matrix
of the mean stiffness ``S0`` is factorised once (Cholesky); the time-varying part is the
exact rank-m Woodbury update (``m`` meshes), an ``m x m`` solve per step. The displacement
form, solving ``(K + 2/h C + 4/h^2 M) x = ...``, loses about six digits to cancellation at
these step sizes; the acceleration form does not.

Loads ``g(t)`` are samples at ``load_fs_hz`` linearly interpolated at every step (held
after the last sample). The engine is a numba kernel (``@njit(cache=True, fastmath=True)``,
plain loops, no ``np.linalg`` inside) or, without numba, a numpy path with the same
arithmetic. Outputs are only the requested linear combinations (:class:`Output`), written
block by block and decimated with the zero-phase streaming anti-alias FIR of
:mod:`cmtools.simulation._decimate`, so memory is the decimated outputs plus one block.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from cmtools.errors import field_error
from cmtools.simulation import _kernel
from cmtools.simulation._decimate import StreamingDecimator
from cmtools.simulation.mesh_stiffness import MeshStiffness

__all__ = ["TimeVaryingMesh", "Output", "NewmarkResult", "integrate", "newmark_dense",
           "TimeStepChoice", "propose_time_step", "kernel_compile_seconds"]

_SOURCES = {"acceleration": 0, "velocity": 1, "displacement": 2, "mesh_force": 3,
            "mesh_stiffness": 4, "load": 5, "mesh_deflection": 6}


@dataclass(frozen=True)
class TimeVaryingMesh:
    """One mesh as a rank-1 time-varying stiffness term.

    Parameters
    ----------
    vector : numpy.ndarray
        Line-of-action vector ``u`` (n,), m/rad on rotations and 1 on translations.
    stiffness : MeshStiffness
        Waveform over one mesh period (mean in N/m).
    frequency_hz : float
        Mesh frequency, Hz.
    delay_cycles : float
        The waveform is evaluated at phase ``f t - delay`` (mesh periods).
    name : str
        Label.
    table_size : int
        Samples per period of the interpolation table used for non-rectangular waveforms.
    """

    vector: np.ndarray
    stiffness: MeshStiffness
    frequency_hz: float
    delay_cycles: float = 0.0
    name: str = ""
    table_size: int = 4096

    def stiffness_at(self, t_s):
        """Mesh stiffness k(t), N/m, at the instants ``t_s`` (s) (table-interpolated)."""
        t = np.asarray(t_s, float)
        ph = self.frequency_hz * t - self.delay_cycles
        ph = ph - np.floor(ph)
        if self.stiffness.kind in ("rectangular", "constant"):
            return self.stiffness(ph)
        tab = self.stiffness.table(self.table_size)
        q = ph * self.table_size
        i0 = np.minimum(q.astype(int), self.table_size - 1)
        fr = q - i0
        return self.stiffness.mean_n_m + tab[i0] * (1 - fr) + tab[(i0 + 1) % self.table_size] * fr

    def stiffness_at_steps(self, n_steps: int, dt_s: float):
        """k at steps ``0..n_steps-1`` exactly as the integrator uses it, N/m.

        A rectangular wave is weighted by the hat function of the neighbouring steps
        centred on each step time (:func:`cmtools.simulation._kernel.rect_fraction_numpy`);
        other waveforms are sampled (table-interpolated).
        """
        if self.stiffness.kind != "rectangular":
            return self.stiffness_at(np.arange(n_steps) * dt_s)
        st = self.stiffness
        fh = self.frequency_hz * dt_s
        ph = np.arange(n_steps) * fh - self.delay_cycles
        ph = ph - np.floor(ph)
        ph[ph >= 1.0] = 0.0
        return st.low_n_m + (st.high_n_m - st.low_n_m) * _kernel.rect_fraction_numpy(ph, fh, st.duty)


@dataclass
class Output:
    """An output channel: ``sum coef * quantity[index]``.

    Parameters
    ----------
    name : str
        Channel name.
    terms : list of (str, int, float)
        ``(source, index, coefficient)``; source is one of ``acceleration``, ``velocity``,
        ``displacement`` (index = DOF), ``mesh_force`` (``k_j(t) u_j . x``, N),
        ``mesh_stiffness`` (N/m), ``mesh_deflection`` (``u_j . x``, m) (index = mesh) or
        ``load`` (index = load column).
    """

    name: str
    terms: list = field(default_factory=list)

    @classmethod
    def of(cls, name: str, source: str, index: int, coef: float = 1.0) -> "Output":
        """Single-term output."""
        return cls(name, [(source, int(index), float(coef))])

    @classmethod
    def combination(cls, name: str, source: str, vector) -> "Output":
        """Output ``vector . quantity`` for a state source (nonzeros of ``vector``)."""
        vec = np.asarray(vector, float)
        return cls(name, [(source, int(i), float(vec[i])) for i in np.nonzero(vec)[0]])


@dataclass
class NewmarkResult:
    """Decimated outputs of :func:`integrate`.

    Attributes
    ----------
    names : list of str
        Output names, in column order.
    data : numpy.ndarray
        Outputs, shape (n_samples, n_outputs), SI units of each quantity.
    fs_hz : float
        Output sample rate, Hz.
    dt_s : float
        Internal step, s.
    n_steps : int
        Internal steps taken.
    x, v, a : numpy.ndarray
        Final state (at ``n_steps * dt_s``).
    engine : str
        ``"numba"`` or ``"numpy"``.
    elapsed_s : float
        Wall time of the integration (excluding set-up), s.
    passband_hz : float
        Upper edge of the decimation filter's flat pass band, Hz.
    """

    names: list
    data: np.ndarray
    fs_hz: float
    dt_s: float
    n_steps: int
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    engine: str
    elapsed_s: float
    passband_hz: float

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            raise field_error("output", f"must be one of {', '.join(self.names)}", name) from None

    @property
    def time_s(self) -> np.ndarray:
        """Output times, s."""
        return np.arange(self.data.shape[0]) / self.fs_hz

    @property
    def steps_per_s(self) -> float:
        """Throughput, internal steps per second of wall time."""
        return self.n_steps / self.elapsed_s if self.elapsed_s > 0 else math.inf

    def to_frame(self):
        """pandas DataFrame indexed by time (s), one column per output."""
        import pandas as pd

        return pd.DataFrame(self.data, columns=self.names,
                            index=pd.Index(self.time_s, name="time_s"))

    def plot(self, names=None, ax=None):
        """Plot the selected outputs against time."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(8, 3.5))
        for n in names or self.names:
            ax.plot(self.time_s, self[n], lw=0.8, label=n)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("output (SI units)")
        ax.legend(fontsize=8)
        return ax


# ---------------------------------------------------------------------------- set-up
def _check_matrices(M, C, K):
    M, C, K = (np.asarray(A, float) for A in (M, C, K))
    n = M.shape[0]
    for nm, A in (("M", M), ("C", C), ("K", K)):
        if A.shape != (n, n) or not np.all(np.isfinite(A)):
            raise field_error(nm, f"must be a finite {n}x{n} matrix", A.shape)
    return M, C, K


def _mesh_arrays(meshes, n, h):
    m = len(meshes)
    U = np.zeros((n, m))
    mode = np.zeros(m, np.int64)
    fh, delay, kmean = np.zeros(m), np.zeros(m), np.zeros(m)
    duty, dhi, dlo = np.zeros(m), np.zeros(m), np.zeros(m)
    ntab = max([1] + [ms.table_size for ms in meshes if ms.stiffness.kind == "fourier"])
    tables = np.zeros((m, ntab))
    for j, ms in enumerate(meshes):
        u = np.asarray(ms.vector, float)
        if u.shape != (n,):
            raise field_error(f"meshes[{j}].vector", f"must have {n} entries", u.shape)
        U[:, j] = u
        st = ms.stiffness
        kmean[j] = st.mean_n_m
        fh[j] = ms.frequency_hz * h
        delay[j] = ms.delay_cycles
        if st.kind == "rectangular":
            mode[j], duty[j] = 2, st.duty
            dhi[j], dlo[j] = st.high_n_m - st.mean_n_m, st.low_n_m - st.mean_n_m
        elif st.kind == "fourier":
            if ms.table_size != ntab:
                raise field_error(f"meshes[{j}].table_size", f"must equal {ntab}", ms.table_size)
            mode[j] = 1
            tables[j] = st.table(ntab)
    return U, mode, fh, delay, kmean, tables, duty, dhi, dlo


def _output_arrays(outputs, n, m, p):
    rows, src, idx, coef = [], [], [], []
    limits = {0: n, 1: n, 2: n, 3: m, 4: m, 5: p, 6: m}
    for r, out in enumerate(outputs):
        for (s, i, c) in out.terms:
            if s not in _SOURCES:
                raise field_error(f"outputs[{out.name}].source", "must be one of "
                                  + ", ".join(_SOURCES), s)
            code = _SOURCES[s]
            if not 0 <= i < limits[code]:
                raise field_error(f"outputs[{out.name}].index", f"must be in [0, {limits[code]})", i)
            rows.append(r)
            src.append(code)
            idx.append(i)
            coef.append(c)
    return (np.array(rows, np.int64), np.array(src, np.int64), np.array(idx, np.int64),
            np.array(coef, float))


def _unique_outputs(t_row, t_src, t_idx, t_coef, n_out, cols, grp):
    """Drop outputs that are a constant multiple of an earlier one.

    Two outputs with the same terms (mesh deflections of meshes sharing one rank-1 term
    count as the same quantity) and coefficients proportional to 1e-14 are one quantity:
    the kernel forms and decimates the first, the other is ``lam`` times it. Returns the
    terms of the distinct outputs (rows renumbered), ``umap`` (output -> distinct output)
    and ``lam``.
    """
    idx = t_idx.copy()
    md = t_src == _SOURCES["mesh_deflection"]
    if md.any():
        canon = np.asarray(cols, np.int64)[grp]          # first mesh of each mesh's term
        idx[md] = canon[t_idx[md]]
    umap = np.arange(n_out, dtype=np.int64)
    lam = np.ones(n_out)
    seen: dict = {}
    for r in range(n_out):
        sel = np.nonzero(t_row == r)[0]
        if sel.size == 0:
            continue
        order = np.lexsort((idx[sel], t_src[sel]))
        key = tuple(zip(t_src[sel][order].tolist(), idx[sel][order].tolist()))
        cb = t_coef[sel][order]
        if len(set(key)) != len(key) or cb[0] == 0.0:
            continue
        for base, ca in seen.get(key, ()):
            q = cb[0] / ca[0]
            if np.all(np.abs(cb - q * ca) <= 1e-14 * np.abs(cb)):
                umap[r], lam[r] = base, q
                break
        else:
            seen.setdefault(key, []).append((r, cb))
    keep = umap == np.arange(n_out)
    new_no = np.cumsum(keep) - 1                            # distinct outputs renumbered
    umap = new_no[umap]
    sel = keep[t_row] if t_row.size else np.zeros(0, bool)
    return (new_no[t_row[sel]], t_src[sel], t_idx[sel], t_coef[sel], umap, lam)


_COMPILE_S = {"value": None}


def kernel_compile_seconds() -> float | None:
    """Seconds the first call of the numba kernel took in this process (compile or cache load)."""
    return _COMPILE_S["value"]


def _level_matrices(M, C, K, B, Uterm, grp, mode, dhi, dlo, h, max_bits=12,
                    max_bytes=32e6):
    """Step matrices of the level patterns of the rectangular meshes, or None.

    Pattern code ``sum_j pw_j [mesh j high]`` over the rectangular meshes; ``ptab[code]``
    is the index into ``Wp`` (patterns with the same stiffness per rank-1 term share one):
    ``Wp[q] = S_q^-1 [-K_q, -C, B]``, ``K_q = K + U diag(dk_q) U^T``,
    ``S_q = M + h/2 C + h^2/4 K_q``, ``B`` without its all-zero columns (``fcol``: the load
    columns kept). None when a mesh is a periodic table, there is no
    rectangular mesh, more than ``max_bits`` of them, ``Wp`` would exceed ``max_bytes``
    or a pattern's ``S_q`` is not positive definite (the Woodbury path pivots instead).
    """
    rect = np.nonzero(mode == 2)[0]
    if rect.size == 0 or rect.size > max_bits or np.any(mode == 1):
        return None
    n, m = Uterm.shape
    codes = np.arange(1 << rect.size)
    high = ((codes[:, None] >> np.arange(rect.size)) & 1).astype(bool)
    dkm = np.zeros((codes.size, mode.size))
    dkm[:, rect] = np.where(high, dhi[rect], dlo[rect])
    dk = np.zeros((codes.size, m))
    for j, t in enumerate(grp):
        dk[:, t] += dkm[:, j]
    uniq, inv = np.unique(dk, axis=0, return_inverse=True)
    fcol = np.nonzero(np.any(B != 0.0, axis=0))[0].astype(np.int64)
    B = B[:, fcol]                  # load columns that load nothing (recorded ones) dropped
    p = B.shape[1]
    if uniq.shape[0] * n * (2 * n + p) * 8 > max_bytes:
        return None
    # S_q and [-K_q, -C, B] of every pattern, solved by Cholesky like S0 (an LU solve lost
    # 1e-9 on the 2e7 mass range of the example system), in one single-threaded pass
    Kq = K[None] + np.einsum("ik,qk,jk->qij", Uterm, uniq, Uterm)
    Sq = np.ascontiguousarray(M[None] + 0.5 * h * C[None] + 0.25 * h * h * Kq)
    R = np.ascontiguousarray(np.concatenate(
        [-Kq, np.broadcast_to(-C, Kq.shape), np.broadcast_to(B, (Kq.shape[0], n, p))], axis=2))
    Wp = np.empty(R.shape)
    if not _kernel.cholesky_solve_stack_numba(Sq, R, Wp):
        return None
    pw = np.zeros(mode.size, np.int64)
    pw[rect] = 1 << np.arange(rect.size)
    return np.asarray(inv, np.int64).reshape(-1), pw, np.ascontiguousarray(Wp), fcol


def integrate(M, C, K, *, dt_s, n_steps, meshes=(), load_vectors=None, load_samples=None,
              load_fs_hz=None, outputs=(), x0=None, v0=None, decimate=1, engine="auto",
              block_steps=32768, attenuation_db=100.0, fuse_first_stage=True,
              progress=None, angle_load=None, reference_hz=None,
              level_matrices=True) -> NewmarkResult:
    """Integrate ``M a + C v + K(t) x = B g(t)`` with Newmark average acceleration.

    Parameters
    ----------
    M, C, K : array_like
        Mass (SPD), damping and *mean* stiffness matrices (n x n), SI units.
    dt_s : float
        Internal step, s (see :func:`propose_time_step`).
    n_steps : int
        Number of steps; outputs cover ``t = 0 .. (n_steps - 1) dt`` before decimation.
    meshes : sequence of TimeVaryingMesh
        Rank-1 time-varying stiffness terms.
    load_vectors : array_like, optional
        ``B`` (n x p): each column distributes one load amplitude onto the DOFs.
    load_samples : array_like, optional
        ``g`` samples (n_load x p) at ``load_fs_hz``, starting at t = 0 (N or N m).
    load_fs_hz : float, optional
        Sample rate of ``load_samples``, Hz.
    outputs : sequence of Output
        Channels to record.
    x0, v0 : array_like, optional
        Initial displacement and velocity (default zero); the initial acceleration solves
        the equation of motion at t = 0.
    decimate : int
        Output decimation factor (integer), with the anti-alias filter; 1 = every step.
    engine : {"auto", "numba", "numpy"}
        ``"auto"`` uses numba when importable.
    block_steps : int
        Steps per kernel call (output buffer rows).
    attenuation_db : float
        Stop-band attenuation of the decimation filter, dB.
    fuse_first_stage : bool
        numba engine: run the first decimation stage inside the integration loop, so only
        decimated rows reach memory (default); False writes every step to the block buffer
        and filters it afterwards (same result to rounding).
    progress : callable, optional
        ``progress(steps_done, n_steps)`` after every block.
    angle_load : (int, int), optional
        Varying speed: the load columns holding the reference shaft's angle (revolutions)
        and its rate (rev/s), interpolated like the loads (their load vectors are zero).
        Mesh ``j``'s phase is then ``(frequency_hz_j / reference_hz) * angle - delay_j``
        (its frequency follows the speed) instead of ``frequency_hz_j * t - delay_j``.
    reference_hz : float, optional
        Reference shaft rotation frequency at which the meshes' ``frequency_hz`` are given,
        Hz (with ``angle_load``).
    level_matrices : bool
        numba engine, meshes all rectangular or constant: at the steps where every
        rectangular mesh is at one of its two levels (all but the steps next to a switching
        instant) use the step matrix of that level pattern, ``S^-1 [-K, -C, B]`` with the
        pattern's full stiffness, precomputed once per pattern (at most ``2^12`` patterns
        and 32 MB), instead of the mean step matrix and the Woodbury correction: the same
        step in exact arithmetic, about half the work. False: Woodbury at every step.

    Returns
    -------
    NewmarkResult
    """
    M, C, K = _check_matrices(M, C, K)
    n = M.shape[0]
    if not (isinstance(n_steps, (int, np.integer)) and n_steps >= 1):
        raise field_error("n_steps", "must be a positive integer", n_steps)
    if not (dt_s > 0 and math.isfinite(dt_s)):
        raise field_error("dt_s", "must be a positive number", dt_s)
    if engine == "auto":
        engine = "numba" if _kernel.HAVE_NUMBA else "numpy"
    if engine not in ("numba", "numpy") or (engine == "numba" and not _kernel.HAVE_NUMBA):
        raise field_error("engine", "must be 'auto', 'numpy' or 'numba' (installed)", engine)
    decimate = int(decimate)
    if decimate < 1:
        raise field_error("decimate", "must be a positive integer", decimate)
    h = float(dt_s)
    U, mode, fh, delay, kmean, tables, duty, dhi, dlo = _mesh_arrays(list(meshes), n, h)
    m = U.shape[1]
    # meshes with the same line-of-action vector (lumped planets on the ring; equal to
    # 1e-12 of the vector's size, i.e. up to the rounding of the geometry) share one rank-1
    # term whose variation is the sum of theirs: fewer Woodbury columns, full rank
    grp = np.zeros(m, np.int64)
    cols: list = []
    for j in range(m):
        tol = 1e-12 * max(np.abs(U[:, j]).max(), 1e-300)
        for t, c in enumerate(cols):
            if np.max(np.abs(U[:, j] - U[:, c])) <= tol:
                grp[j] = t
                break
        else:
            grp[j] = len(cols)
            cols.append(j)
    Uterm = U[:, cols] if m else np.zeros((n, 0))
    if load_vectors is None:
        B = np.zeros((n, 0))
        L = np.zeros((0, 0))
        lstep = 0.0
    else:
        B = np.asarray(load_vectors, float)
        if B.ndim == 1:
            B = B[:, None]
        if B.shape[0] != n:
            raise field_error("load_vectors", f"must have {n} rows", B.shape)
        L = np.asarray(load_samples, float)
        L = L[:, None] if L.ndim == 1 else L
        if L.ndim != 2 or L.shape[1] != B.shape[1] or not np.all(np.isfinite(L)):
            raise field_error("load_samples", f"must be finite, shape (n, {B.shape[1]})", L.shape)
        if L.shape[0] < 1 or not (load_fs_hz and load_fs_hz > 0):
            raise field_error("load_fs_hz", "must be positive with at least one load sample",
                              load_fs_hz)
        lstep = h * float(load_fs_hz)
    p = B.shape[1]
    phase = np.array([-1, -1], np.int64)
    cyc = np.zeros(m)
    if angle_load is not None:
        ia, ir = (int(v) for v in angle_load)
        if not (0 <= ia < p and 0 <= ir < p):
            raise field_error("angle_load", f"must be two load columns in [0, {p})", angle_load)
        if not (reference_hz and reference_hz > 0):
            raise field_error("reference_hz", "must be positive with angle_load", reference_hz)
        phase[:] = (ia, ir)
        cyc = np.array([ms.frequency_hz / float(reference_hz) for ms in meshes], float)
    t_row, t_src, t_idx, t_coef = _output_arrays(list(outputs), n, m, p)
    n_all = len(outputs)
    t_row, t_src, t_idx, t_coef, umap, ulam = _unique_outputs(
        t_row, t_src, t_idx, t_coef, n_all, cols, grp)
    # every row gets a term (a zero one if empty); terms sorted by row, then the first
    # term of each row moved to the front: term r < nout is row r's first (assigned, no
    # branch), the rest are added to row t_row[t] in their order
    empty = np.setdiff1d(np.arange(int(umap.max()) + 1 if n_all else 0), t_row)
    if empty.size:
        t_row = np.concatenate([t_row, empty])
        t_src = np.concatenate([t_src, np.zeros(empty.size, np.int64)])
        t_idx = np.concatenate([t_idx, np.zeros(empty.size, np.int64)])
        t_coef = np.concatenate([t_coef, np.zeros(empty.size)])
    order = np.argsort(t_row, kind="stable")
    first = np.r_[True, t_row[order][1:] != t_row[order][:-1]] if t_row.size else np.zeros(0, bool)
    order = np.concatenate([order[first], order[~first]])
    t_row, t_src, t_idx, t_coef = t_row[order], t_src[order], t_idx[order], t_coef[order]
    t_row = t_row.astype(np.uint64)           # unsigned: no negative-index fix-up in numba
    names = [o.name for o in outputs]
    nout = int(umap.max()) + 1 if n_all else 0          # distinct outputs the kernel forms
    plain = bool(np.array_equal(umap, np.arange(n_all)) and np.all(ulam == 1.0))

    # ---- precomputation (the only place with dense linear algebra)
    S0 = M + 0.5 * h * C + 0.25 * h * h * K
    try:
        cho = scipy.linalg.cho_factor(S0, lower=True)
    except np.linalg.LinAlgError:
        raise field_error("M, C, K", "must give a positive definite M + h/2 C + h^2/4 K",
                          "a non-SPD matrix") from None
    AK = np.ascontiguousarray(scipy.linalg.cho_solve(cho, K))
    AC = np.ascontiguousarray(scipy.linalg.cho_solve(cho, C))
    BF = np.ascontiguousarray(scipy.linalg.cho_solve(cho, B)) if p else np.zeros((n, 0))
    Z = np.ascontiguousarray(scipy.linalg.cho_solve(cho, Uterm)) if m else np.zeros((n, 0))
    UT = np.ascontiguousarray(Uterm.T)
    G = np.ascontiguousarray(Uterm.T @ Z)
    x = np.zeros(n) if x0 is None else np.array(x0, float).reshape(-1).copy()
    v = np.zeros(n) if v0 is None else np.array(v0, float).reshape(-1).copy()
    for nm, arr in (("x0", x), ("v0", v)):
        if arr.shape != (n,) or not np.all(np.isfinite(arr)):
            raise field_error(nm, f"must be {n} finite values", arr.shape)
    g0 = _kernel.load_numpy(0, L, lstep, p)
    pf0 = None
    if phase[0] >= 0:
        pf0 = ((g0[phase[0]] * cyc - delay)[None, :], (g0[phase[1]] * cyc * h)[None, :])
    dk0 = _kernel.mesh_dk_numpy(np.array([0]), mode, fh, delay, tables, duty, dhi, dlo, pf0)[0]
    K0 = K + (U * dk0) @ U.T
    a = np.linalg.solve(M, B @ g0 - C @ v - K0 @ x)

    step = _kernel.step_block_numba if engine == "numba" else _kernel.step_block_numpy
    dec = StreamingDecimator(1.0 / h, decimate, attenuation_db=attenuation_db,
                             engine=engine) if decimate > 1 else None
    fused = dec is not None and engine == "numba" and fuse_first_stage
    block_steps = max(1, int(block_steps))
    W = np.ascontiguousarray(np.hstack([-AK, -AC, -Z, BF]))
    t_off = _kernel.flat_offsets(t_src, t_idx, n, m).astype(np.uint64)
    need_mesh = bool(np.any(t_off >= 3 * n) and m > 0)
    gabs = np.ascontiguousarray(np.abs(G).sum(axis=1)) if m else np.zeros(0)
    args = (W, Z, UT, G, gabs, L, lstep, kmean, grp, mode, fh, delay, tables, duty, dhi, dlo,
            phase, cyc, t_row, t_off, t_coef, need_mesh,
            np.zeros(UT.shape[0]))                                     # u.x carried across blocks
    if fused:
        st1 = dec.stages[0]
        h1, r1 = st1.h, st1.r
        ncp = -(-nout // 16) * 16                        # whole vector iterations in the FIR
        ring = np.zeros((len(h1), ncp))                   # history of the last N samples
        out1 = np.empty((block_steps // r1 + len(h1) // r1 + 4, ncp))
        fstate = np.array([0, 0, 0, len(h1) - 1], np.int64)
        buf = np.zeros((1, nout))
    else:
        h1, r1 = np.zeros(1), 0
        ring, out1, fstate = np.zeros((1, nout)), np.zeros((1, nout)), np.zeros(4, np.int64)
        buf = np.empty((min(block_steps, n_steps), nout))
    fir = (h1, r1, ring, out1, fstate)
    lev = _level_matrices(M, C, K, B, Uterm, grp, mode, dhi, dlo, h) if (
        level_matrices and engine == "numba") else None
    if lev is None:
        lev = (np.zeros(0, np.int64), np.zeros(m, np.int64), np.zeros((1, 1, 1)),
               np.zeros(0, np.int64))
    nz = [np.nonzero(row)[0] for row in UT]             # sparse rows of U^T (pattern path)
    lev = lev + (np.concatenate([[0], np.cumsum([len(z) for z in nz])]).astype(np.int64),
                 np.concatenate([np.zeros(0, np.int64)] + nz).astype(np.int64),
                 np.concatenate([np.zeros(0)] + [UT[j, z] for j, z in enumerate(nz)]))
    if engine == "numba" and _COMPILE_S["value"] is None:
        t0 = time.perf_counter()
        step(0, 1, h, x.copy(), v.copy(), a.copy(), *args, np.empty((1, nout)),
             np.zeros(1), 0, np.zeros((1, nout)), np.zeros((1, nout)), np.zeros(4, np.int64),
             *lev)
        _COMPILE_S["value"] = time.perf_counter() - t0
    n_out_samples = -(-n_steps // decimate)
    # column-major: each channel contiguous (a record takes them as rows of data.T
    # without another copy)
    data = np.empty((n_out_samples, n_all), order="F")
    cursor = [0]

    def put(piece):
        # outputs that are constant multiples of another one are scaled copies of its
        # decimated samples (decimation is linear; equal to forming them apart to rounding)
        if engine == "numba":      # (contiguous: one compiled specialisation)
            _kernel.put_rows_numba(np.ascontiguousarray(piece), umap, ulam, data, cursor[0])
        else:
            rows = data[cursor[0]:cursor[0] + piece.shape[0]]
            if plain:
                rows[:] = piece
            else:
                np.multiply(piece[:, umap], ulam, out=rows)
        cursor[0] += piece.shape[0]

    t0 = time.perf_counter()
    done = 0
    while done < n_steps:
        nb = min(block_steps, n_steps - done)
        if fused:
            fstate[0] = 0
            step(done, nb, h, x, v, a, *args, buf, *fir, *lev)
            put(dec.process(out1[:fstate[0], :nout], start=1))
        elif engine == "numba":
            step(done, nb, h, x, v, a, *args, buf[:nb], *fir, *lev)
            put(dec.process(buf[:nb]) if dec is not None else buf[:nb])
        else:
            a, v, x = step(done, nb, h, x, v, a, *args, buf[:nb])
            put(dec.process(buf[:nb]) if dec is not None else buf[:nb])
        done += nb
        if progress is not None:
            progress(done, n_steps)
    if fused:
        # end padding of stage 1 with the last value, then flush the later stages
        fstate[0] = 0
        m_final = -(-n_steps // r1) - 1
        count = m_final * r1 + (len(h1) - 1) // 2 + 1 - n_steps
        _kernel.fir_tail_numba(max(count, 0), buf[0].copy(), h1, r1, ring, out1, fstate)
        tail = dec.finish(start=1, carry=out1[:fstate[0], :nout].copy())
        if tail.size:
            put(tail)
    elif dec is not None:
        tail = dec.finish()
        if tail.size:
            put(tail)
    elapsed = time.perf_counter() - t0
    if cursor[0] != n_out_samples:  # pragma: no cover - internal consistency
        raise RuntimeError(f"decimation produced {cursor[0]} samples, expected {n_out_samples}")
    return NewmarkResult(names=names, data=data, fs_hz=1.0 / (h * decimate), dt_s=h,
                         n_steps=int(n_steps), x=x, v=v, a=a, engine=engine,
                         elapsed_s=elapsed,
                         passband_hz=dec.passband_hz if dec is not None else 0.5 / h)


def newmark_dense(M, C, K, *, dt_s, n_steps, meshes=(), load_vectors=None,
                  load_samples=None, load_fs_hz=None, x0=None, v0=None):
    """Reference: the same scheme with ``np.linalg.solve`` of the full matrix every step.

    The "plain numpy loop" yardstick and the independent check of :func:`integrate`.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, numpy.ndarray)
        Displacements, velocities and accelerations at every step, shape (n_steps, n),
        for ``t = 0 .. (n_steps - 1) dt``.
    """
    M, C, K = _check_matrices(M, C, K)
    n = M.shape[0]
    h = float(dt_s)
    meshes = list(meshes)
    U = np.array([np.asarray(ms.vector, float) for ms in meshes]).T.reshape(n, len(meshes))
    B = np.zeros((n, 0)) if load_vectors is None else np.asarray(load_vectors, float).reshape(n, -1)
    L = None if load_vectors is None else np.asarray(load_samples, float).reshape(-1, B.shape[1])
    t = np.arange(n_steps) * h
    dks = np.array([ms.stiffness_at_steps(n_steps, h) - ms.stiffness.mean_n_m
                    for ms in meshes]).reshape(
        len(meshes), n_steps)
    if L is not None:
        tl = np.arange(L.shape[0]) / load_fs_hz
        gs = np.stack([np.interp(t, tl, L[:, i]) for i in range(B.shape[1])], axis=1)
    else:
        gs = np.zeros((n_steps, 0))
    X, V, A = (np.zeros((n_steps, n)) for _ in range(3))
    x = np.zeros(n) if x0 is None else np.array(x0, float)
    v = np.zeros(n) if v0 is None else np.array(v0, float)
    Kt = K + (U * dks[:, 0]) @ U.T
    a = np.linalg.solve(M, B @ gs[0] - C @ v - Kt @ x)
    X[0], V[0], A[0] = x, v, a
    for k in range(1, n_steps):
        xt = x + h * v + 0.25 * h * h * a
        vt = v + 0.5 * h * a
        Kt = K + (U * dks[:, k]) @ U.T
        S = M + 0.5 * h * C + 0.25 * h * h * Kt
        a = np.linalg.solve(S, B @ gs[k] - C @ vt - Kt @ xt)
        x = xt + 0.25 * h * h * a
        v = vt + 0.5 * h * a
        X[k], V[k], A[k] = x, v, a
    return X, V, A


# ---------------------------------------------------------------------------- time step
@dataclass(frozen=True)
class TimeStepChoice:
    """Proposed internal step.

    Attributes
    ----------
    dt_s : float
        Internal step, s.
    fs_internal_hz : float
        1/dt, Hz (an integer multiple of the output rate when one was given).
    governing_frequency_hz : float
        Highest relevant frequency (kept mode or mesh harmonic), Hz.
    points_per_period : float
        Steps per period of the governing frequency.
    period_error : float
        Newmark relative period error ``(omega dt)^2 / 12`` at that frequency.
    decimation : int
        ``fs_internal / fs_out`` (1 without an output rate).
    """

    dt_s: float
    fs_internal_hz: float
    governing_frequency_hz: float
    points_per_period: float
    period_error: float
    decimation: int


def propose_time_step(natural_frequencies_hz=(), excitation_frequencies_hz=(), *,
                      fs_out_hz=None, period_error=5e-4, min_points_per_period=20.0,
                      mode_cutoff_factor=1.5) -> TimeStepChoice:
    """Propose a fixed internal step for accuracy, independent of the output rate.

    The average-acceleration scheme is exact in amplitude but shortens nothing and
    lengthens periods by ``(omega dt)^2/12``; near a resonance an amplitude error of
    ``period_error / (2 zeta)`` follows. The governing frequency is the highest excitation
    frequency (mesh harmonics kept) or the highest natural frequency up to
    ``mode_cutoff_factor`` times it (modes far above every excitation respond
    quasi-statically). The step gives ``(omega dt)^2 / 12 <= period_error`` and at least
    ``min_points_per_period`` steps per period; with ``fs_out_hz`` the internal rate is
    rounded up to an integer multiple of it. Default 5e-4 -> 81 points per period; for the
    seed 003 model (3rd harmonic of the 326.5 Hz mesh at 980 Hz, a mode at 980 Hz) that is
    80 kHz at fs_out = 1 kHz, the step that PERFORMANCE.md finds 0.6 % off a converged
    reference (20 kHz: 8-9 %).

    Parameters
    ----------
    natural_frequencies_hz : array_like
        Natural frequencies of the mean model, Hz.
    excitation_frequencies_hz : array_like
        Excitation lines kept (mesh harmonics), Hz.
    fs_out_hz : float, optional
        Output sample rate, Hz.
    period_error : float
        Allowed relative period error at the governing frequency.
    min_points_per_period : float
        Lower bound on steps per governing period.
    mode_cutoff_factor : float
        Modes above this factor times the highest excitation are not governing.

    Returns
    -------
    TimeStepChoice
    """
    fn = np.asarray(natural_frequencies_hz, float).ravel()
    fe = np.asarray(excitation_frequencies_hz, float).ravel()
    if fn.size + fe.size == 0:
        raise field_error("frequencies", "must give at least one frequency", "none")
    if not period_error > 0:
        raise field_error("period_error", "must be positive", period_error)
    f_exc = fe.max() if fe.size else 0.0
    kept = fn[fn <= mode_cutoff_factor * f_exc] if fe.size else fn
    f_gov = max([f_exc] + list(kept))
    if f_gov <= 0:
        raise field_error("frequencies", "must include a positive frequency", f_gov)
    ppp = max(2.0 * math.pi / math.sqrt(12.0 * period_error), min_points_per_period)
    fs = f_gov * ppp
    dec = 1
    if fs_out_hz:
        dec = max(1, math.ceil(fs / fs_out_hz))
        fs = dec * fs_out_hz
    dt = 1.0 / fs
    wdt = 2.0 * math.pi * f_gov * dt
    return TimeStepChoice(dt_s=dt, fs_internal_hz=fs, governing_frequency_hz=f_gov,
                          points_per_period=fs / f_gov, period_error=wdt**2 / 12.0,
                          decimation=dec)
