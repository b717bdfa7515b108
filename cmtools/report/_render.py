"""HTML and Markdown renderings of a :class:`Report` (private).

The first screen (1400 x 900 px) answers what an engineer reading twenty reports a morning
asks first: which machine at which speed (and how steady), the warnings, per vibration
channel its strongest lines and overall velocity, and the resonance verdict. Everything
else is one click away: per-channel sections folded (``<details>``), long tables as CSV
beside the page (``tables/``), provenance folded.

The HTML page is self-contained by default: inline CSS, figures embedded as base64 PNG, no
script and no network access (``embed_figures=False`` links ``figures/*.png`` instead).
"""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

import pandas as pd

from cmtools.report._jsonutil import slug
from cmtools.report._overview import N_CHANNELS_SHOWN, VELOCITY_BAND_HZ

__all__ = ["render_html", "render_markdown"]

_CSS = """
body{font-family:-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:0;color:#1f2328;
background:#f6f8fa;font-size:14px}
main{max-width:1320px;margin:0 auto;padding:10px 22px 30px;background:#fff;overflow-wrap:anywhere}
h1{font-size:1.3em;margin:.2em 0 .1em}h2{font-size:1.1em;border-bottom:1px solid #d0d7de;
padding-bottom:.15em;margin:1.1em 0 .4em}h3{font-size:1em;margin:.8em 0 .3em}
table{border-collapse:collapse;font-size:12.5px;margin:.3em 0 .6em;max-width:100%}
th,td{border:1px solid #d0d7de;padding:2px 6px;text-align:left;vertical-align:top}
th{background:#f6f8fa}td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
figure{margin:.4em 0 .8em}figure img{max-width:100%;height:auto;border:1px solid #eaeef2}
figcaption{font-size:12px;color:#57606a;margin-top:.2em}
.sub{color:#57606a;margin:0 0 .4em}.ok{color:#1a7f37}.bad{color:#cf222e}.warn{color:#9a6700}
.note{font-size:12.5px;color:#57606a}code{font-size:12px}
.box{border:1px solid #d0d7de;border-radius:6px;padding:4px 10px;margin:.35em 0}
.box.w{border-color:#d4a72c;background:#fff8c5}.box.r{border-color:#cf222e;background:#ffebe9}
.box.g{border-color:#1a7f37;background:#dafbe1}.box p,.box ul{margin:.15em 0}
.box ul{padding-left:1.2em}.box li{margin:.05em 0}
.cards{display:flex;flex-wrap:wrap;gap:6px;margin:.3em 0}
.card{border:1px solid #d0d7de;border-radius:6px;padding:2px 10px}
.card b{font-size:1.15em;margin-right:.35em}.card span{font-size:12px;color:#57606a}
#channel-summary td.lines{font-size:12px}#channel-summary td:first-child,
#channel-summary td:nth-child(2){white-space:nowrap}
details{border:1px solid #eaeef2;border-radius:6px;margin:.3em 0;padding:2px 10px}
details>summary{cursor:pointer;font-weight:600;padding:2px 0}
details[open]>summary{margin-bottom:.3em}
pre{white-space:pre-wrap;font-size:11.5px}
"""

#: rows shown on the page for a table whose whole is in tables/*.csv
PAGE_ROWS = 25


def _fmt(v) -> str:
    if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _amp(v: float) -> str:
    return f"{v:.4g}" if 1e-3 <= abs(v) < 1e5 else f"{v:.3g}"


def _cols(frame, cols):
    return frame[[c for c in cols if c in frame.columns]]


_PEAK_COLS = ["frequency_hz", "amplitude", "unit", "snr_db", "confidence", "category",
              "match", "line_frequency_hz", "error_hz", "ground_truth_name"]
_RISK_COLS = ["excitation", "mode", "natural_frequency_hz", "crossing_speed_rpm", "verdict",
              "reason"]
_LINE_COLS = ["line", "kind", "line_frequency_hz", "channels", "strongest_channel",
              "amplitude", "unit"]


# ---- shared summary text ------------------------------------------------------------------
def _speed_text(report) -> str:
    sp = report.speed_spread
    t = f"{report.speed_rpm:.5g} rpm ({report.speed_source}"
    if sp:
        t += (f"; {sp['channel']}: {sp['min_rpm']:.4g}-{sp['max_rpm']:.4g} rpm, spread "
              f"{100 * sp['spread']:.2g} % std/mean")
    else:
        t += "; no speed channel, spread unknown"
    return t + ")"


