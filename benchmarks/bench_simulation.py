"""Newmark integrator throughput on an 18-DOF model with four time-varying meshes.

The model is the representative random SPD system of ``cmtools.simulation._example``
(natural frequencies 5 Hz - 1.3 kHz, rectangular meshes at 25.2, 25.2, 83.8, 326.5 Hz,
Rayleigh damping), and the real seed 003 model through ``simulate``. Rows: the numba
kernel (level-pattern step matrices, Woodbury next to switching instants) with 30 outputs
decimated to 1 kHz, the same without outputs, the numpy fallback path, and the yardstick:
a plain numpy loop solving the full system every step (``newmark_dense``), all in this
process; then a 600 s record at 80 kHz (goal <= 20 s) and the numba compile time measured
in a subprocess with an empty cache. Goals (issue 4 / ../shared/PERFORMANCE.md): >= 3 M
steps/s, >= 65x the numpy loop. Last row group: a CMS-like record (25.6 kHz, every
channel, field excitation, CMS sensors; and the same at 2 kHz) against the yardstick run
just before and just after it, as wall-clock and as process-CPU real-time factors (the
CPU ratio is the steadier one on a loaded machine; issue 12 goal >= 50x at 25.6 kHz).
Nothing is asserted.

Run: ``python benchmarks/bench_simulation.py [--quick]``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
import tracemalloc

import numpy as np

from cmtools.simulation import Output, integrate, newmark_dense
from cmtools.simulation._example import example_system

FS = 80000.0


def _problem():
    M, C, K, meshes = example_system(0)
    n = M.shape[0]
    B = np.zeros((n, 2))
    B[0, 0], B[7, 1] = 1.0, 1.0
    t = np.arange(60001) / 100.0
    L = np.stack([1e5 * (1 + 0.2 * np.sin(2 * np.pi * 0.9 * t)), -3e3 + 0 * t], axis=1)
    outs = ([Output.of(f"a{i}", "acceleration", i) for i in range(n)]
            + [Output.of(f"F{j}", "mesh_force", j) for j in range(4)]
            + [Output.of(f"v{i}", "velocity", i) for i in range(8)])
    return M, C, K, meshes, B, L, outs


def _compile_seconds() -> float | None:
    code = ("import numpy as np, time\n"
            "t0=time.perf_counter()\n"
            "from cmtools.simulation import integrate, Output, kernel_compile_seconds\n"
            "from cmtools.simulation._example import example_system\n"
            "M,C,K,ms=example_system(0)\n"
            "integrate(M,C,K,dt_s=1e-5,n_steps=10,meshes=ms,decimate=2,"
            "outputs=[Output.of('a','acceleration',0)])\n"
            "print(kernel_compile_seconds(), time.perf_counter()-t0)\n")
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=d)
        try:
            out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                 text=True, timeout=300, check=True).stdout.split()
            return float(out[0])
        except Exception:
            return None


def run(quick: bool = False) -> list[dict]:
    """Measure and return the benchmark rows."""
    M, C, K, meshes, B, L, outs = _problem()
    kw = dict(dt_s=1 / FS, meshes=meshes, load_vectors=B, load_samples=L, load_fs_hz=100.0)
    rows = []
    # yardstick: plain numpy loop, np.linalg.solve every step
    n_ref = 20000 if quick else 60000
    t0 = time.perf_counter()
    newmark_dense(M, C, K, n_steps=n_ref, **kw)
    ref_sps = n_ref / (time.perf_counter() - t0)
    rows.append(dict(case="numpy loop, np.linalg.solve each step (yardstick)",
                     steps_per_s=ref_sps, ratio=1.0, rt_factor_80kHz=ref_sps / FS,
                     goal="PERFORMANCE.md: 45 k steps/s"))
    n_np = 20000 if quick else 60000
    r = integrate(M, C, K, n_steps=n_np, engine="numpy", outputs=outs, decimate=80, **kw)
    rows.append(dict(case="numpy path, Woodbury (fallback without numba)",
                     steps_per_s=r.steps_per_s, ratio=r.steps_per_s / ref_sps,
                     rt_factor_80kHz=r.steps_per_s / FS, goal="55 k steps/s"))
    n_nb = 1_000_000 if quick else 4_000_000
    integrate(M, C, K, n_steps=1000, outputs=outs, decimate=80, **kw)   # warm-up / compile
    for label, o, dec in (("numba (level-pattern matrices), no outputs", [], 1),
                          ("numba, 30 outputs decimated to 1 kHz", outs, 80)):
        best = 0.0
        for _ in range(3):
            r = integrate(M, C, K, n_steps=n_nb, outputs=o, decimate=dec, **kw)
            best = max(best, r.steps_per_s)
        rows.append(dict(case=label, steps_per_s=best, ratio=best / ref_sps,
                         rt_factor_80kHz=best / FS, goal=">= 3 M steps/s, >= 65x"))
    # 600 s record at 80 kHz (48 M steps), 30 outputs at 1 kHz
    dur = 60.0 if quick else 600.0
    t0 = time.perf_counter()
    r = integrate(M, C, K, n_steps=int(dur * FS), outputs=outs, decimate=80, **kw)
    wall = time.perf_counter() - t0
    rows.append(dict(case=f"{dur:.0f} s record at 80 kHz -> 1 kHz, 30 channels",
                     steps_per_s=r.steps_per_s, ratio=r.steps_per_s / ref_sps,
                     rt_factor_80kHz=dur / wall, wall_s=wall, outputs_mb=r.data.nbytes / 1e6,
                     goal="600 s in <= 20 s"))
    # memory: traced peak of a 30 s run minus its outputs = the constant part
    tracemalloc.start()
    r = integrate(M, C, K, n_steps=int(30 * FS), outputs=outs, decimate=80, **kw)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rows.append(dict(case="memory beyond the decimated outputs (30 s run, tracemalloc)",
                     memory_mb=(peak - r.data.nbytes) / 1e6, outputs_mb=r.data.nbytes / 1e6,
                     goal="small constant (stage-1 rows of one block + filter state)"))
    # the real seed 003 model: 18 DOF, 8 meshes (3 lumped planets x 2 + 2), 45 channels
    try:
        import warnings

        from cmtools.simulation import simulate

        dur = 10.0 if quick else 60.0
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            rec = simulate("srikanth2016", dur, 1000.0, 1)
            wall = time.perf_counter() - t0
        md = rec.metadata["simulator"]
        sps = md["steps"] / wall                       # wall time including set-up
        rows.append(dict(case=f"simulate('srikanth2016', {dur:.0f} s): 18 DOF, 8 meshes, "
                              f"{len(rec.names)} channels", steps_per_s=sps, ratio=sps / ref_sps,
                         rt_factor_80kHz=dur / wall, wall_s=wall,
                         goal="end to end incl. wind, set-up and Record"))
        # a CMS-like record: 25.6 kHz output, every channel, field excitation, sensors
        from cmtools.simulation import Excitation

        dur = 5.0 if quick else 20.0

        def _yardstick_rt():                 # the numpy loop again, right beside the run
            t0, c0 = time.perf_counter(), time.process_time()
            newmark_dense(M, C, K, n_steps=20000, **kw)
            return np.array([20000 / (time.perf_counter() - t0) / FS,
                             20000 / (time.process_time() - c0) / FS])

        for fs_cms in (25600.0, 2000.0):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ref_before = _yardstick_rt()
                t0, c0 = time.perf_counter(), time.process_time()
                rec = simulate("srikanth2016", dur, fs_cms, 1, excitation=Excitation.field(),
                               sensors="cms")
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                ref_rt, ref_cpu = 0.5 * (ref_before + _yardstick_rt())
            md = rec.metadata["simulator"]
            rt = dur / wall
            rows.append(dict(case=f"simulate('srikanth2016', {dur:.0f} s, {fs_cms / 1e3:g} kHz, "
                                  f"field excitation, CMS sensors): {len(rec.names)} channels, "
                                  f"internal {md['fs_internal_hz'] / 1e3:.0f} kHz",
                             steps_per_s=md["steps"] / wall, ratio=md["steps"] / wall / ref_sps,
                             rt_factor_80kHz=rt, wall_s=wall,
                             rt_ratio_vs_numpy_80kHz=rt / ref_rt,
                             cpu_ratio_vs_numpy_80kHz=(dur / cpu) / ref_cpu,
                             goal="issue 12: >= 50x the numpy loop's real-time factor at 80 kHz "
                                  "at 25.6 kHz (yardstick: mean of a run just before and just "
                                  "after)"))
    except Exception as exc:  # the dynamics/records packages may be absent
        rows.append(dict(case="simulate('srikanth2016') skipped", goal=str(exc)[:80]))
    comp = _compile_seconds()
    rows.append(dict(case="numba compile time (empty cache, subprocess)", wall_s=comp,
                     goal="reported separately; cache=True reuses it"))
    return rows


if __name__ == "__main__":
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__))))
    from run import _print_rows

    _print_rows(run(quick="--quick" in sys.argv))
