"""Figures of the report (private). matplotlib's object API only (no pyplot state), so the
figures can be drawn in worker threads; matplotlib is imported inside the functions."""

from __future__ import annotations

import numpy as np

from cmtools.report._jsonutil import slug
from cmtools.report._labels import place_labels
from cmtools.report._skirt import is_skirt

__all__ = ["render_figures", "DPI"]

DPI = 100
#: peaks marked per category and panel (all are in the tables)
MAX_MARKERS = 40
#: spectrum points drawn per panel (a panel is at most 1000 px wide)
MAX_POINTS = 4000
_COLORS = {"matched": "#1a7f37", "natural_candidate": "#d9822b", "unexplained": "#cf222e"}
_MARKERS = {"matched": "v", "natural_candidate": "D", "unexplained": "x"}
_LABELS = {"matched": "explained (kinematic family or load skirt)", "natural_candidate":
           "natural-frequency candidate", "unexplained": "unexplained"}


def _figure(w=10.0, h=4.6):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _no_minor(ax):
    """No minor ticks on a log axis, and plain tick labels (1e-05, 0.001, 100): mathtext
    powers of ten cost a parse per label and figure."""
    from matplotlib.ticker import FuncFormatter, NullLocator

    ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))


def _unit(u: str) -> str:
    return f" [{u}]" if u else ""


def _spectrum_panel(ax, cs, threshold, fmax, fmin=0.0, n_labels=12, title=None, natural=None):
    s = cs.spectrum
    f, a = s.frequency_hz, s.values
    m = (f >= fmin) & (f <= fmax)
    f, a = f[m], a[m]
    if len(a) > 2 * MAX_POINTS:      # the maximum of each block: peaks stay, the drawing
        k = int(np.ceil(len(a) / MAX_POINTS))       # has a few points per pixel
        nn = len(a) // k * k
        idx = np.argmax(a[:nn].reshape(-1, k), axis=1) + np.arange(0, nn, k)
        f, a = f[idx], a[idx]
    ax.plot(f, a, lw=0.5, color="0.5", label=f"amplitude spectrum ({s.window}, "
                                                f"df = {s.resolution_hz:.3g} Hz)")
    ax.set_yscale("log")
    _no_minor(ax)
    pk = cs.peaks[(cs.peaks["frequency_hz"] >= fmin) & (cs.peaks["frequency_hz"] <= fmax)].copy()
    # broad-peak rows carry no line amplitude: mark them on the spectrum curve
    missing = pk["amplitude"].isna()
    if missing.any():
        pk.loc[missing, "amplitude"] = [s.value_at(f) for f in pk.loc[missing, "frequency_hz"]]
    pk["amplitude"] = pk["amplitude"].astype(float)
    pos = a[a > 0]
    floor = float(np.median(pos)) if pos.size else 1e-12
    top = max(float(pos.max()) if pos.size else 1.0, floor * 10)
    ax.set_ylim(floor / 5, top * 400)
    ax.set_xlim(fmin, fmax)
    shown_markers = []
    # the legend counts what the headline counts: confident peaks (weaker ones are in
    # tables/peaks.csv, not marked); every confident peak in view is marked up to
    # MAX_MARKERS per category, lines before skirt peaks (only lines get labels)
    conf = pk[pk["confidence"] >= threshold]
    for cat in ("matched", "natural_candidate", "unexplained"):
        allc = conf[conf["category"] == cat]
        order = allc.assign(_skirt=is_skirt(allc["match"]))
        sub = order.sort_values(["_skirt", "amplitude"], ascending=[True, False]).head(MAX_MARKERS)
        if len(sub):
            shown = "" if len(sub) == len(allc) else f", {len(sub)} strongest marked"
            shown_markers.extend(zip(sub["frequency_hz"], sub["amplitude"] * 1.25))
            ax.plot(sub["frequency_hz"], sub["amplitude"] * 1.25, _MARKERS[cat], ms=5,
                    color=_COLORS[cat], label=f"{_LABELS[cat]} ({len(allc)}{shown})", mfc="none"
                    if cat != "unexplained" else None)
    _natural_lines(ax, natural, fmin, fmax)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"amplitude (peak){_unit(s.unit)}")
    if title:
        ax.set_title(title, fontsize=9, loc="left", y=1.0)
    ax.grid(True, which="major", lw=0.3, alpha=0.6)
    # the legend goes in the upper corner away from the strongest peaks, whose labels
    # need the space above them
    top5 = pk[pk["confidence"] >= threshold].nlargest(5, "amplitude")["frequency_hz"]
    x = (top5.to_numpy(float) - fmin) / max(fmax - fmin, 1e-300)
    loc = "upper left" if np.any(x > 0.6) and not np.any(x < 0.4) else "upper right"
    leg = ax.legend(loc=loc, fontsize=6.5, framealpha=0.9)
    return pk, leg, shown_markers


