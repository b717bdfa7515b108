"""Properties of modes() on random chains (hypothesis): conservation and consistency."""

from __future__ import annotations

import numpy as np
import scipy.linalg
from hypothesis import given, settings, strategies as st

from cmtools.dynamics import Damper, Inertia, Spring, assemble, modes

pos = st.floats(min_value=0.1, max_value=1e3, allow_nan=False, allow_infinity=False)


@st.composite
def chains(draw):
    n = draw(st.integers(min_value=2, max_value=6))
    J = [draw(pos) for _ in range(n)]
    k = [draw(pos) for _ in range(n - 1)]
    c = [draw(st.floats(min_value=0.0, max_value=2.0)) for _ in range(n - 1)]
    grounded = draw(st.booleans())
    return J, k, c, grounded


@settings(max_examples=40, deadline=None)
@given(chains())
def test_random_chains(chain):
    J, k, c, grounded = chain
    n = len(J)
    e = np.eye(n)
    springs = [Spring(f"s{i}", "shaft", k[i], e[i + 1] - e[i], c[i]) for i in range(n - 1)]
    if grounded:
        springs.append(Spring("ground", "coupling", k[0], e[0]))
    model = assemble([f"b{i}.rotation" for i in range(n)], [f"b{i}" for i in range(n)],
                     ["rotation"] * n, [Inertia(f"b{i}", "rotation", J[i], e[i]) for i in range(n)],
                     springs, [Damper("friction", 0.01, e[-1])])
    res = modes(model)
    # frequencies: the generalised eigenvalues, independent of the matching machinery
    w2 = np.sort(scipy.linalg.eigvals(model.K, model.M).real)
    assert np.allclose(res.omega_rad_s ** 2, np.clip(w2, 0, None), rtol=1e-7,
                       atol=1e-9 * w2.max())
    assert res.rigid.sum() == (0 if grounded else 1)
    assert np.allclose(res.kinetic_energy_share.sum(axis=1), 1.0)
    el = res.elastic
    assert np.allclose(np.nansum(res.strain_energy_share[el], axis=1), 1.0)
    # every damped eigenvalue is an eigenvalue of the state matrix, in the left half plane
    lam = np.linalg.eigvals(model.state_matrix())
    for s in res.eigenvalues[el]:
        assert np.min(np.abs(lam - s)) <= 1e-6 * max(abs(s), 1.0)
        assert s.real <= 1e-9
    assert np.all((res.damping_ratio[el] >= -1e-9))
