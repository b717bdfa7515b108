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
  var bottom = function (id) {
    var el = document.getElementById(id);
    return el ? Math.round(el.getBoundingClientRect().bottom + window.scrollY) : -1;
  };
  var d = document.createElement('div');
  d.id = 'probe';
  d.setAttribute('data-images', imgs.length);
  d.setAttribute('data-decoded', ok);
  d.setAttribute('data-tables', tables.join(','));
  d.setAttribute('data-first', [bottom('warnings'), bottom('resonance'),
                                bottom('channel-summary')].join(','));
  d.setAttribute('data-size', [document.documentElement.scrollWidth,
                               document.documentElement.scrollHeight,
                               window.innerWidth].join(','));
  document.body.appendChild(d);
});
</script>"""

WIDTH, HEIGHT = 1400, 900


def _probe(tmp_path, page: Path):
    """Load a copy of ``page`` with the probe script in a 1400 x 900 window: a dict with
    images, decoded, tables, first (bottoms of the warnings, resonance and channel-summary
    boxes, px from the top of the page), size (scroll width, scroll height, window width)."""
    probe = page.with_name("probe.html")
    probe.write_text(page.read_text().replace("</body>", PROBE + "</body>"))
    res = _chromium(tmp_path, f"--window-size={WIDTH},{HEIGHT}", "--virtual-time-budget=10000",
                    "--dump-dom", probe.as_uri())
    m = re.search(r'<div id="probe" data-images="(\d+)" data-decoded="(\d+)" '
                  r'data-tables="([^"]*)" data-first="([^"]*)" data-size="([^"]*)"', res.stdout)
    assert m, f"probe not found in the DOM; chromium stderr: {res.stderr[-800:]}"
    probe.unlink()
    return {"images": int(m.group(1)), "decoded": int(m.group(2)),
            "tables": m.group(3).split(","),
            "first": [int(v) for v in m.group(4).split(",")],
            "size": [int(v) for v in m.group(5).split(",")]}


def _chromium(tmp_path, *args, timeout=90):
    profile = tmp_path / "chromium-profile"
    cmd = [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def _first_screen_holds(p):
    warnings, resonance, summary = p["first"]
    assert 0 < warnings <= HEIGHT and 0 < resonance <= HEIGHT and 0 < summary <= HEIGHT, p
    scroll_w, scroll_h, win_w = p["size"]
    assert win_w == WIDTH
    assert scroll_w <= WIDTH, p                 # no horizontal scrolling
    return scroll_h


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (Debian package "
                                             "'chromium'; .ci/run installs it)")
def test_report_renders_in_chromium(tmp_path):
    rec = synthetic_record(18.0, duration_s=4.0, fs_hz=2048.0, seed=5)
    rep = build_report(rec, "srikanth2016", campbell={"drivetrain": "zhang2017-2mw"})
    out = write_report(rep, tmp_path / "report")
    page = out / "report.html"
    p = _probe(tmp_path, page)
    # 2 spectra, the acceleration channel's envelope (srikanth2016 declares bearings), energy
    # map, band spectra, Campbell
    assert p["images"] == 6
    assert p["decoded"] == p["images"]
    for t in ("channel_summary", "risks", "lines", "unexplained", "ground_truth",
              "kinematics", "record", "channels"):
        assert t in p["tables"]
    _first_screen_holds(p)
    # the card names the other drivetrain as such
    assert "ANOTHER DRIVETRAIN on request: zhang2017-2mw" in page.read_text()

    shot = tmp_path / "report.png"
    res = _chromium(tmp_path, f"--window-size={WIDTH},{HEIGHT}", f"--screenshot={shot}",
                    page.as_uri())
    assert shot.is_file() and shot.stat().st_size > 10_000, res.stderr[-800:]
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (Debian package "
                                             "'chromium'; .ci/run installs it)")
@pytest.mark.xdist_group("demo")          # one worker runs the demo (pytest -n, loadgroup)
def test_demo_report_opens_in_chromium(tmp_path, demo_run):
    """What `make demo` writes: at most 2 MB, self-contained, the first 900 px hold the
    warnings, the resonance verdict and the per-channel line summary, at most 12 screens of
    900 px at 1400 px width, no horizontal scrolling, every figure decoded."""
    res, out = demo_run
    assert res.returncode == 0, res.stderr
    page = out / "report" / "report.html"
    assert page.stat().st_size <= 2_000_000
    p = _probe(tmp_path, page)
    n_png = len(list((page.parent / "figures").glob("*.png")))
    assert p["images"] == n_png >= 10 and p["decoded"] == p["images"]
    assert "channel_summary" in p["tables"] and "risks" in p["tables"]
    height = _first_screen_holds(p)
    assert height <= 12 * HEIGHT, height
