"""Provenance of a computed result: package versions, BLAS and CPU, for record metadata.

Floating-point results of linear algebra depend on the BLAS kernels the CPU selects
(OpenBLAS picks per-CPU kernels at run time; ``OPENBLAS_CORETYPE`` forces one), so a record
says where it was computed: :func:`provenance` is stored as ``metadata["provenance"]`` of
simulated records.
"""

from __future__ import annotations

import contextlib
import os
import platform

__all__ = ["provenance"]

#: CPU flags that change which BLAS / numba kernels run
_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512vl", "neon", "asimd")


def _cpu() -> dict:
    out = {"machine": platform.machine(), "model": platform.processor() or None, "flags": []}
    with contextlib.suppress(OSError):
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                key, _, value = line.partition(":")
                key = key.strip()
                if key == "model name" and not out["model"]:
                    out["model"] = value.strip()
                elif key == "model name":
                    out["model"] = value.strip()
                elif key in ("flags", "Features"):
                    have = set(value.split())
                    out["flags"] = [f for f in _FLAGS if f in have]
                    break
    return out


def _blas() -> dict:
    info: dict = {}
    with contextlib.suppress(Exception):
        import numpy as np

        dep = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        info.update(name=dep.get("name"), version=dep.get("version"))
    with contextlib.suppress(Exception):
        import threadpoolctl

        for lib in threadpoolctl.threadpool_info():
            if lib.get("user_api") == "blas":
                info.update(runtime=lib.get("internal_api"),
                            core_type=lib.get("architecture"), threads=lib.get("num_threads"))
                break
    if os.environ.get("OPENBLAS_CORETYPE"):
        info["OPENBLAS_CORETYPE"] = os.environ["OPENBLAS_CORETYPE"]
    return info


def provenance() -> dict:
    """Where and with what a result was computed.

    Returns
    -------
    dict
        ``cmtools``, ``python``, ``numpy``, ``scipy``, ``numba`` versions, ``blas`` (library,
        version, the run-time core type OpenBLAS chose when ``threadpoolctl`` is installed)
        and ``cpu`` (machine, model, the SIMD flags that select kernels).
    """
    from cmtools import __version__

    out = {"cmtools": __version__, "python": platform.python_version()}
    for mod in ("numpy", "scipy", "numba"):
        try:
            out[mod] = __import__(mod).__version__
        except ImportError:
            out[mod] = None
    out["blas"] = _blas()
    out["cpu"] = _cpu()
    return out
