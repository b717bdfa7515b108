"""report.html renders in headless Chromium: every image decodes, the tables are there."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from cmtools.batch._synthetic import synthetic_record
from cmtools.report import build_report, write_report

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if Path("/usr/bin/chromium").exists()
                                        else None)
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars"]

# appended to a copy of the page only (the report itself carries no script)
PROBE = """<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  var tables = Array.prototype.map.call(document.querySelectorAll('[data-table]'),
                                        function (t) { return t.getAttribute('data-table'); });
  var d = document.createElement('div');
  d.id = 'probe';
  d.setAttribute('data-images', imgs.length);
  d.setAttribute('data-decoded', ok);
  d.setAttribute('data-tables', tables.join(','));
  document.body.appendChild(d);
});
</script>"""


def _probe(tmp_path, page: Path):
    """Load a copy of ``page`` with the probe script; return (images, decoded, tables)."""
    probe = page.with_name("probe.html")
    probe.write_text(page.read_text().replace("</body>", PROBE + "</body>"))
    res = _chromium(tmp_path, "--virtual-time-budget=10000", "--dump-dom", probe.as_uri())
    m = re.search(r'<div id="probe" data-images="(\d+)" data-decoded="(\d+)" '
                  r'data-tables="([^"]*)"', res.stdout)
    assert m, f"probe not found in the DOM; chromium stderr: {res.stderr[-800:]}"
    probe.unlink()
    return int(m.group(1)), int(m.group(2)), m.group(3).split(",")


def _chromium(tmp_path, *args, timeout=90):
    profile = tmp_path / "chromium-profile"
    cmd = [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (Debian package "
                                             "'chromium'; .ci/run installs it)")
def test_report_renders_in_chromium(tmp_path):
    from cmtools.drivetrain import load_drivetrain

    # seed 002 Table 7, as the preset carries it (tests/test_natural_frequency_sets.py)
    nat = list(load_drivetrain("zhang2017-2mw").natural_frequency_set().frequencies_hz)
    rec = synthetic_record(18.0, duration_s=4.0, fs_hz=2048.0, seed=5)
    rep = build_report(rec, "srikanth2016",
                       campbell={"drivetrain": "zhang2017-2mw", "natural_frequencies_hz": nat})
    out = write_report(rep, tmp_path / "report")
    page = out / "report.html"
    probe = out / "probe.html"
    probe.write_text(page.read_text().replace("</body>", PROBE + "</body>"))

    res = _chromium(tmp_path, "--virtual-time-budget=10000", "--dump-dom", probe.as_uri())
    m = re.search(r'<div id="probe" data-images="(\d+)" data-decoded="(\d+)" '
                  r'data-tables="([^"]*)"', res.stdout)
    assert m, f"probe not found in the DOM; chromium stderr: {res.stderr[-800:]}"
    n_img, n_ok, tables = int(m.group(1)), int(m.group(2)), m.group(3).split(",")
    assert n_img == 5                       # 2 spectra, energy map, band spectra, Campbell
    assert n_ok == n_img
    for t in ("record", "channels", "kinematics", "bands", "lines", "matched", "natural_candidates",
              "unexplained", "ground_truth", "risks"):
        assert t in tables

    shot = tmp_path / "report.png"
    res = _chromium(tmp_path, "--window-size=1280,2400", f"--screenshot={shot}", page.as_uri())
    assert shot.is_file() and shot.stat().st_size > 10_000, res.stderr[-800:]
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (Debian package "
                                             "'chromium'; .ci/run installs it)")
def test_demo_report_opens_in_chromium(tmp_path, demo_run):
    """What `make demo` writes opens in a browser with every figure decoded."""
    res, out = demo_run
    assert res.returncode == 0, res.stderr
    page = out / "report" / "report.html"
    n_img, n_ok, tables = _probe(tmp_path, page)
    n_png = len(list((page.parent / "figures").glob("*.png")))
    assert n_img == n_png >= 10 and n_ok == n_img
    for t in ("record", "kinematics", "matched", "unexplained", "ground_truth", "risks"):
        assert t in tables
