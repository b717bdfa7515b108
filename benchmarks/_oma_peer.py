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
    o = np.argsort(cr.Fn)
    return np.asarray(cr.Fn)[o], np.asarray(cr.Xi)[o]
