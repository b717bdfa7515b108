"""Envelope spectra per bearing, when the identification returns them, are drawn with their
defect lines inside the channel's section (the report renders, it does not judge)."""

from __future__ import annotations

import numpy as np
import pytest

from cmtools.analysis import envelope_spectrum
from cmtools.batch._synthetic import synthetic_record
from cmtools.report import build_report, write_report
from cmtools.report._figures import envelope_figure
from cmtools.report._overview import envelope_entry

FS = 20_000.0
BPFO = 106.9461            # hss_de.bpfo of srikanth2016's table at its speed (closed form)


def _outer_race_fault(seconds=2.0):
    """Impulses every 1/BPFO s ringing a 3 kHz resonance (damping 5 %), plus noise."""
    n = int(seconds * FS)
    t = np.arange(n) / FS
    x = np.zeros(n)
    ring = np.exp(-0.05 * 2 * np.pi * 3000 * t[:400]) * np.sin(2 * np.pi * 3000 * t[:400])
    for k in range(int(seconds * BPFO)):
        i = int(round(k / BPFO * FS))
        x[i:i + 400] += ring[: n - i]
    return x + 0.02 * np.random.default_rng(1).standard_normal(n)


def test_envelope_figure_shows_the_defect_line_where_the_envelope_peaks():
    es = envelope_spectrum(_outer_race_fault(), FS, band_hz=(2000.0, 4000.0))
    entry = envelope_entry("hss/acceleration/y", {"bearing": "hss_de", "envelope": es,
                                                  "lines": {"hss_de.bpfo": BPFO}})
    f, a = entry["frequency_hz"], entry["amplitude"]
    m = (f > 20) & (f < 3.5 * BPFO)
    # the envelope of periodic impacts is a line at BPFO (and harmonics): the strongest
    # component below 3.5 BPFO sits within one bin of BPFO (or of its harmonic)
    peak = f[m][np.argmax(a[m])]
    k = round(peak / BPFO)
    assert k >= 1 and abs(peak - k * BPFO) <= es.spectrum.resolution_hz
    fig = envelope_figure(entry)
    texts = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "hss_de.bpfo 106.9 Hz" in texts
    dashed = [ln for ln in fig.axes[0].get_lines() if ln.get_linestyle() == "--"]
    assert [float(ln.get_xdata()[0]) for ln in dashed] == [BPFO]


def test_report_draws_what_the_identification_returns(tmp_path, monkeypatch):
    import importlib
    import sys

    importlib.import_module("cmtools.analysis.identify")
    ident = sys.modules["cmtools.analysis.identify"]    # the package exports the function

    es = envelope_spectrum(_outer_race_fault(), FS, band_hz=(2000.0, 4000.0))
    real = ident.identify

    class WithEnvelopes:
        def __init__(self, res):
            self._res = res
            self.envelopes = [{"bearing": "hss_de", "envelope": es,
                               "lines": [{"name": "hss_de.bpfo", "frequency_hz": BPFO}]}]

        def __getattr__(self, name):
            return getattr(self._res, name)

    monkeypatch.setattr(ident, "identify", lambda *a, **k: WithEnvelopes(real(*a, **k)))
    rec = synthetic_record(18.0, duration_s=2.0, fs_hz=1024.0, seed=2, internal_torque=False)
    rep = build_report(rec, "srikanth2016", campbell=None)
    assert [(e["channel"], e["bearing"]) for e in rep.envelopes] == [
        ("gearbox/acceleration/y", "hss_de")]
    out = write_report(rep, tmp_path / "r")
    page = (out / "report.html").read_text()
    assert (out / "figures" / "envelope_gearbox_acceleration_y_0.png").is_file()
    section = page[page.index('<details id="ch-gearbox_acceleration_y">'):]
    section = section[:section.index("</details>")]
    assert 'id="fig-envelope_gearbox_acceleration_y_0"' in section


def test_an_entry_without_a_spectrum_is_left_out():
    assert envelope_entry("x", {"bearing": "b"}) is None
    with pytest.raises(TypeError):
        envelope_entry("x", {"bearing": "b", "envelope": {"frequency_hz": [1, 2],
                                                          "amplitude": [1, 2]},
                             "lines": [{"name": "l", "frequency_hz": object()}]})
