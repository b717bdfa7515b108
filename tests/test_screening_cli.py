"""``cmtools campbell`` end to end, and the figure's labels not overlapping."""

from __future__ import annotations

import csv
import json

import pytest

from cmtools.cli import main
from cmtools.screening import campbell


def test_cli_writes_all_outputs(tmp_path, capsys):
    nf = tmp_path / "nf.csv"
    nf.write_text("order,frequency_hz\n1,1.64\n3,184.18\n14,149.6\n")
    out = tmp_path / "out"
    assert main(["campbell", "--drivetrain", "zhang2017-2mw", "--natural-frequencies", str(nf),
                 "--speed-range", "1000:2000", "--margin", "0.05", "-o", str(out)]) == 0
    files = sorted(p.name for p in out.iterdir())
    assert files == ["campbell.png", "crossings.csv", "crossings.json", "risks.csv",
                     "risks.json"]                              # no temporary files left
    crossings = json.loads((out / "crossings.json").read_text())
    for c in crossings:
        assert {"excitation", "natural_frequency_hz", "crossing_speed_rpm",
                "in_operating_range"} <= set(c)
    by = {(c["mode"], c["excitation"]): c for c in crossings}
    c = by[(3, "stage2.mesh.2x")]
    assert c["crossing_speed_rpm"] == pytest.approx(1178.294, abs=1e-3)
    assert c["in_operating_range"] is True and c["alias"].startswith("mesh2_2p")
    c = by[(14, "stage2.mesh.1x")]
    assert c["in_operating_range"] is False and c["in_margin_range"] is True
    risks = json.loads((out / "risks.json").read_text())
    assert len(risks) == len(crossings)
    assert {r["verdict"] for r in risks} == {"unassessed"}
    assert {"metric", "value", "threshold", "verdict", "reason"} <= set(risks[0])
    with open(out / "crossings.csv", newline="") as fh:
        assert len(list(csv.DictReader(fh))) == len(crossings)
    assert (out / "campbell.png").read_bytes()[:4] == b"\x89PNG"
    text = capsys.readouterr().out
    assert f"{len(crossings)} crossings" in text and "unassessed" in text


def test_cli_margin_preset(tmp_path, capsys):
    nf = tmp_path / "nf.json"
    nf.write_text("[149.6]")
    assert main(["campbell", "-d", "zhang2017-2mw", "--natural-frequencies", str(nf),
                 "--margin", "api684", "-o", str(tmp_path / "o")]) == 0
    crossings = json.loads((tmp_path / "o" / "crossings.json").read_text())
    assert any(c["excitation"] == "stage2.mesh.1x" for c in crossings)


def _overlaps(boxes):
    pairs = []
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            a, b = boxes[i], boxes[j]
            if a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1:
                pairs.append((i, j))
    return pairs


def test_plot_labels_do_not_overlap(reference):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    freqs = reference("seed002_zhang2017")["table_7_natural_frequencies"]["frequencies"]
    res = campbell("zhang2017-2mw", freqs)
    ax = res.plot()
    fig = ax.figure
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    from matplotlib.text import Text

    texts = [t for t in ax.texts if t.get_text()]
    box = (lambda t: Text.get_window_extent(t, r))           # the text only, not its leader
    mode_labels = [box(t) for t in texts if t.get_text().startswith("mode ")]
    line_labels = [box(t) for t in texts
                   if t.get_text().split(" ")[0] in {e.name for e in res.excitations}]
    assert len(mode_labels) == len(freqs)
    assert len(line_labels) >= len(res.excitations) - 2
    assert _overlaps(mode_labels) == [] and _overlaps(line_labels) == []
    # every crossing is drawn: scatter points = crossings
    n_points = sum(len(c.get_offsets()) for c in ax.collections)
    assert n_points == len(res.crossings)
    plt.close(fig)
