"""The report's long tables, written beside the page as CSV (private).

The page shows the first rows of each and links the file; ``report.json`` keeps them all too.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

__all__ = ["long_tables", "write_tables", "TABLE_DIR"]

#: folder of the CSV tables inside a report folder
TABLE_DIR = "tables"

_KIN_COLS = ["name", "kind", "source", "harmonic", "frequency_hz", "carrier", "modulation",
             "order", "alias"]


def lines_found(report) -> pd.DataFrame:
    """One row per explained line (confident), at its strongest channel."""
    m = report.matched
    rows = []
    for name, g in m.groupby("match", sort=False):
        best = g.loc[g["amplitude"].astype(float).idxmax()]
        rows.append({"line": name, "kind": best["kind"],
                     "line_frequency_hz": best["line_frequency_hz"],
                     "channels": int(g["channel"].nunique()), "strongest_channel": best["channel"],
                     "amplitude": best["amplitude"], "unit": best["unit"],
                     "frequency_hz": best["frequency_hz"],
                     "best_confidence": float(g["confidence"].max())})
    if not rows:
        return pd.DataFrame(columns=["line", "kind", "line_frequency_hz", "channels",
                                     "strongest_channel", "amplitude", "unit", "frequency_hz",
                                     "best_confidence"])
    return pd.DataFrame(rows).sort_values("line_frequency_hz").reset_index(drop=True)


def long_tables(report) -> dict:
    """``{id: (title, DataFrame)}`` of the tables too long for the page."""
    kin = report.kinematics
    nyq = report.record["nyquist_hz"]
    out = {
        "peaks": ("every peak of every analysed channel (all confidences)", report.identified),
        "lines": ("explained lines, one row per line at its strongest channel",
                  lines_found(report)),
        "kinematics": (f"kinematic table at {report.speed_rpm:.6g} rpm, lines below Nyquist "
                       f"({nyq:g} Hz)",
                       kin[(kin["frequency_hz"] > 0) & (kin["frequency_hz"] < nyq)]
                       [[c for c in _KIN_COLS if c in kin.columns]].reset_index(drop=True)),
        "channels": ("every channel of the record", report.channels),
    }
    if report.ground_truth is not None:
        out["ground_truth"] = ("simulator ground truth: each line, found or not",
                               report.ground_truth)
    if report.campbell is not None:
        out["crossings"] = (f"Campbell crossings of {report.campbell.drivetrain}",
                            report.campbell.risks)
    if report.wavelet is not None:
        out["wavelet_bands"] = ("wavelet-packet bands", report.wavelet.bands)
    if report.envelopes:
        out["envelope_lines"] = ("bearing path: every defect line looked for per channel, "
                                 "found or not",
                                 pd.concat([e.to_frame().assign(channel=e.channel)
                                            for e in report.envelopes], ignore_index=True))
    return out


def write_tables(report, folder) -> list[dict]:
    """Write every long table as ``folder/tables/<id>.csv``; return ``[{id, file, title,
    rows}]``."""
    folder = Path(folder) / TABLE_DIR
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for key, (title, frame) in long_tables(report).items():
        path = folder / f"{key}.csv"
        frame.to_csv(path, index=False)
        out.append({"id": key, "file": f"{TABLE_DIR}/{key}.csv", "title": title,
                    "rows": int(len(frame))})
    return out