def _natural_lines(ax, natural, fmin, fmax):
    """Natural frequencies ``[(f_hz, mode)]`` in view as dotted lines, each carrying its
    frequency; modes closer than 1.5 % of the view share one label."""
    inside = sorted((f, m) for f, m in (natural or ()) if fmin <= f <= fmax)
    if not inside:
        return
    groups, gap = [], 0.015 * (fmax - fmin)
    for f, m in inside:
        ax.axvline(f, color="#8250df", lw=0.6, ls=":")
        if groups and f - groups[-1][-1][0] < gap:
            groups[-1].append((f, m))
        else:
            groups.append([(f, m)])
    for g in groups:
        if len(g) == 1:
            text = f"mode {g[0][1]} {g[0][0]:.4g} Hz"
        else:
            text = (f"modes {', '.join(str(m) for _, m in g)}: "
                    f"{', '.join(f'{f:.4g}' for f, _ in g)} Hz")
        ax.text(g[0][0], 0.02, f" {text}", transform=ax.get_xaxis_transform(), rotation=90,
                va="bottom", ha="right", fontsize=6, color="#8250df",
                bbox={"boxstyle": "square,pad=0.05", "fc": "white", "ec": "none", "alpha": 0.7})


def _peak_label(row) -> str:
    if row.category == "matched":
        return f"{row.match}\n{row.frequency_hz:.4g} Hz"
    if row.category == "natural_candidate":
        return f"fn? {row.frequency_hz:.4g} Hz"
    return f"? {row.frequency_hz:.4g} Hz"


def _label_peaks(ax, pk, threshold, leg, markers, n_labels):
    # a line's load-modulation skirt and the load's slow variation are marked, not labelled:
    # the labels go to the lines
    strong = pk[(pk["confidence"] >= threshold) & ~is_skirt(pk["match"])]
    strong = strong.sort_values("amplitude", ascending=False)
    items = [(r.frequency_hz, r.amplitude * 1.25, _peak_label(r), _COLORS[r.category])
             for r in strong.head(3 * n_labels).itertuples(index=False)]
    renderer = ax.figure.canvas.get_renderer()
    avoid = [] if leg is None else [leg.get_window_extent(renderer).expanded(1.02, 1.05)]
    place_labels(ax, items, fontsize=6.5, tiers=5, step_pt=19, avoid=avoid, markers=markers)


#: half width of the mesh-region zoom around its centre line, fraction of its frequency
#: (shows the shaft sidebands of a mesh line: the slowest carrier shaft of srikanth2016 at
#: 18 rpm modulates its 1x mesh at 0.3 Hz, 1 % of 29 Hz)
MESH_ZOOM_REL = 0.06


def _mesh_centre(cs, table, threshold, nyq):
    """The strongest confident mesh line of the channel, else the lowest 1x mesh line."""
    pk = cs.peaks[(cs.peaks["confidence"] >= threshold) & (cs.peaks["category"] == "matched")]
    mesh = pk[pk["kind"].astype(str) == "mesh"] if "kind" in pk.columns else pk[:0]
    if len(mesh):
        return float(mesh.loc[mesh["amplitude"].astype(float).idxmax(), "frequency_hz"])
    t = table[(table["kind"] == "mesh") & table["name"].str.endswith(".mesh.1x")
              & (table["frequency_hz"] > 0) & (table["frequency_hz"] < nyq)]
    return float(t["frequency_hz"].min()) if len(t) else None