def _drivetrain_text(report) -> str:
    d = report.drivetrain
    given = d.get("given_as") or d["name"]
    return given if given == d["name"] else f"{given} ({d['name']})"


def _resonance_lines(report) -> tuple[str, str, list[str]]:
    """(css class, headline, detail lines) of the resonance card."""
    c = report.campbell
    if c is None:
        why = next((n for n in report.notes if n.startswith("resonance not screened")),
                   "resonance not screened")
        return "w", "Resonance: not screened", [why]
    which = (f"{c.drivetrain} (the record's drivetrain)" if c.own_drivetrain else
             f"ANOTHER DRIVETRAIN on request: {c.drivetrain}, not the record's "
             f"{c.record_drivetrain}")
    counts = c.counts()
    cls = "r" if counts["risk"] else "w" if counts["unassessed"] or not c.own_drivetrain else "g"
    lines = [f"{which}; {c.basis}; margin {100 * c.margin:.3g} %"]
    flags = c.risk_flags
    lines += [f"risk: {f}" for f in flags[:4]] + ([f"... {len(flags) - 4} more"]
                                                  if len(flags) > 4 else [])
    from cmtools.report._record_modes import card_lines

    lines += card_lines(report.record_modes)
    return cls, f"Resonance: {c.verdict}", lines


def _lines_text(lines, unit, html_out=True) -> str:
    parts = []
    for ln in lines:
        name = ln["name"]
        txt = f"{name} {ln['frequency_hz']:.4g} Hz: {_amp(ln['amplitude'])}"
        if html_out:
            cls = {"matched": "", "natural_candidate": "warn", "unexplained": "bad"}.get(
                ln.get("category"), "")
            txt = f'<span class="{cls}">{html.escape(txt)}</span>' if cls else html.escape(txt)
        parts.append(txt)
    sep = " &middot; " if html_out else "; "
    return sep.join(parts) + (f" {html.escape(unit) if html_out else unit}" if parts else "")


# ---- HTML ---------------------------------------------------------------------------------
def _html_table(frame: pd.DataFrame, table_id: str, max_rows: int = PAGE_ROWS,
                link: dict | None = None) -> str:
    more = ""
    if link is not None:
        more = (f'<p class="note">{min(max_rows, len(frame))} of {link["rows"]} rows shown; all in '
                f'<a href="{html.escape(link["file"])}">{html.escape(link["file"])}</a></p>')
    if frame is None or not len(frame):
        return f'<p class="note" data-table="{table_id}">(none)</p>' + more
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    rows = []
    for rec in frame.head(max_rows).itertuples(index=False):
        cells = []
        for v in rec:
            num = isinstance(v, (int, float)) and not isinstance(v, bool)
            cells.append(f'<td class="num">{html.escape(_fmt(v))}</td>' if num
                         else f"<td>{html.escape(_fmt(v))}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return (f'<table id="{table_id}" data-table="{table_id}"><thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(rows)}</tbody></table>{more}")


def _html_figure(fig: dict, folder: Path, embed: bool) -> str:
    if embed:
        data = base64.b64encode((folder / fig["file"]).read_bytes()).decode("ascii")
        src = f"data:image/png;base64,{data}"
    else:
        src = html.escape(fig["file"])
    return (f'<figure id="fig-{html.escape(fig["id"])}"><img alt="{html.escape(fig["title"])}" '
            f'src="{src}"><figcaption>{html.escape(fig["caption"])}</figcaption></figure>')


def _cards(summary: dict) -> str:
    gt = summary.get("ground_truth")
    items = [("explained peaks", str(summary["n_matched"]), "ok"),
             ("natural-frequency candidates", str(summary["n_natural_candidates"]), "warn"),
             ("unexplained peaks", str(summary["n_unexplained"]),
              "bad" if summary["n_unexplained"] else "ok")]
    if gt:
        items.append(("ground-truth lines found", f"{gt['found']} / {gt['lines_below_nyquist']}",
                      "ok" if gt["found"] == gt["lines_below_nyquist"] else "warn"))
    return ('<div class="cards" id="counts">' + "".join(
        f'<div class="card"><b class="{c}">{html.escape(v)}</b><span>{html.escape(k)}</span>'
        "</div>" for k, v, c in items)
        + f'<div class="card"><span>peaks of confidence &ge; '
          f'{summary["confidence_threshold"]:g}; all peaks in '
          '<a href="tables/peaks.csv">tables/peaks.csv</a></span></div></div>')


