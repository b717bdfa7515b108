"""HTML and Markdown renderings of a :class:`Report` (private).

The HTML page is self-contained: inline CSS, figures embedded as base64 PNG, no script and
no network access. The Markdown file links the PNGs in ``figures/``.
"""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

import pandas as pd

__all__ = ["render_html", "render_markdown", "section_tables"]

_CSS = """
body{font-family:-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:0;color:#1f2328;
background:#f6f8fa}
main{max-width:1180px;margin:0 auto;padding:18px 28px 40px;background:#fff}
h1{font-size:1.55em;margin:.4em 0 .2em}h2{font-size:1.2em;border-bottom:1px solid #d0d7de;
padding-bottom:.2em;margin-top:1.8em}h3{font-size:1.0em;margin:1.2em 0 .4em}
table{border-collapse:collapse;font-size:12.5px;margin:.4em 0 1em}
th,td{border:1px solid #d0d7de;padding:3px 7px;text-align:left;vertical-align:top}
th{background:#f6f8fa}td.num{text-align:right;font-variant-numeric:tabular-nums}
tr:nth-child(even) td{background:#fbfcfd}
figure{margin:.6em 0 1.4em}figure img{max-width:100%;height:auto;border:1px solid #eaeef2}
figcaption{font-size:12px;color:#57606a;margin-top:.3em}
.cards{display:flex;flex-wrap:wrap;gap:10px;margin:.8em 0}
.card{border:1px solid #d0d7de;border-radius:6px;padding:8px 12px;min-width:130px}
.card b{display:block;font-size:1.35em}.card span{font-size:12px;color:#57606a}
.ok{color:#1a7f37}.bad{color:#cf222e}.warn{color:#9a6700}
.note{font-size:12.5px;color:#57606a}code{font-size:12px}
"""

_KIN_COLS = ["name", "kind", "source", "harmonic", "frequency_hz", "alias", "below_nyquist"]
_PEAK_COLS = ["channel", "frequency_hz", "amplitude", "unit", "snr_db", "confidence",
              "match_name", "match_kind", "match_frequency_hz", "error_hz", "also_matches",
              "ground_truth_name"]
_CAND_COLS = ["channel", "frequency_hz", "amplitude", "unit", "snr_db", "confidence",
              "natural_frequency_hz", "error_hz", "damping_ratio", "ground_truth_name"]
_UNEXP_COLS = ["channel", "frequency_hz", "amplitude", "unit", "snr_db", "confidence",
               "ground_truth_name"]
_GT_COLS = ["name", "kind", "frequency_hz", "below_nyquist", "excited", "found",
            "detected_frequency_hz", "error_hz", "amplitude", "channel"]
_BAND_COLS = ["node", "path", "nominal_low_hz", "nominal_high_hz", "effective_low_hz",
              "effective_high_hz", "energy", "energy_fraction", "lines"]
_RISK_COLS = ["excitation", "alias", "mode", "natural_frequency_hz", "crossing_speed_rpm",
              "in_margin_range", "verdict", "reason"]


def _fmt(v) -> str:
    if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _cols(frame, cols):
    return frame[[c for c in cols if c in frame.columns]]


