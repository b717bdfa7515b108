"""Figure of the simulated run-up (docs/runup_simulated_campbell.png).

``cmtools.oma.runup(record, "srikanth2016", channel=[ims, ...])`` on the record of
benchmarks/validate_runup.py: srikanth2016, rotor 12 -> 20 rpm at 0.05 rpm/s (160 s), 2048 Hz,
``Excitation.field()``, stripped to the five CMS accelerometers and the rotor tacho. The map
is the IMS bearing accelerometer's (the first channel given); resonances (circles) come from
all five channels; crosses mark the predicted crossings the record does not show.

Run: ``python benchmarks/figure_runup_sim.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
DOCS = HERE.parent / "docs"
sys.path.insert(0, str(HERE))


def main():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cmtools.oma import runup
    from validate_runup import field_record

    rec, _ = field_record()
    first = "ims_bearing/acceleration/radial"
    chans = [first] + [n for n in rec.names if "acceleration" in n and n != first]
    res = runup(rec, "srikanth2016", channel=chans)
    fig, ax = plt.subplots(figsize=(10, 6))
    res.plot(ax=ax, max_lines=14)
    ax.set_title("measured Campbell diagram, simulated run-up 12 -> 20 rpm (srikanth2016, "
                 "IMS bearing map; resonances from 5 CMS accelerometers)", fontsize=9)
    fig.tight_layout()
    out = DOCS / "runup_simulated_campbell.png"
    fig.savefig(out, dpi=90)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