def _channel_summary(report) -> str:
    ov = report.overview
    if ov is None or not len(ov):
        return '<p class="note" id="channel-summary">No vibration channel analysed.</p>'
    lo, hi = VELOCITY_BAND_HZ
    zones = ov["zone"].notna().any()
    head = ("<tr><th>channel</th><th>unit</th>"
            f"<th>velocity RMS {lo:g}-{hi:g} Hz [mm/s]</th>" + ("<th>zone</th>" if zones else "")
            + "<th>peaks: explained / fn? / unexplained</th><th>5 strongest lines "
              "(name, frequency: amplitude, peak)</th></tr>")
    rows = []
    for r in ov.head(N_CHANNELS_SHOWN).itertuples(index=False):
        v = ("&ndash;" if r.velocity_rms_mm_s is None or (isinstance(r.velocity_rms_mm_s, float)
                                                          and math.isnan(r.velocity_rms_mm_s))
             else f"{r.velocity_rms_mm_s:.3g}")
        counts = (f'{r.n_matched} / <span class="warn">{r.n_natural_candidates}</span> / '
                  f'<span class="{"bad" if r.n_unexplained else "ok"}">{r.n_unexplained}</span>')
        rows.append(f'<tr><td><a href="#ch-{slug(r.channel)}">{html.escape(r.channel)}</a></td>'
                    f"<td>{html.escape(r.unit)}</td><td class=\"num\">{v}</td>"
                    + (f"<td>{html.escape(r.zone or '')}</td>" if zones else "")
                    + f'<td class="num">{counts}</td>'
                    f'<td class="lines">{_lines_text(r.lines, r.unit)}</td></tr>')
    more = ('<p class="note">&ndash;: no overall velocity (not a translational acceleration). '
            "Lines: confident peaks by amplitude, named by the identification (fn?: "
            "natural-frequency candidate, ?: unexplained).")
    if len(ov) > N_CHANNELS_SHOWN:
        more += (f' {len(ov) - N_CHANNELS_SHOWN} more vibration channels: '
                 '<a href="#spectra">all channels</a>.')
    more += "</p>"
    return (f'<table id="channel-summary" data-table="channel_summary"><thead>{head}</thead>'
            f"<tbody>{''.join(rows)}</tbody></table>{more}")


def _channels_text(report) -> str:
    """'every vibration channel analysed', or how many were when a choice left some out."""
    from cmtools.report._build import ANALYSED_QUANTITIES, is_internal

    ch = report.channels
    if ch is None or not len(ch) or "analysed" not in ch:
        return "every vibration channel analysed"
    internal = [is_internal(q, str(n)) for q, n in zip(ch["quantity"], ch["name"])]
    able = ch[ch["quantity"].isin(ANALYSED_QUANTITIES) & ~pd.Series(internal, index=ch.index)]
    done = int(able["analysed"].astype(bool).sum())
    if done == len(able):
        return "every vibration channel analysed"
    return f"{done} of {len(able)} vibration channels analysed, as chosen"


def _first_screen(report, summary) -> list[str]:
    e = html.escape
    rec = report.record
    parts = [f"<h1>{e(report.title)}</h1>",
             f'<p class="sub" id="machine"><b>{e(_drivetrain_text(report))}</b> at '
             f"<b>{e(_speed_text(report))}</b>; {rec['duration_s']:.4g} s at "
             f"{rec['fs_hz']:g} Hz, {rec['n_channels']} channels"
             + (f" ({e(str(rec['source']))})" if rec.get("source") else "") + "</p>"]
    w = report.warnings
    if w:
        parts.append('<div class="box w" id="warnings"><p><b>Warnings</b></p><ul>' + "".join(
            f"<li><code>{e(x['code'])}</code> {e(x['message'])}</li>" for x in w) + "</ul></div>")
    else:
        parts.append('<div class="box g" id="warnings"><p><b>Warnings: none</b> (speed '
                     "steady, drivetrain as recorded, record long enough, "
                     f"{e(_channels_text(report))})</p></div>")
    cls, head, lines = _resonance_lines(report)
    parts.append(f'<div class="box {cls}" id="resonance"><p><b>{e(head)}</b> '
                 '<a href="#campbell">diagram and crossings</a></p><ul>'
                 + "".join(f"<li>{e(x)}</li>" for x in lines) + "</ul></div>")
    parts += [_channel_summary(report), _cards(summary)]
    return parts