def section_tables(report) -> dict:
    """The tables the HTML and Markdown pages show, keyed by a short id."""
    thr = report.confidence_threshold
    kin = report.kinematics
    out = {
        "record": pd.DataFrame([{"field": k, "value": _fmt(v)} for k, v in (
            ("file", report.record.get("file_name")), ("SHA-256", report.record.get("sha256")),
            ("start time (UTC)", report.record["start_time"]),
            ("sample rate [Hz]", report.record["fs_hz"]),
            ("Nyquist [Hz]", report.record["nyquist_hz"]),
            ("samples", report.record["n_samples"]),
            ("duration [s]", report.record["duration_s"]),
            ("source", report.record.get("source")),
            ("speed [rpm]", report.speed_rpm), ("speed from", report.speed_source),
            ("drivetrain", report.drivetrain["name"]),
            ("reference shaft", report.drivetrain["reference_shaft"]))]),
        "channels": report.channels,
        "kinematics": _cols(kin[kin["kind"] != "sideband"], _KIN_COLS),
        "matched": _cols(report.matched, _PEAK_COLS),
        "natural_candidates": _cols(report.natural_candidates, _CAND_COLS),
        "unexplained": _cols(report.unexplained, _UNEXP_COLS),
    }
    ident = report.identified
    out["weak"] = ident[ident["confidence"] < thr]
    m = report.matched
    if len(m):
        rows = []
        for name, g in m.groupby("match_name", sort=False):
            best = g.loc[g["amplitude"].astype(float).idxmax()]
            rows.append({"line": name, "kind": best["match_kind"],
                         "line_frequency_hz": best["match_frequency_hz"],
                         "channels": int(g["channel"].nunique()),
                         "strongest_channel": best["channel"],
                         "amplitude": best["amplitude"], "unit": best["unit"],
                         "frequency_hz": best["frequency_hz"],
                         "best_confidence": float(g["confidence"].max())})
        out["lines"] = pd.DataFrame(rows).sort_values("line_frequency_hz").reset_index(drop=True)
    else:
        out["lines"] = pd.DataFrame()
    if report.wavelet is not None:
        b = report.wavelet.bands.sort_values("energy", ascending=False).head(12)
        out["bands"] = _cols(b, _BAND_COLS)
        out["band_peaks"] = report.wavelet.band_peaks
    if report.ground_truth is not None:
        out["ground_truth"] = _cols(report.ground_truth, _GT_COLS)
    if report.campbell is not None:
        r = report.campbell.risks
        if len(r) and "in_margin_range" in r.columns:
            r = r[r["in_margin_range"].astype(bool)]
        out["risks"] = _cols(r, _RISK_COLS)
    return out


