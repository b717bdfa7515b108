"""Make docs/simulated_cms.png (srikanth2016) and docs/simulated_cms_zhang2017.png
(zhang2017-2mw at 1790 rpm): a simulated CMS record's HSS-bearing housing sensor with and
without a seeded outer-race defect on the preset's HSS bearing (run from the repository
root: python benchmarks/figure_simulated_cms.py [srikanth2016|zhang2017-2mw]).

Prints the numbers the README quotes."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from scipy import signal

FS = 25600.0
DURATION = 10.0
SENSOR = "hss_bearing/acceleration/radial"


#: figure, record length s, speed rpm, envelope band Hz (zhang2017-2mw: above its
#: high-speed mesh harmonics, which fill 2.5-4.5 kHz and modulate at the mesh rate)
FIGURES = {"srikanth2016": ("docs/simulated_cms.png", DURATION, None, (2500.0, 4500.0)),
           "zhang2017-2mw": ("docs/simulated_cms_zhang2017.png", 5.0, 1790.0, (5000.0, 9000.0))}


def make(drivetrain="srikanth2016", path=None, duration=None, speed_rpm=None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cmtools._atomic import atomic_path
    from cmtools.simulation import Excitation, simulate

    d_path, d_dur, d_speed, band_hz = FIGURES.get(
        drivetrain, (f"docs/simulated_cms_{drivetrain}.png", DURATION, None, (2500.0, 4500.0)))
    path = path or d_path
    duration = duration or d_dur
    speed_rpm = speed_rpm or d_speed
    kw = dict(excitation=Excitation.field(), sensors="cms", speed_rpm=speed_rpm)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        healthy = simulate(drivetrain, duration, FS, 1, **kw)
        faulty = simulate(drivetrain, duration, FS, 1, faults=["outer_race:gear3:severity=1"],
                          **kw)
    row = faulty.metadata["faults"][0]
    bpfo = row["defect_frequency_hz"]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.5))
    out = {}
    for rec, label, color in ((healthy, "healthy", "0.35"), (faulty, "outer-race defect", "C3")):
        x = rec.channel(SENSOR).data
        f, P = signal.welch(x, FS, nperseg=8192)
        ax1.semilogy(f, np.sqrt(P), color=color, lw=0.7, label=label)
        b, a = signal.butter(4, list(band_hz), btype="band", fs=FS)
        env = np.abs(signal.hilbert(signal.filtfilt(b, a, x)))
        fe, Pe = signal.welch(env - env.mean(), FS, nperseg=int(4 * FS))
        ax2.plot(fe, np.sqrt(Pe), color=color, lw=0.8, label=label)
        band = (fe > 0.97 * bpfo) & (fe < 1.03 * bpfo)
        out[label] = dict(rms=float(x.std()), envelope_at_bpfo=float(np.sqrt(Pe[band].max())),
                          envelope_median=float(np.median(np.sqrt(
                              Pe[(fe > 5) & (fe < 4.5 * bpfo)]))))
    ax1.set_xlim(0, 10000)
    ax1.set_xlabel("frequency (Hz)")
    ax1.set_ylabel("amplitude spectral density (m/s$^2$/$\\sqrt{Hz}$)")
    sp = f", {speed_rpm:g} rpm" if speed_rpm else ""
    ax1.set_title(f"{drivetrain}{sp}, HSS bearing housing sensor, {FS / 1000:g} kHz, "
                  f"{duration:g} s")
    ax1.legend(loc="upper right")
    for k in range(1, 5):
        ax2.axvline(k * bpfo, color="C0", lw=0.6, ls="--",
                    label="BPFO harmonics" if k == 1 else None)
    ax2.set_xlim(0, 4.5 * bpfo)
    ax2.set_xlabel("frequency (Hz)")
    ax2.set_ylabel(f"envelope ASD, {band_hz[0] / 1000:g}-{band_hz[1] / 1000:g} kHz band "
                   "(m/s$^2$/$\\sqrt{Hz}$)")
    ax2.legend(loc="upper right")
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return dict(drivetrain=drivetrain, bpfo_hz=bpfo, bearing=row["geometry"], **out)


if __name__ == "__main__":
    import sys

    for name in (sys.argv[1:] or list(FIGURES)):
        print(make(name))