def _channel_details(report, figs, folder, embed) -> list[str]:
    ov = report.overview.set_index("channel") if report.overview is not None and \
        len(report.overview) else None
    by_id = {f["id"]: f for f in figs}
    out = []
    thr = report.confidence_threshold
    for cs in report.spectra:
        fid = f"spectrum_{slug(cs.channel)}"
        pk = cs.peaks[cs.peaks["confidence"] >= thr]
        n = pk["category"].value_counts()
        extra = ""
        if ov is not None and cs.channel in ov.index:
            v = ov.loc[cs.channel, "velocity_rms_mm_s"]
            if v is not None and not (isinstance(v, float) and math.isnan(v)):
                extra = f", {v:.3g} mm/s RMS"
        head = (f"{cs.channel} [{cs.unit}]: {int(n.get('matched', 0))} explained, "
                f"{int(n.get('natural_candidate', 0))} fn?, {int(n.get('unexplained', 0))} "
                f"unexplained{extra}")
        if cs.envelope is not None:
            fams = list(dict.fromkeys(cs.envelope.found["family"]))
            head += (f"; bearing path: {', '.join(fams)}" if fams
                     else "; bearing path: no bearing line")
        body = [_html_figure(by_id[fid], folder, embed)] if fid in by_id else []
        if f"envelope_{slug(cs.channel)}" in by_id:
            body.append(_html_figure(by_id[f"envelope_{slug(cs.channel)}"], folder, embed))
        top = pk.sort_values("amplitude", ascending=False)
        body.append(_html_table(_cols(top, _PEAK_COLS), f"peaks_{slug(cs.channel)}", 15))
        out.append(f'<details id="ch-{slug(cs.channel)}"><summary>{html.escape(head)}</summary>'
                   + "".join(body) + "</details>")
    return out


_NO_FIGURES = ("Figures were not drawn (written with --no-figures); run `cmtools report` "
               "on the record without it to draw them.")


