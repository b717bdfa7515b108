"""Newmark-beta (average acceleration) integrator: closed forms, convergence, energy,
eigenfrequencies, and numba == numpy == dense reference solve."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from cmtools.errors import InputError
from cmtools.simulation import (Output, TimeVaryingMesh, fourier_mesh_stiffness, integrate,
                                newmark_dense, propose_time_step)
from cmtools.simulation._example import example_system, rayleigh
from cmtools.simulation._kernel import HAVE_NUMBA

ENGINES = ["numpy"] + (["numba"] if HAVE_NUMBA else [])
W0 = 2 * np.pi * 10.0        # 10 Hz oscillator
MASS, ZETA = 2.0, 0.05


def _sdof(zeta=ZETA):
    k = MASS * W0**2
    return np.array([[MASS]]), np.array([[2 * zeta * MASS * W0]]), np.array([[k]])


def _forced_closed_form(t, f0, w_f, zeta=ZETA):
    k = MASS * W0**2
    r = w_f / W0
    X = f0 / k / np.hypot(1 - r**2, 2 * zeta * r)
    phi = np.arctan2(2 * zeta * r, 1 - r**2)
    wd = W0 * np.sqrt(1 - zeta**2)
    A = X * np.sin(phi)
    B = (zeta * W0 * A - X * w_f * np.cos(phi)) / wd
    return X * np.sin(w_f * t - phi) + np.exp(-zeta * W0 * t) * (A * np.cos(wd * t) + B * np.sin(wd * t))


def _forced_run(h, engine="numpy", duration=1.0):
    M, C, K = _sdof()
    n = int(round(duration / h))
    t = np.arange(n + 1) * h
    f0, wf = 50.0, 2 * np.pi * 7.0
    r = integrate(M, C, K, dt_s=h, n_steps=n + 1, load_vectors=[[1.0]],
                  load_samples=f0 * np.sin(wf * t), load_fs_hz=1 / h,
                  outputs=[Output.of("x", "displacement", 0)], engine=engine)
    return t, r["x"], _forced_closed_form(t, f0, wf)


@pytest.mark.parametrize("engine", ENGINES)
def test_sdof_free_damped_response(engine):
    M, C, K = _sdof()
    h, n = 2e-5, 50000
    r = integrate(M, C, K, dt_s=h, n_steps=n, x0=[1e-3], engine=engine,
                  outputs=[Output.of("x", "displacement", 0), Output.of("v", "velocity", 0)])
    t = r.time_s
    wd = W0 * np.sqrt(1 - ZETA**2)
    exact = 1e-3 * np.exp(-ZETA * W0 * t) * (np.cos(wd * t) + ZETA / np.sqrt(1 - ZETA**2) * np.sin(wd * t))
    # Newmark period error (w h)^2 / 12 = 1.3e-6 -> phase error < 1e-4 rad over 1 s
    assert np.max(np.abs(r["x"] - exact)) < 1e-4 * 1e-3


def test_sdof_forced_response_matches_closed_form():
    t, x, exact = _forced_run(1e-4)
    assert np.max(np.abs(x - exact)) < 2e-3 * np.max(np.abs(exact))


def test_second_order_convergence():
    hs = 2e-3 / 2 ** np.arange(4)
    errs = []
    for h in hs:
        _, x, exact = _forced_run(h)
        errs.append(np.max(np.abs(x - exact)))
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.1)


def test_undamped_energy_conserved_over_1e5_steps():
    M, _, K, _ = example_system(3)
    n = M.shape[0]
    rng = np.random.default_rng(1)
    x0 = rng.standard_normal(n) * 1e-4
    v0 = rng.standard_normal(n) * 1e-3
    outs = [Output.of(f"x{i}", "displacement", i) for i in range(n)] + \
           [Output.of(f"v{i}", "velocity", i) for i in range(n)]
    r = integrate(M, np.zeros((n, n)), K, dt_s=1 / 80000, n_steps=100_000, x0=x0, v0=v0,
                  outputs=outs)
    X, V = r.data[:, :n], r.data[:, n:]
    E = 0.5 * np.einsum("ti,ij,tj->t", V, M, V) + 0.5 * np.einsum("ti,ij,tj->t", X, K, X)
    E_end = 0.5 * r.v @ M @ r.v + 0.5 * r.x @ K @ r.x
    drift = max(np.max(np.abs(E - E[0])), abs(E_end - E[0])) / E[0]
    assert drift < 1e-8


def test_two_dof_spectrum_peaks_at_eigenfrequencies():
    k = 4e4
    M = np.diag([1.0, 2.0])
    K = np.array([[2 * k, -k], [-k, k]])
    fn = np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real) / (2 * np.pi)
    fn.sort()
    C = rayleigh(M, K, fn[0], fn[1], zeta=0.002)
    r = integrate(M, C, K, dt_s=1e-4, n_steps=400_000, v0=[1.0, 0.0], decimate=10,
                  outputs=[Output.of("x", "displacement", 0)])
    x = r["x"]
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size), 8 * x.size))
    f = np.fft.rfftfreq(8 * x.size, 1 / r.fs_hz)
    peaks, _ = signal.find_peaks(spec)
    top = np.sort(f[peaks[np.argsort(spec[peaks])[-2:]]])
    np.testing.assert_allclose(top, fn, rtol=2e-3)


def _random_problem():
    M, C, K, meshes = example_system(0)
    n = M.shape[0]
    B = np.zeros((n, 2))
    B[0, 0], B[7, 1] = 1.0, 1.0
    t = np.arange(200) / 100.0
    L = np.stack([1e5 * (1 + 0.2 * np.sin(2 * np.pi * 0.9 * t)), -3e3 + 0 * t], axis=1)
    return M, C, K, meshes, B, L


def _all_outputs(n, m):
    return ([Output.of(f"a{i}", "acceleration", i) for i in range(n)]
            + [Output.of(f"v{i}", "velocity", i) for i in range(n)]
            + [Output.of(f"x{i}", "displacement", i) for i in range(n)]
            + [Output.of(f"F{j}", "mesh_force", j) for j in range(m)]
            + [Output.of(f"k{j}", "mesh_stiffness", j) for j in range(m)])


@pytest.mark.parametrize("fourier", [False, True])
def test_engines_equal_dense_reference_18dof_4_meshes(fourier):
    M, C, K, meshes, B, L = _random_problem()
    if fourier:
        meshes = [TimeVaryingMesh(ms.vector, fourier_mesh_stiffness(
            ms.stiffness.mean_n_m, [0.1 * ms.stiffness.mean_n_m, 0.03 * ms.stiffness.mean_n_m]),
            ms.frequency_hz, ms.delay_cycles) for ms in meshes]
    n, m, N, h = M.shape[0], len(meshes), 3000, 1 / 80000
    kw = dict(dt_s=h, n_steps=N, meshes=meshes, load_vectors=B, load_samples=L,
              load_fs_hz=100.0)
    X, V, A = newmark_dense(M, C, K, **kw)
    U = np.array([ms.vector for ms in meshes]).T
    kt = np.array([ms.stiffness_at_steps(N, h) for ms in meshes]).T
    ref = np.hstack([A, V, X, kt * (X @ U), kt])
    scale = np.abs(ref).max(axis=0)
    for engine in ENGINES:
        r = integrate(M, C, K, outputs=_all_outputs(n, m), engine=engine, block_steps=700, **kw)
        err = np.abs(r.data - ref).max(axis=0) / scale
        assert err.max() < 1e-9, (engine, err.max())


def test_linear_load_interpolation_and_mesh_deflection_output():
    # a load channel and a deflection are reported exactly as defined
    M, C, K, meshes, B, L = _random_problem()
    h, N = 1 / 20000, 400
    outs = [Output.of("g0", "load", 0), Output.of("d1", "mesh_deflection", 1),
            Output.combination("ux1", "displacement", meshes[1].vector)]
    r = integrate(M, C, K, dt_s=h, n_steps=N, meshes=meshes, load_vectors=B, load_samples=L,
                  load_fs_hz=100.0, outputs=outs)
    np.testing.assert_allclose(r["g0"], np.interp(np.arange(N) * h, np.arange(200) / 100, L[:, 0]),
                               rtol=1e-12)
    np.testing.assert_allclose(r["d1"], r["ux1"], rtol=1e-10, atol=1e-14)


def test_decimated_outputs_are_zero_phase_and_block_invariant():
    # a 40 Hz load sampled at 10 kHz, decimated by 20 to 500 Hz: the output equals the
    # load at the output instants (no delay), and the block size does not matter
    M, C, K = _sdof()
    h, N = 1e-4, 20000
    t = np.arange(N) * h
    g = np.sin(2 * np.pi * 40 * t) + 0.5 * np.sin(2 * np.pi * 3100 * t)   # 3.1 kHz must vanish
    kw = dict(dt_s=h, n_steps=N, load_vectors=[[1.0]], load_samples=g, load_fs_hz=1 / h,
              outputs=[Output.of("g", "load", 0)], decimate=20)
    r1 = integrate(M, C, K, block_steps=1000, **kw)
    r2 = integrate(M, C, K, block_steps=777, fuse_first_stage=False, **kw)
    assert r1.fs_hz == pytest.approx(500.0)
    assert r1.data.shape == (1000, 1)
    np.testing.assert_allclose(r1.data, r2.data, rtol=0, atol=1e-12)
    to = r1.time_s
    inner = slice(50, -50)        # the record ends are padded with their edge values
    np.testing.assert_allclose(r1["g"][inner], np.sin(2 * np.pi * 40 * to[inner]), atol=1e-4)


def test_propose_time_step_for_seed003_like_model():
    # modes up to 1.3 kHz and the 3rd harmonic of the 326.5 Hz mesh
    ch = propose_time_step([2.0, 58.9, 1050.0, 1300.0, 9000.0], [25.2, 83.8, 3 * 326.5],
                           fs_out_hz=1000.0)
    assert ch.governing_frequency_hz == pytest.approx(1300.0)   # 9 kHz mode is not kept
    # 81 points per period (period error 5e-4), rounded up to a multiple of fs_out
    assert ch.fs_internal_hz == pytest.approx(106000.0)
    assert ch.decimation == 106
    assert ch.period_error <= 5e-4
    # seed 003: 3rd harmonic of the 326.5 Hz mesh and the 979.6 Hz mode -> 80 kHz
    ch = propose_time_step([1.85, 979.6, 1879.0, 2079.0], [25.2, 83.8, 3 * 326.52],
                           fs_out_hz=1000.0)
    assert ch.fs_internal_hz == pytest.approx(80000.0)
    # second order: the period error at 20 kHz is 16 times the one at 80 kHz
    e20 = (2 * np.pi * 1300 / 20000) ** 2 / 12
    e80 = (2 * np.pi * 1300 / 80000) ** 2 / 12
    assert e20 / e80 == pytest.approx(16.0)
    assert propose_time_step([100.0]).points_per_period >= 20


def test_bad_inputs_raise_input_error():
    M, C, K = _sdof()
    with pytest.raises(InputError, match="dt_s"):
        integrate(M, C, K, dt_s=0.0, n_steps=10)
    with pytest.raises(InputError, match="n_steps"):
        integrate(M, C, K, dt_s=1e-3, n_steps=0)
    with pytest.raises(InputError, match="positive definite"):
        integrate(-M, C, K, dt_s=1e-3, n_steps=10)
    with pytest.raises(InputError, match="index"):
        integrate(M, C, K, dt_s=1e-3, n_steps=10, outputs=[Output.of("x", "displacement", 3)])
    with pytest.raises(InputError, match="x0"):
        integrate(M, C, K, dt_s=1e-3, n_steps=10, x0=[1.0, 2.0])
    with pytest.raises(InputError, match="load_samples"):
        integrate(M, C, K, dt_s=1e-3, n_steps=10, load_vectors=[[1.0]],
                  load_samples=np.ones((5, 2)), load_fs_hz=10.0)


def test_works_without_numba():
    # the pure-numpy path is chosen when numba cannot be imported
    import subprocess
    import sys

    code = ("import sys; sys.modules['numba'] = None\n"
            "import numpy as np\n"
            "from cmtools.simulation import integrate, Output\n"
            "from cmtools.simulation._kernel import HAVE_NUMBA\n"
            "from cmtools.simulation._example import example_system\n"
            "M, C, K, ms = example_system(0)\n"
            "r = integrate(M, C, K, dt_s=1e-5, n_steps=400, meshes=ms, decimate=4, x0=np.ones(18)*1e-6,\n"
            "              outputs=[Output.of('a', 'acceleration', 3)])\n"
            "print(HAVE_NUMBA, r.engine, r.data.shape, float(np.abs(r.data).max()) > 0)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True).stdout.split()
    assert out == ["False", "numpy", "(100,", "1)", "True"]


def test_fused_decimation_equals_numpy_path():
    # numba with the first FIR stage inside the loop == numpy path + streaming decimator
    M, C, K, meshes, B, L = _random_problem()
    n, m = M.shape[0], len(meshes)
    kw = dict(dt_s=1 / 80000, n_steps=8000, meshes=meshes, load_vectors=B, load_samples=L,
              load_fs_hz=100.0, outputs=_all_outputs(n, m), decimate=80, block_steps=3000)
    results = [integrate(M, C, K, engine=e, **kw).data for e in ENGINES]
    ref = results[0]
    assert ref.shape == (100, 3 * n + 2 * m)
    for r in results[1:]:
        err = np.abs(r - ref).max(axis=0) / np.maximum(np.abs(ref).max(axis=0), 1e-300)
        assert err.max() < 1e-9


def test_meshes_sharing_a_vector_are_merged_exactly():
    # two stiff meshes on the same line of action (one rank-1 term, summed variation) plus
    # the others: equal to the dense solve, and per-mesh forces use each mesh's own k(t)
    M, C, K, meshes, B, L = _random_problem()
    extra = TimeVaryingMesh(meshes[3].vector, meshes[3].stiffness, 151.0, 0.37, "twin")
    K2 = K + extra.stiffness.mean_n_m * np.outer(extra.vector, extra.vector)
    meshes = [meshes[3], meshes[0], extra, meshes[1]]
    n, m, N, h = M.shape[0], len(meshes), 3000, 1 / 80000
    kw = dict(dt_s=h, n_steps=N, meshes=meshes, load_vectors=B, load_samples=L,
              load_fs_hz=100.0)
    X, V, A = newmark_dense(M, C, K2, **kw)
    U = np.array([ms.vector for ms in meshes]).T
    kt = np.array([ms.stiffness_at_steps(N, h) for ms in meshes]).T
    ref = np.hstack([A, V, X, kt * (X @ U), kt])
    scale = np.abs(ref).max(axis=0)
    for engine in ENGINES:
        r = integrate(M, C, K2, outputs=_all_outputs(n, m), engine=engine, **kw)
        assert (np.abs(r.data - ref).max(axis=0) / scale).max() < 1e-9, engine


def test_outputs_that_are_multiples_of_another_are_formed_once():
    # a scaled copy of a channel, the deflection of a twin mesh on the same line of action
    # and a two-term combination times 2 are formed once and scaled after the decimation:
    # each equals the same output integrated on its own (decimation is linear) to rounding
    M, C, K, meshes, B, L = _random_problem()
    extra = TimeVaryingMesh(meshes[3].vector, meshes[3].stiffness, 151.0, 0.37, "twin")
    K2 = K + extra.stiffness.mean_n_m * np.outer(extra.vector, extra.vector)
    meshes = [meshes[3], meshes[0], extra, meshes[1]]
    outs = [Output.of("a3", "acceleration", 3), Output.of("d0", "mesh_deflection", 0),
            Output.of("a3x", "acceleration", 3, -7.3), Output.of("d2", "mesh_deflection", 2),
            Output.combination("c", "displacement", np.arange(M.shape[0]) - 4.0),
            Output.combination("c2", "displacement", 2.0 * (np.arange(M.shape[0]) - 4.0)),
            Output.of("f0", "mesh_force", 0), Output.of("f2", "mesh_force", 2)]
    kw = dict(dt_s=1 / 80000, n_steps=6000, meshes=meshes, load_vectors=B, load_samples=L,
              load_fs_hz=100.0, decimate=8, block_steps=2500)
    for engine in ENGINES:
        both = integrate(M, C, K2, outputs=outs, engine=engine, **kw).data
        for k, o in enumerate(outs):
            alone = integrate(M, C, K2, outputs=[o], engine=engine, **kw).data[:, 0]
            scale = np.abs(alone).max()
            assert scale > 0
            assert np.abs(both[:, k] - alone).max() <= 1e-13 * scale, (engine, o.name)
            if o.name in ("a3", "d0", "c", "f0", "f2"):    # formed as before: same bits
                assert np.array_equal(both[:, k], alone), (engine, o.name)


@pytest.mark.parametrize("f_mesh_hz", [84.0, 252.0])
def test_quasi_static_mesh_force_ripple_is_r_squared_of_the_deflection_ripple(f_mesh_hz):
    """Why stage 2 of seed 003 hides its mesh frequency in the internal torque (closed form).

    One gear pair as its relative coordinate: m x'' + c x' + k(t) x = F with
    k(t) = k0 (1 + eps cos 2 pi f t). To first order in eps the deflection ripple at f is
    x1 = -eps k0 x0 / (k0 - m w^2 + i c w) and the mesh force k(t) x carries
    k0 x1 + eps k0 x0, so |force ripple| / |k0 x1| = |m w^2 - i c w| / k0
    = sqrt(r^4 + (2 zeta r)^2), r = f / f_n: far below the pair's mode the force follows the
    load and the stiffness ripple shows as deflection. Checked within 0.5 % (eps = 0.02;
    0.05 % when written)."""
    m, fn, zeta, eps, load = 1.0, 700.0, 0.05, 0.02, 1000.0
    k0 = m * (2 * np.pi * fn) ** 2
    c = 2 * zeta * 2 * np.pi * fn * m
    fs = 400 * 84.0
    n = int(3 * fs)
    mesh = TimeVaryingMesh(np.array([1.0]), fourier_mesh_stiffness(k0, [eps * k0]), f_mesh_hz)
    res = integrate(np.array([[m]]), np.array([[c]]), np.array([[k0]]), dt_s=1 / fs, n_steps=n,
                    meshes=[mesh], load_vectors=np.array([[1.0]]),
                    load_samples=np.full((2, 1), load), load_fs_hz=1.0 / (n / fs),
                    x0=np.array([load / k0]),
                    outputs=[Output.of("x", "displacement", 0), Output.of("F", "mesh_force", 0)])
    last = slice(n - int(fs), n)                   # the last second: an integer number of cycles
    k_bin = int(round(f_mesh_hz))
    x1 = np.abs(np.fft.rfft(res["x"][last]))[k_bin]
    f1 = np.abs(np.fft.rfft(res["F"][last]))[k_bin]
    r = f_mesh_hz / fn
    expected = np.hypot(r ** 2, 2 * zeta * r)
    print(f"f = {f_mesh_hz:g} Hz: force ripple / (k0 x1) = {f1 / (k0 * x1):.5f}, closed form {expected:.5f}")
    assert f1 / (k0 * x1) == pytest.approx(expected, rel=0.005)


@pytest.mark.skipif(not HAVE_NUMBA, reason="the level-pattern step matrices are numba only")
def test_level_pattern_step_matrices_equal_the_woodbury_path():
    # at the steps where every rectangular mesh sits at a level the numba kernel uses the
    # precomputed step matrix of that pattern instead of the mean one + Woodbury: the same
    # step in exact arithmetic, so both paths agree to the rounding of one solve with
    # S = M + h/2 C + h^2/4 K per step, eps * cond(S) (1.4e-9 here: masses 0.2 to 4e6)
    M, C, K, meshes, B, L = _random_problem()
    n, m, h = M.shape[0], len(meshes), 1 / 80000
    kw = dict(dt_s=h, n_steps=12000, meshes=meshes, load_vectors=B, load_samples=L,
              load_fs_hz=100.0, outputs=_all_outputs(n, m), decimate=8, block_steps=5000,
              engine="numba")
    fast = integrate(M, C, K, level_matrices=True, **kw).data
    ref = integrate(M, C, K, level_matrices=False, **kw).data
    tol = np.finfo(float).eps * np.linalg.cond(M + 0.5 * h * C + 0.25 * h * h * K)
    err = np.abs(fast - ref).max(axis=0) / np.maximum(np.abs(ref).max(axis=0), 1e-300)
    assert err.max() < tol, (err.max(), tol)
    assert not np.array_equal(fast, ref)        # the pattern path ran (it rounds apart)
    # a periodic-table (Fourier) mesh has no levels: Woodbury at every step, same bits
    fm = [TimeVaryingMesh(ms.vector, fourier_mesh_stiffness(
        ms.stiffness.mean_n_m, [0.1 * ms.stiffness.mean_n_m]), ms.frequency_hz,
        ms.delay_cycles) for ms in meshes[:1]] + list(meshes[1:])
    kw["meshes"] = fm
    assert np.array_equal(integrate(M, C, K, level_matrices=True, **kw).data,
                          integrate(M, C, K, level_matrices=False, **kw).data)


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba kernel")
def test_cholesky_stack_solves_spd_and_refuses_indefinite():
    # the level matrices' solver: S^-1 R for SPD S to eps * cond(S), False for an
    # indefinite S (integrate then keeps the Woodbury path at every step)
    from cmtools.simulation._kernel import cholesky_solve_stack_numba

    rng = np.random.default_rng(3)
    A = rng.standard_normal((2, 7, 7))
    S = A @ A.transpose(0, 2, 1) + 0.1 * np.eye(7)
    R = rng.standard_normal((2, 7, 4))
    out = np.empty_like(R)
    assert cholesky_solve_stack_numba(S, R, out)
    ref = np.linalg.solve(S, R)
    for q in range(2):
        tol = 10 * np.finfo(float).eps * np.linalg.cond(S[q])
        assert np.abs(out[q] - ref[q]).max() <= tol * np.abs(ref[q]).max()
    S[1, 3, 3] = -1.0
    assert not cholesky_solve_stack_numba(S, R, out)
