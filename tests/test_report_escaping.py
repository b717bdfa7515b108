"""Every name that comes from a user's file is inert in report.md and report.html."""

from __future__ import annotations

import numpy as np

from cmtools.records import Channel, Record
from cmtools.report import build_report, write_report

EVIL = '<script>alert("x")</script>'
DESCRIPTION = f"""
name = '{EVIL} **bold** [link](javascript:alert(1)) | pipe'
[[stages]]
type = "parallel"
gear = 97
pinion = 23
[[bearings]]
name = "<b>hss</b> `code` _u_"
key = "hss"
shaft = "shaft1"
rolling_elements = 13
element_diameter_mm = 20.0
pitch_diameter_mm = 100.0
[operating.speed_rpm]
cut_in = 100.0
rated = 600.0
cut_out = 700.0
"""


def test_user_names_are_escaped_in_markdown_and_html(tmp_path):
    toml = tmp_path / "evil.toml"
    toml.write_text(DESCRIPTION)
    fs = 2048.0
    t = np.arange(4096) / fs
    rec = Record([Channel("gear1/acceleration", np.sin(2 * np.pi * 230.0 * t)
                          + 0.01 * np.random.default_rng(0).normal(size=t.size),
                          "acceleration", "m/s^2")], fs,
                 metadata={"speed_rpm": 600.0, "site": "<iframe src=x>"})
    path = tmp_path / "<i>rec</i>.h5"
    rec.save(path)
    out = write_report(build_report(path, str(toml)), tmp_path / "r")
    import re

    # outside fenced code blocks (whose text Markdown shows verbatim, never as HTML)
    md = re.sub(r"```.*?```", "", (out / "report.md").read_text(), flags=re.S)
    html = (out / "report.html").read_text()
    for raw in (EVIL, "<script>", "<b>hss</b>", "<i>rec</i>", "<iframe"):
        assert raw not in md, raw
        assert raw not in html, raw
    assert not re.search(r"(?<!\\)\]\(javascript:", md)   # no live link from a name
    assert "\\[link\\](javascript:" in md
    assert "&lt;script&gt;" in md and "\\*\\*bold\\*\\*" in md
    assert "&lt;script&gt;" in html