def render_html(report, figures: list[dict], folder: Path, tables: list[dict] = (),
                embed_figures: bool = True, *, figures_drawn: bool = True) -> str:
    """The HTML page (figures read from ``folder/figures``; embedded unless
    ``embed_figures`` is False; a note instead when ``figures_drawn`` is False)."""
    summary = report.summary()
    figs = {}
    for f in figures:
        figs.setdefault(f["section"], []).append(f)
    links = {t["id"]: t for t in tables}
    e = html.escape
    emb = embed_figures
    parts = [f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
             f'<meta name="viewport" content="width=device-width">'
             f"<title>{e(report.title)}</title><style>{_CSS}</style></head><body><main>"]
    parts += _first_screen(report, summary)

    if report.baseline is not None:
        parts += _baseline_html(report)
    parts.append('<h2 id="spectra">Channels: spectra and peaks (click to open)</h2>')
    if not figures_drawn:
        parts.append(f'<p class="note">{e(_NO_FIGURES)}</p>')
    parts += _channel_details(report, figs.get("spectra", []) + figs.get("internal_torque", [])
                              + figs.get("envelope", []), folder, emb)

    parts.append('<h2 id="campbell">Resonance: Campbell diagram and crossings</h2>')
    c = report.campbell
    if c is not None:
        r = c.risks
        inside = r[r["in_margin_range"].astype(bool)] if len(r) and "in_margin_range" in \
            r.columns else r
        parts.append(f'<p class="note">{e(c.drivetrain)}: {len(c.natural_frequencies_hz)} '
                     f"natural frequencies ({e(c.basis)}), margin {100 * c.margin:.3g} %, "
                     f"{len(c.crossings)} crossings in {c.speed_range_rpm[0]:.5g}-"
                     f"{c.speed_range_rpm[1]:.5g} rpm, {len(inside)} inside the widened "
                     "operating range.</p>")
        parts.append("<details><summary>Campbell diagram</summary>"
                     + "".join(_html_figure(f, folder, emb) for f in figs.get("campbell", []))
                     + "</details>")
        order = inside.assign(_o=inside["verdict"].map({"risk": 0, "unassessed": 1,
                                                        "low": 2}).fillna(3)) \
            if len(inside) else inside
        if len(order):
            order = order.sort_values(["_o", "crossing_speed_rpm"])
        parts.append("<details><summary>Crossings inside the widened operating range "
                     f"({len(inside)}: " + ", ".join(f"{n} {v}" for v, n in c.counts().items())
                     + ")</summary>" + _html_table(_cols(order, _RISK_COLS), "risks", 12,
                                                links.get("crossings")) + "</details>")
        if c.notes:
            parts.append('<p class="note">' + "; ".join(e(n) for n in c.notes) + "</p>")
    else:
        parts.append(f'<p class="note">{e(_resonance_lines(report)[2][0])}</p>')

    parts.append('<h2 id="identified">Lines, ground truth, kinematics</h2>')
    lines = links.get("lines")
    from cmtools.report._tables import lines_found

    parts.append("<details><summary>Explained lines, one row per line at its strongest channel"
                 f" ({lines['rows'] if lines else 0})</summary>"
                 + _html_table(_cols(lines_found(report).sort_values("amplitude",
                                                                      ascending=False),
                                     _LINE_COLS), "lines", PAGE_ROWS, lines) + "</details>")
    un = report.unexplained
    nc = report.natural_candidates
    parts.append(f"<details{' open' if len(un) else ''}><summary>Unexplained peaks ({len(un)}) "
                 f"and natural-frequency candidates ({len(nc)})</summary>"
                 + _html_table(_cols(un, ["channel"] + _PEAK_COLS), "unexplained")
                 + _html_table(_cols(nc, ["channel"] + _PEAK_COLS + ["natural_frequency_hz"]),
                               "natural_candidates") + "</details>")
    if report.ground_truth is not None:
        gt = summary["ground_truth"]
        parts.append(f"<details><summary>Ground truth of the simulation: {gt['found']} of "
                     f"{gt['lines_below_nyquist']} excited lines below Nyquist found "
                     f"({gt['mesh_found']} of {gt['mesh_lines']} mesh lines)</summary>"
                     + _html_table(report.ground_truth[report.ground_truth["found"].astype(bool)]
                                   .head(PAGE_ROWS), "ground_truth", PAGE_ROWS,
                                   links.get("ground_truth")) + "</details>")
    kin = links.get("kinematics")
    parts.append(f"<details><summary>Kinematic table at {report.speed_rpm:.6g} rpm (below "
                 f"Nyquist: {kin['rows'] if kin else 0} lines incl. sidebands)</summary>"
                 + _html_table(_kin_page(report), "kinematics", PAGE_ROWS, kin) + "</details>")

    if report.wavelet is not None:
        ws = report.wavelet
        parts.append(f'<h2 id="wavelet">Wavelet-packet band energies ({e(ws.channel)})</h2>')
        b = ws.bands.sort_values("energy", ascending=False).head(8)
        parts.append("<details><summary>Band-energy map, band spectra and the most energetic "
                     "bands</summary>"
                     + "".join(_html_figure(f, folder, emb) for f in figs.get("wavelet_packets",
                                                                              []))
                     + _html_table(_cols(b, ["node", "nominal_low_hz", "nominal_high_hz",
                                             "energy_fraction", "lines"]), "bands", 8,
                                   links.get("wavelet_bands"))
                     + _html_table(ws.band_peaks, "band_peaks") + "</details>")

    parts.append('<h2 id="provenance">Record, notes and provenance</h2>')
    parts.append("<details><summary>Record</summary>" + _html_table(_record_table(report),
                                                                    "record", 20)
                 + _html_table(report.channels, "channels", PAGE_ROWS, links.get("channels"))
                 + "</details>")
    if report.notes:
        parts.append(f"<details open><summary>Notes ({len(report.notes)})</summary><ul>"
                     + "".join(f'<li class="note">{e(n)}</li>' for n in report.notes)
                     + "</ul></details>")
    parts.append("<details><summary>Provenance and settings</summary><pre>"
                 + e(json.dumps({"provenance": report.provenance, "settings": report.settings},
                                indent=1)) + "</pre></details>")
    if tables:
        parts.append('<p class="note">Tables beside this page: ' + " &middot; ".join(
            f'<a href="{e(t["file"])}">{e(t["id"])}</a> ({t["rows"]} rows)' for t in tables)
            + "; everything also in report.json.</p>")
    parts.append("</main></body></html>\n")
    return "\n".join(parts)


