"""Compile the numba kernels once, at set-up (``python -m cmtools._warmup``; the Makefile runs
it after installing).

The kernels are compiled on first use and cached beside their modules (``cache=True``).
Cold, the simulator's Newmark kernel and its decimation take about 16 s to compile and
the analysis kernels (window, FFT untangling, wavelet packets) about 4 s; every process
that meets them before the cache exists pays that again (the two workers of ``make test``,
the first ``make demo``). This runs each of them once on a tiny input, so set-up pays it
once. It writes nothing but numba's cache files.
"""

from __future__ import annotations

import sys
import time
import warnings


def main() -> int:
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from cmtools.simulation import Excitation, simulate

        simulate("srikanth2016", 0.05, 1000.0, 1)
        simulate("srikanth2016", 0.05, 2048.0, 1, excitation=Excitation.field(), sensors="cms")
        from cmtools.batch._synthetic import synthetic_record
        from cmtools.report import build_report

        rec = synthetic_record(18.0, duration_s=2.0, fs_hz=1024.0, noise=0.02, seed=1)
        build_report(rec, "srikanth2016", campbell=None)
    print(f"cmtools: numba kernels compiled and cached in {time.perf_counter() - t0:.1f} s",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