# ---- HTML -------------------------------------------------------------------------------
def _html_table(frame: pd.DataFrame, table_id: str, max_rows: int = 400) -> str:
    if frame is None or not len(frame):
        return f'<p class="note" data-table="{table_id}">(none)</p>'
    rows = []
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    for rec in frame.head(max_rows).itertuples(index=False):
        cells = []
        for v in rec:
            num = isinstance(v, (int, float)) and not isinstance(v, bool)
            cells.append(f'<td class="num">{html.escape(_fmt(v))}</td>' if num
                         else f"<td>{html.escape(_fmt(v))}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    more = (f'<p class="note">{len(frame) - max_rows} more rows in report.json</p>'
            if len(frame) > max_rows else "")
    return (f'<table id="{table_id}" data-table="{table_id}"><thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(rows)}</tbody></table>{more}")


def _html_figure(fig: dict, folder: Path) -> str:
    data = base64.b64encode((folder / fig["file"]).read_bytes()).decode("ascii")
    return (f'<figure id="fig-{html.escape(fig["id"])}"><img alt="{html.escape(fig["title"])}" '
            f'src="data:image/png;base64,{data}"><figcaption>{html.escape(fig["caption"])}'
            "</figcaption></figure>")


def _cards(summary: dict) -> str:
    gt = summary.get("ground_truth")
    items = [("speed [rpm]", f"{summary['speed_rpm']:.6g}", ""),
             ("matched peaks", str(summary["n_matched"]), "ok"),
             ("natural-frequency candidates", str(summary["n_natural_candidates"]), "warn"),
             ("unexplained peaks", str(summary["n_unexplained"]),
              "bad" if summary["n_unexplained"] else "ok"),
             ("risk flags", str(len(summary["risk_flags"])),
              "bad" if summary["risk_flags"] else "ok"),
             ("crossings to check", str(summary["crossings_to_check"]),
              "warn" if summary["crossings_to_check"] else "ok")]
    if gt:
        items.append(("ground truth found", f"{gt['found']} / {gt['lines_below_nyquist']}",
                      "ok" if gt["found"] == gt["lines_below_nyquist"] else "warn"))
    return '<div class="cards">' + "".join(
        f'<div class="card"><b class="{c}">{html.escape(v)}</b><span>{html.escape(k)}</span></div>'
        for k, v, c in items) + "</div>"


def render_html(report, figures: list[dict], folder: Path) -> str:
    """The self-contained HTML page (figures read from ``folder/figures``)."""
    t = section_tables(report)
    summary = report.summary()
    figs = {}
    for f in figures:
        figs.setdefault(f["section"], []).append(f)
    e = html.escape
    thr = report.confidence_threshold
    parts = [f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
             f"<title>{e(report.title)}</title><style>{_CSS}</style></head><body><main>",
             f"<h1>{e(report.title)}</h1>",
             f'<p class="note">{e(report.drivetrain["name"])} at {report.speed_rpm:.6g} rpm '
             f'({e(report.speed_source)}); cmtools {e(report.provenance["versions"]["cmtools"])}'
             "</p>", _cards(summary),
             '<p class="note">Sections: <a href="#record">record</a> &middot; '
             '<a href="#kinematics">kinematic table</a> &middot; <a href="#spectra">spectra</a>'
             ' &middot; <a href="#wavelet">wavelet packets</a> &middot; '
             '<a href="#internal-torque">internal torque</a> &middot; '
             '<a href="#identified">identified frequencies</a> &middot; '
             '<a href="#campbell">Campbell</a> &middot; <a href="#provenance">provenance</a></p>']
    if summary["risk_flags"]:
        parts.append("<p class=\"bad\">Risk flags: " + "; ".join(e(r) for r in
                                                                 summary["risk_flags"][:12])
                     + (" ..." if len(summary["risk_flags"]) > 12 else "") + "</p>")
    parts += ['<h2 id="record">1. Record</h2>', _html_table(t["record"], "record"),
              "<h3>Channels</h3>", _html_table(t["channels"], "channels"),
              f'<h2 id="kinematics">2. Kinematic frequencies at {report.speed_rpm:.6g} rpm</h2>',
              f'<p class="note">Sidebands are left out here '
              f'({int((report.kinematics["kind"] == "sideband").sum())} lines, all in '
              "report.json) but are used for matching.</p>",
              _html_table(t["kinematics"], "kinematics"),
              '<h2 id="spectra">3. Spectra with identified peaks</h2>']
    parts += [_html_figure(f, folder) for f in figs.get("spectra", [])]
    parts.append('<h2 id="wavelet">4. Wavelet-packet band energies</h2>')
    if report.wavelet is not None:
        parts += [_html_figure(f, folder) for f in figs.get("wavelet_packets", [])]
        parts += ["<h3>Most energetic bands</h3>", _html_table(t["bands"], "bands"),
                  "<h3>Peaks of the band spectra shown</h3>",
                  _html_table(t["band_peaks"], "band_peaks")]
    else:
        parts.append('<p class="note">Not computed (see notes).</p>')
    parts.append('<h2 id="internal-torque">5. Internal torque</h2>')
    if figs.get("internal_torque"):
        parts += [_html_figure(f, folder) for f in figs["internal_torque"]]
    else:
        parts.append('<p class="note">The record has no internal-torque channel.</p>')
    parts += ['<h2 id="identified">6. Identified frequencies</h2>',
              f'<p class="note">Peaks with confidence &ge; {thr:g} (see SCHEMA.md for the '
              f"confidence and the matching tolerance); {len(t['weak'])} weaker peaks are in "
              "report.json.</p>",
              "<h3>Kinematic lines found (one row per line, strongest channel)</h3>",
              _html_table(t["lines"], "lines"),
              "<h3>Matched peaks (every channel)</h3>", _html_table(t["matched"], "matched"),
              "<h3>Natural-frequency candidates</h3>",
              _html_table(t["natural_candidates"], "natural_candidates"),
              "<h3>Unexplained</h3>", _html_table(t["unexplained"], "unexplained")]
    if "ground_truth" in t:
        gt = summary["ground_truth"]
        parts += ['<h3 id="ground-truth">Comparison with the ground truth</h3>',
                  f"<p>{gt['found']} of {gt['lines_below_nyquist']} excited lines below Nyquist "
                  f"found ({gt['mesh_found']} of {gt['mesh_lines']} mesh lines).</p>",
                  _html_table(t["ground_truth"], "ground_truth")]
    parts.append('<h2 id="campbell">7. Campbell diagram and risk table</h2>')
    if report.campbell is not None:
        c = report.campbell
        parts += [f'<p class="note">{e(c.drivetrain)}: {len(c.natural_frequencies_hz)} natural '
                  f"frequencies, margin {100 * c.margin:.3g} %, {len(c.crossings)} crossings in "
                  f"{c.speed_range_rpm[0]:.5g}-{c.speed_range_rpm[1]:.5g} rpm.</p>"]
        parts += [_html_figure(f, folder) for f in figs.get("campbell", [])]
        parts += ["<h3>Crossings inside the margin range</h3>", _html_table(t["risks"], "risks")]
    else:
        parts.append('<p class="note">Not screened: no natural frequencies or modes given.</p>')
    parts += ['<h2 id="provenance">8. Provenance</h2>',
              f"<pre>{e(json.dumps({'provenance': report.provenance, 'settings': report.settings}, indent=1))}</pre>"]
    if report.notes:
        parts += ["<h3>Notes</h3><ul>"] + [f"<li>{e(n)}</li>" for n in report.notes] + ["</ul>"]
    parts.append("</main></body></html>\n")
    return "\n".join(parts)


# ---- Markdown ---------------------------------------------------------------------------
_MD_SPECIAL = str.maketrans({"&": "&amp;", "<": "&lt;", ">": "&gt;", "\\": "\\\\",
                             "`": "\\`", "*": "\\*", "_": "\\_", "[": "\\[",
                             "]": "\\]", "|": "\\|", "#": "\\#", "\n": " ", "\r": " "})


def _md(text) -> str:
    """Text from a user's file (names, metadata) made inert in Markdown: no raw HTML (``&``,
    ``<``, ``>`` as entities), no emphasis, links, code or table breaks (backslash escapes),
    one line."""
    return str(text).translate(_MD_SPECIAL)


def _md_table(frame: pd.DataFrame, max_rows: int = 200) -> str:
    if frame is None or not len(frame):
        return "(none)\n"
    cols = [_md(c) for c in frame.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for rec in frame.head(max_rows).itertuples(index=False):
        lines.append("| " + " | ".join(_md(_fmt(v)) for v in rec) + " |")
    if len(frame) > max_rows:
        lines.append(f"\n{len(frame) - max_rows} more rows in report.json")
    return "\n".join(lines) + "\n"


def render_markdown(report, figures: list[dict]) -> str:
    """The Markdown page (figures linked from ``figures/``)."""
    t = section_tables(report)
    s = report.summary()
    figs = {}
    for f in figures:
        figs.setdefault(f["section"], []).append(f)

    def img(sec):
        return "".join(f"![{_md(f['title'])}]({f['file']})\n\n*{_md(f['caption'])}*\n\n"
                       for f in figs.get(sec, []))

    out = [f"# {_md(report.title)}\n",
           f"{_md(report.drivetrain['name'])} at {report.speed_rpm:.6g} rpm "
           f"({_md(report.speed_source)}). "
           f"Matched {s['n_matched']}, natural-frequency candidates {s['n_natural_candidates']}, "
           f"unexplained {s['n_unexplained']}, risk flags {len(s['risk_flags'])}.\n",
           "## 1. Record\n", _md_table(t["record"]), "\n### Channels\n", _md_table(t["channels"]),
           f"\n## 2. Kinematic frequencies at {report.speed_rpm:.6g} rpm\n",
           _md_table(t["kinematics"]), "\n## 3. Spectra with identified peaks\n", img("spectra"),
           "## 4. Wavelet-packet band energies\n"]
    if report.wavelet is not None:
        out += [img("wavelet_packets"), _md_table(t["bands"]), "\n", _md_table(t["band_peaks"])]
    else:
        out.append("Not computed (see notes).\n")
    out.append("\n## 5. Internal torque\n")
    out.append(img("internal_torque") or "The record has no internal-torque channel.\n")
    out += [f"\n## 6. Identified frequencies (confidence >= {report.confidence_threshold:g})\n",
            "### Kinematic lines found\n", _md_table(t["lines"]),
            "\n### Matched peaks\n", _md_table(t["matched"]), "\n### Natural-frequency candidates\n",
            _md_table(t["natural_candidates"]), "\n### Unexplained\n", _md_table(t["unexplained"])]
    if "ground_truth" in t:
        g = s["ground_truth"]
        out += ["\n### Comparison with the ground truth\n",
                f"{g['found']} of {g['lines_below_nyquist']} excited lines below Nyquist found.\n\n",
                _md_table(t["ground_truth"])]
    out.append("\n## 7. Campbell diagram and risk table\n")
    if report.campbell is not None:
        out += [img("campbell"), _md_table(t["risks"])]
    else:
        out.append("Not screened: no natural frequencies or modes given.\n")
    out += ["\n## 8. Provenance\n", "```json\n",
            json.dumps({"provenance": report.provenance, "settings": report.settings}, indent=1),
            "\n```\n"]
    if report.notes:
        out += ["\n### Notes\n"] + [f"- {_md(n)}\n" for n in report.notes]
    return "".join(out)