def _baseline_frame(report) -> pd.DataFrame:
    rows = report.baseline["rows"]
    f = pd.DataFrame(rows, columns=["indicator", "value", "baseline", "threshold", "ratio",
                                    "above", "bin", "baseline_n"])
    f["indicator"] = [i[4:] if i.startswith("ind:") else i for i in f["indicator"]]
    f["above"] = ["ALERT" if a else "" for a in f["above"]]
    f = f.rename(columns={"ratio": "value/threshold", "above": "above threshold",
                          "baseline": "baseline centre"})
    return f.sort_values("value/threshold", ascending=False, kind="mergesort")


def _baseline_html(report) -> list[str]:
    b = report.baseline
    e = html.escape
    n_above = sum(r["above"] for r in b["rows"])
    src = f" ({e(b['file'])})" if b.get("file") else ""
    head = (f'<h2 id="baseline">Indicators against the baseline of turbine {e(b["turbine"])}</h2>'
            f'<p class="note">{len(b["rows"])} indicators of this record against the '
            f"turbine's baseline{src} in the operating bin of its speed; {n_above} above their "
            "alert threshold (the fleet rule: cmtools.indicators.fleet).</p>")
    frame = _baseline_frame(report)
    # the alerts and the indicators nearest their thresholds first; the rest one click away
    shown = max(BASELINE_ROWS_SHOWN, n_above)
    out = [head, _html_table(frame.head(shown), "baseline", max_rows=shown)]
    if len(frame) > shown:
        out.append(f"<details><summary>all {len(frame)} indicators against the baseline"
                   f"</summary>{_html_table(frame, 'baseline_all', max_rows=len(frame))}"
                   "</details>")
    return out


#: rows of the baseline comparison shown unfolded (every alert is, however many)
BASELINE_ROWS_SHOWN = 10


def _kin_page(report) -> pd.DataFrame:
    kin = report.kinematics
    nyq = report.record["nyquist_hz"]
    k = kin[(kin["kind"] != "sideband") & (kin["frequency_hz"] > 0) & (kin["frequency_hz"] < nyq)]
    return _cols(k.sort_values("frequency_hz"), ["name", "kind", "source", "harmonic",
                                                  "frequency_hz"])


def _record_table(report) -> pd.DataFrame:
    r = report.record
    return pd.DataFrame([{"field": k, "value": _fmt(v)} for k, v in (
        ("file", r.get("file_name")), ("SHA-256", r.get("sha256")),
        ("start time (UTC)", r["start_time"]), ("sample rate [Hz]", r["fs_hz"]),
        ("samples", r["n_samples"]), ("duration [s]", r["duration_s"]),
        ("source", r.get("source")), ("speed [rpm]", report.speed_rpm),
        ("speed from", report.speed_source), ("drivetrain", report.drivetrain["name"]),
        ("reference shaft", report.drivetrain["reference_shaft"]))])


# ---- Markdown ---------------------------------------------------------------------------
_MD_SPECIAL = str.maketrans({"&": "&amp;", "<": "&lt;", ">": "&gt;", "\\": "\\\\",
                             "`": "\\`", "*": "\\*", "_": "\\_", "[": "\\[",
                             "]": "\\]", "|": "\\|", "#": "\\#", "\n": " ", "\r": " "})


def _md(text) -> str:
    """Text from a user's file (names, metadata) made inert in Markdown: no raw HTML (``&``,
    ``<``, ``>`` as entities), no emphasis, links, code or table breaks (backslash escapes),
    one line."""
    return str(text).translate(_MD_SPECIAL)


