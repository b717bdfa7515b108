"""pyOMA2 SSI-cov with its own automatic clustering (peer yardstick for the OMA benchmark)."""

from __future__ import annotations

import logging

import numpy as np


def pyoma2_ssi_cov(y, fs, *, br, ordmax, step=2, quick="Magalhaes", freqlim=None):
    """Frequencies and damping pyOMA2 finds, no input from cmtools (data: channels x samples)."""
    logging.getLogger("pyoma2").setLevel(logging.ERROR)
    from pyoma2.algorithms import SSI
    from pyoma2.algorithms.data.run_params import Clustering
    from pyoma2.setup import SingleSetup

    ss = SingleSetup(np.ascontiguousarray(y.T), fs=fs)
    alg = SSI(name="ssicov", method="cov", br=br, ordmax=ordmax, step=step, calc_unc=False)
    ss.add_algorithms(alg)
    ss.run_by_name("ssicov")
    alg.add_clustering(Clustering(name="auto", quick=quick, freqlim=freqlim))
    alg.run_all_clustering()
    cr = alg.result.clustering_results["auto"]
    fn = np.atleast_1d(np.asarray(cr.Fn if cr.Fn is not None else [], dtype=float))
    xi = np.atleast_1d(np.asarray(cr.Xi if cr.Xi is not None else [], dtype=float))
    o = np.argsort(fn)
    return fn[o], xi[o]
