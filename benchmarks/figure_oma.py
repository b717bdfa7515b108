"""Figures of the README's OMA and run-up tour (docs/oma_stabilisation.png, docs/runup_campbell.png).

1. ``cmtools.oma.natural_frequencies`` on a simulated srikanth2016 record (60 s at 2048 Hz,
   rectangular mesh stiffness, ``Excitation.field()``, the 18 DOF channels): stabilisation
   diagram over the first singular value, modes and harmonics told apart.
2. ``cmtools.oma.runup`` on the synthetic run-up of tests/test_oma_runup.py (600 -> 1500 rpm,
   orders 2, 3, 5, 7 through modes at 40 and 110 Hz; order 9 tracked, not excited).

Run: ``python benchmarks/figure_oma.py [RECORD.h5]``.
"""

from __future__ import annotations

import sys
import types
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DOCS = HERE.parent / "docs"
sys.path.insert(0, str(HERE.parent / "tests"))
sys.path.insert(0, str(HERE))


def main(argv):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cmtools.oma import natural_frequencies, runup
    from cmtools.records import Record
    from validate_oma import dof_channels

    if argv:
        rec = Record.load(argv[0])
    else:
        from cmtools.simulation import simulate
        from cmtools.simulation.excitation import Excitation

        rec = simulate("srikanth2016", 60.0, 2048.0, 7, excitation=Excitation.field())
    res = natural_frequencies(rec, drivetrain="srikanth2016", channels=dof_channels(rec))
    ax = res.plot()
    ax.set_title(f"SSI-cov, srikanth2016 {rec.duration_s:g} s rectangular mesh: "
                 f"{sum(r['label'] == 'mode' for r in res.rows)} modes, "
                 f"{sum(r['label'] == 'harmonic' for r in res.rows)} harmonics")
    ax.figure.tight_layout()
    ax.figure.savefig(DOCS / "oma_stabilisation.png", dpi=110)
    plt.close(ax.figure)
    print(res.to_frame().drop(columns=["reason"]).to_string())

    from test_oma_runup import MODES, ORDERS, _record

    lines = [(f"order {k}", k / 60.0) for k in ORDERS + (9,)]
    model = types.SimpleNamespace(frequency_hz=np.array([f for f, _ in MODES]),
                                  rigid=np.array([False, False]))
    ru = runup(_record(), lines=lines, model=model, band_hz=(1.0, 250.0))
    ax = ru.plot()
    ax.set_ylim(0, 250)
    ax.set_title("measured Campbell diagram: synthetic run-up 600 -> 1500 rpm (modes 40, 110 Hz)")
    ax.figure.tight_layout()
    ax.figure.savefig(DOCS / "runup_campbell.png", dpi=110)
    plt.close(ax.figure)
    print(ru.to_frame().to_string())


if __name__ == "__main__":
    main(sys.argv[1:])