def _md_table(frame: pd.DataFrame, max_rows: int = 12) -> str:
    if frame is None or not len(frame):
        return "(none)\n"
    cols = [_md(c) for c in frame.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for rec in frame.head(max_rows).itertuples(index=False):
        lines.append("| " + " | ".join(_md(_fmt(v)) for v in rec) + " |")
    return "\n".join(lines) + "\n"


def render_markdown(report, figures: list[dict], tables: list[dict] = (), *,
                    figures_drawn: bool = True) -> str:
    """The Markdown page: the same first-screen summary and links (figures in
    ``figures/``, tables in ``tables/``)."""
    s = report.summary()
    out = [f"# {_md(report.title)}\n\n",
           f"**{_md(_drivetrain_text(report))}** at **{_md(_speed_text(report))}**; "
           f"{report.record['duration_s']:.4g} s at {report.record['fs_hz']:g} Hz.\n\n"]
    if report.warnings:
        out.append("**Warnings**\n\n" + "".join(f"- `{_md(w['code'])}` {_md(w['message'])}\n"
                                                for w in report.warnings) + "\n")
    else:
        out.append("**Warnings:** none.\n\n")
    _, head, lines = _resonance_lines(report)
    out.append(f"**{_md(head)}**\n\n" + "".join(f"- {_md(x)}\n" for x in lines) + "\n")
    ov = report.overview
    if ov is not None and len(ov):
        lo, hi = VELOCITY_BAND_HZ
        out.append(f"| channel | unit | v RMS {lo:g}-{hi:g} Hz [mm/s] | zone | explained / fn? / "
                   "unexplained | 5 strongest lines |\n|---|---|---|---|---|---|\n")
        for r in ov.head(N_CHANNELS_SHOWN).itertuples(index=False):
            v = r.velocity_rms_mm_s
            v = "" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.3g}"
            out.append(f"| {_md(r.channel)} | {_md(r.unit)} | {v} | {r.zone or ''} | {r.n_matched} / "
                       f"{r.n_natural_candidates} / {r.n_unexplained} | "
                       f"{_md(_lines_text(r.lines, r.unit, html_out=False))} |\n")
        if len(ov) > N_CHANNELS_SHOWN:
            out.append(f"\n{len(ov) - N_CHANNELS_SHOWN} more vibration channels in "
                       "report.html and report.json.\n")
    gt = s.get("ground_truth")
    out.append(f"\nPeaks of confidence >= {s['confidence_threshold']:g}: {s['n_matched']} "
               f"explained, {s['n_natural_candidates']} natural-frequency candidates, "
               f"{s['n_unexplained']} unexplained"
               + (f"; ground truth {gt['found']} of {gt['lines_below_nyquist']} lines found"
                  if gt else "") + ".\n")
    if report.baseline is not None:
        b = report.baseline
        out += [f"\n## Indicators against the baseline of turbine {_md(b['turbine'])}\n\n",
                f"{sum(r['above'] for r in b['rows'])} of {len(b['rows'])} above their alert "
                "threshold.\n\n", _md_table(_baseline_frame(report), max_rows=40)]
    if report.envelopes:
        out.append("\n## Bearing path (envelope)\n\n" + "".join(
            f"- {_md(e.channel)}: {_md(e.summary())}\n" for e in report.envelopes))
    if len(report.unexplained):
        out += ["\n## Unexplained peaks\n\n",
                _md_table(_cols(report.unexplained, ["channel"] + _PEAK_COLS))]
    if report.campbell is not None:
        r = report.campbell.risks
        r = r[(r["verdict"] == "risk") & r["in_margin_range"].astype(bool)] if len(r) else r
        if len(r):
            out += ["\n## Resonance risks\n\n", _md_table(_cols(r, _RISK_COLS))]
    out.append("\n## Figures\n\n" + ("".join(f"- [{_md(f['title'])}]({f['file']})\n"
                                               for f in figures) if figures_drawn
                                       else f"{_NO_FIGURES}\n"))
    if tables:
        out.append("\n## Tables\n\n" + "".join(f"- [{t['id']}]({t['file']}): {_md(t['title'])} "
                                               f"({t['rows']} rows)\n" for t in tables))
    if report.notes:
        out += ["\n## Notes\n\n"] + [f"- {_md(n)}\n" for n in report.notes]
    out.append("\nEverything, with provenance and settings, is in report.json.\n")
    return "".join(out)