def spectrum_figure(cs, table, threshold, natural=None):
    """Full-band spectrum with a zoom of the mesh region beside it, and a low-frequency zoom
    below; confident peaks marked and labelled, natural frequencies (``[(f_hz, mode)]``)
    drawn as dotted lines carrying their frequency."""
    s = cs.spectrum
    nyq = float(s.frequency_hz[-1])
    fig = _figure(11.0, 6.4)
    # left margin: room for "1e+06" tick labels and the y label
    ax1 = fig.add_axes([0.085, 0.57, 0.585, 0.37])
    ax3 = fig.add_axes([0.705, 0.57, 0.28, 0.37])
    ax2 = fig.add_axes([0.085, 0.08, 0.9, 0.37])
    mesh = table[(table["kind"] == "mesh") & (table["frequency_hz"] < nyq)]["frequency_hz"]
    strong = cs.peaks[cs.peaks["confidence"] >= threshold]["frequency_hz"]
    top = max([float(mesh.max()) if len(mesh) else 0.0,
               float(strong.max()) if len(strong) else 0.0])
    fmax = min(nyq, 1.1 * top) if top > 0 else nyq
    shafts = table[table["kind"].isin(["shaft", "rotor"]) & table["name"].str.endswith(("1x", "1p"))]
    flow = min(fmax, max(4.0 * float(shafts["frequency_hz"].max()) if len(shafts) else fmax / 10,
                         20 * s.resolution_hz))
    pk1, leg1, mk1 = _spectrum_panel(ax1, cs, threshold, fmax, natural=natural,
                                     title=f"{cs.channel}: 0 to {fmax:.4g} Hz")
    _label_peaks(ax1, pk1, threshold, leg1, mk1, 10)
    fc = _mesh_centre(cs, table, threshold, nyq)
    if fc is not None:
        half = max(MESH_ZOOM_REL * fc, 15 * s.resolution_hz)
        lo, hi = max(0.0, fc - half), min(nyq, fc + half)
        pk3, leg3, mk3 = _spectrum_panel(ax3, cs, threshold, hi, fmin=lo, natural=natural,
                                         title=f"mesh region {lo:.4g}-{hi:.4g} Hz")
        leg3.remove()
        ax3.set_ylabel("")
        _label_peaks(ax3, pk3, threshold, None, mk3, 4)
    else:
        ax3.set_axis_off()
    pk2, leg2, mk2 = _spectrum_panel(ax2, cs, threshold, flow, natural=natural,
                                     title=f"{cs.channel}: low-frequency zoom (shaft and rotor "
                                           f"lines), 0 to {flow:.3g} Hz")
    _label_peaks(ax2, pk2, threshold, leg2, mk2, 10)
    return fig


def wavelet_map_figure(ws):
    """Band energy over time (map) and the energy fraction per band (bars)."""
    from matplotlib.colors import Normalize

    fig = _figure(10, 5.2)
    ax = fig.add_axes([0.08, 0.1, 0.6, 0.8])
    axb = fig.add_axes([0.80, 0.1, 0.18, 0.8], sharey=ax)
    cax = fig.add_axes([0.695, 0.1, 0.015, 0.8])
    nb = ws.bands[["nominal_low_hz", "nominal_high_hz"]].to_numpy()
    edges_f = np.append(nb[:, 0], nb[-1, 1])
    t = ws.map_time_s
    dt = np.diff(t).mean() if len(t) > 1 else 1.0
    edges_t = np.append(t - dt / 2, t[-1] + dt / 2)
    db = 10 * np.log10(np.maximum(ws.energy_map, 1e-300))
    vmax = float(np.max(db))
    mesh = ax.pcolormesh(edges_t, edges_f, db, shading="flat", cmap="viridis",
                         norm=Normalize(vmin=vmax - 60, vmax=vmax))
    cb = fig.colorbar(mesh, cax=cax)
    u = f"({ws.unit})^2" if ws.unit else "unit^2"
    cb.set_label(f"band mean square [dB re 1 {u}]", fontsize=8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("frequency (nominal node band) [Hz]")
    ax.set_title(f"{ws.channel}: wavelet-packet band energy, {ws.wavelet} level {ws.level}, "
                 f"{ws.band_width_hz:.4g} Hz bands", fontsize=9, loc="left", y=1.0)
    frac = ws.bands["energy_fraction"].to_numpy()
    colors = ["#cf222e" if b in ws.selected else "#54aeff" for b in range(len(frac))]
    axb.barh(nb[:, 0], 100 * frac, height=nb[:, 1] - nb[:, 0], align="edge", color=colors,
             edgecolor="k", lw=0.2)
    axb.set_xscale("log")
    axb.set_xlim(max(1e-4, 100 * float(frac[frac > 0].min()) if np.any(frac > 0) else 1e-4) / 2, 200)
    axb.set_xlabel("energy share [%]")
    axb.tick_params(labelleft=False)
    axb.set_title("red: band spectra shown", fontsize=8)
    ax.set_ylim(edges_f[0], edges_f[-1])
    return fig


def wavelet_bands_figure(ws):
    """Node (band) spectra of the selected bands, peaks labelled."""
    n = len(ws.selected)
    cols = 2 if n > 1 else 1
    rows = int(np.ceil(n / cols))
    fig = _figure(10, 2.9 * rows + 0.4)
    ns = ws.node_spectra
    h = 0.97 / rows
    for k, b in enumerate(ws.selected):
        r, c = divmod(k, cols)
        ax = fig.add_axes([0.08 + c * 0.48, 1 - (r + 1) * h + 0.09, 0.4 if cols == 2 else 0.88,
                           h - 0.16])
        lo, hi = ws.bands.loc[b, "nominal_low_hz"], ws.bands.loc[b, "nominal_high_hz"]
        width = hi - lo
        f0, f1 = max(0.0, lo - 0.25 * width), min(ns.fs_hz / 2, hi + 0.25 * width)
        f, a = ns.frequency_hz, ns.amplitude
        m = (f >= f0) & (f <= f1)
        ax.plot(f[m], a[m], lw=0.6, color="0.3")
        ax.axvspan(lo, hi, color="#54aeff", alpha=0.12, lw=0, label="nominal band")
        ax.set_yscale("log")
        _no_minor(ax)
        pos = a[m][a[m] > 0]
        if pos.size:
            ax.set_ylim(float(np.median(pos)) / 5, float(pos.max()) * 40)
        ax.set_xlim(f0, f1)
        ax.set_xlabel("frequency [Hz]", fontsize=8)
        ax.set_ylabel(f"amplitude{_unit(ws.unit)}", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_title(f"node {b} ({ws.bands.loc[b, 'path']}): {lo:.4g}-{hi:.4g} Hz, "
                     f"{100 * ws.bands.loc[b, 'energy_fraction']:.3g} % of energy",
                     fontsize=8, loc="left", y=1.0)
        bp = ws.band_peaks[ws.band_peaks["node"] == b].sort_values("amplitude", ascending=False)
        items = []
        for p in bp.itertuples(index=False):
            name = p.match if isinstance(p.match, str) else "?"
            items.append((p.frequency_hz, p.amplitude, f"{name} {p.frequency_hz:.4g} Hz",
                          "#1a7f37" if name != "?" else "#cf222e"))
        leg = ax.legend(loc="upper right", fontsize=6.5)
        renderer = fig.canvas.get_renderer()
        place_labels(ax, items, fontsize=6.5, tiers=4, step_pt=9,
                     avoid=[leg.get_window_extent(renderer)])
    return fig


def envelope_figure(env):
    """The bearing path of one channel (:meth:`cmtools.analysis.BearingEnvelope.plot`): its
    envelope spectrum with the band, every bearing's nominal defect lines (dashed) and the
    lines found (labelled). One small figure per channel."""
    fig = _figure(10.0, 2.8)
    ax = fig.add_axes([0.07, 0.17, 0.62, 0.72])
    env.plot(ax)
    return fig


def envelope_caption(env) -> str:
    """The figure's caption: the result's one-line summary (band, families found, slip)."""
    return (f"Envelope spectrum of {env.channel}: {env.summary()}; dashed: the nominal defect "
            "lines of every bearing, triangles: the lines found.")


def campbell_figure(cs):
    """The Campbell diagram: the screening result's own plot when it has one (drawn with
    the margins that plot expects), else a plain drawing of lines, modes and crossings."""
    fig = _figure(12, 9)
    ax = fig.add_axes([0.19, 0.24, 0.61, 0.69])
    plot = getattr(cs.result, "plot", None)
    if plot is not None:
        try:
            plot(ax=ax)
            return fig
        except Exception:  # noqa: BLE001 - fall back to the report's own drawing
            fig = _figure(12, 9)
            ax = fig.add_axes([0.19, 0.24, 0.61, 0.69])
    _own_campbell(ax, cs)
    return fig


def _own_campbell(ax, cs):
    op = cs.operating_range_rpm
    smax = 1.2 * max(op[1], cs.speed_range_rpm[1])
    n = np.linspace(0, smax, 50)
    cr = cs.crossings
    ex = cr.drop_duplicates("excitation") if len(cr) else cr
    for row in ex.itertuples(index=False):
        ax.plot(n, row.slope_hz_per_rpm * n, lw=0.6, color="0.5")
    for fn in cs.natural_frequencies_hz:
        ax.axhline(fn, lw=0.5, ls="--", color="C0")
    ax.axvspan(op[0], op[1], color="#54aeff", alpha=0.15, label="operating range")
    if len(cr):
        ax.plot(cr["crossing_speed_rpm"], cr["natural_frequency_hz"], "o", ms=4, color="#cf222e",
                label="crossings")
    ax.set_xlabel("reference-shaft speed [rpm]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_yscale("log")
    ax.legend(loc="upper left", fontsize=7)


def _quantise(path) -> None:
    """Rewrite a PNG with a 256-colour palette (line drawings lose nothing visible; about
    3x smaller, so the self-contained page stays small)."""
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - Pillow comes with matplotlib
        return
    with Image.open(path) as im:
        q = im.convert("RGB").quantize(colors=256, method=Image.Quantize.FASTOCTREE, dither=0)
    q.save(path, compress_level=6)


def _draw(spec) -> None:
    draw, path, tight = spec[:3]
    fig = draw()
    extra = {"bbox_inches": "tight", "pad_inches": 0.12} if tight else {}
    fig.savefig(path, dpi=DPI, metadata={"Software": None}, **extra)
    _quantise(path)


#: relative drawing cost of a figure kind (the costliest are started first, so that the
#: workers finish together): the Campbell diagram (bbox-tight, drawn twice) and the spectra
_COST = {"campbell": 3, "spectra": 2, "internal_torque": 2}


def render_figures(report, folder, progress=None, jobs: int | str = 1, meanwhile=None):
    """Draw every figure of ``report`` into ``folder`` (PNG); return the figure list.

    ``progress(line)`` is called for each channel's figure (before it is drawn, or as it
    is finished when drawn by workers). ``jobs``: processes drawing them (``"auto"``: see
    :func:`cmtools._workers.worker_count`); the same bytes either way (tested).
    ``meanwhile(listed)``: work of this process while the workers draw, given the figure
    list; then ``(listed, meanwhile(listed))`` is returned.
    """
    from pathlib import Path

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out: list[dict] = []
    specs: list[tuple] = []          # (draw, path, tight, progress line or None)
    taken: set[str] = set()

    def save(draw, name, title, section, caption, tight=False, line=None):
        if name.casefold() in taken or len(name.encode("utf-8")) > 120:
            import hashlib      # names that differ only in punctuation or case, or too long

            while len(name.encode("utf-8")) > 110:
                name = name[:-1]
            name = f"{name}-{hashlib.sha256(title.encode('utf-8')).hexdigest()[:8]}"
        taken.add(name.casefold())
        specs.append((draw, folder / f"{name}.png", tight, line))
        out.append({"id": name, "file": f"figures/{name}.png", "title": title,
                    "section": section, "caption": caption})

    thr = report.confidence_threshold
    natural = None
    if report.campbell is not None:
        res = report.campbell.result
        orders = getattr(getattr(res, "modes", None), "orders", None)
        f_n = report.campbell.natural_frequencies_hz
        orders = list(orders) if orders is not None and len(orders) == len(f_n) else \
            list(range(1, len(f_n) + 1))
        natural = list(zip(f_n, orders))
    for k, cs in enumerate(report.spectra):
        sec = "internal_torque" if cs.internal else "spectra"
        save(lambda cs=cs: spectrum_figure(cs, report.kinematics, thr, natural),
             f"spectrum_{slug(cs.channel)}",
             f"Spectrum of {cs.channel}", sec,
             f"Amplitude spectrum of {cs.channel}, full band (left), mesh region (right), "
             f"low frequencies (below); peaks of confidence >= {thr:g} marked (green: explained "
             "by a kinematic family or a load skirt; orange: natural-frequency candidate; red: "
             "unexplained); dotted: the natural frequencies of the resonance screening.",
             line=f"figure {k + 1}/{len(report.spectra)}: {cs.channel}")
    for env in report.envelopes:
        save(lambda env=env: envelope_figure(env), f"envelope_{slug(env.channel)}",
             f"Envelope spectrum of {env.channel}", "envelope", envelope_caption(env))
    ws = report.wavelet
    if ws is not None:
        save(lambda: wavelet_map_figure(ws), "wavelet_energy_map",
             "Wavelet-packet band-energy map",
             "wavelet_packets", f"Band mean square over time and energy share per band of "
             f"{ws.channel} ({ws.wavelet}, level {ws.level}).")
        save(lambda: wavelet_bands_figure(ws), "wavelet_band_spectra", "Band spectra used",
             "wavelet_packets", "Node spectra of the most energetic bands, with their peaks.")
    if report.campbell is not None:
        save(lambda: campbell_figure(report.campbell), "campbell", "Campbell diagram",
             "campbell",
             f"Excitation lines against natural frequencies of {report.campbell.drivetrain}.",
             tight=True)
    from cmtools._workers import fork_map

    def line(i, suffix=""):
        if progress is not None and specs[i][3]:
            progress(specs[i][3] + suffix)

    cost = [_COST.get(o["section"], 1) for o in out]
    order = sorted(range(len(specs)), key=lambda i: -cost[i])
    done = fork_map(lambda i: _draw(specs[i]), len(specs), jobs, before=line,
                    on_done=lambda i: line(i, " (drawn)"), order=order,
                    meanwhile=None if meanwhile is None else (lambda: meanwhile(out)))
    return out if meanwhile is None else (out, done[1])
