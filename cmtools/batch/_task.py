"""One batch task (private): report one record into its folder, or say why not.

Runs in a worker process (or a Dask worker); takes and returns plain picklable dicts and
never raises: any failure becomes a row with ``status="error"`` and a one-line message.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import traceback
from pathlib import Path

from cmtools import __version__

__all__ = ["report_one", "settings_hash", "is_complete", "MANIFEST", "ROW_FIELDS"]

MANIFEST = "manifest.json"
#: the fields of a summary row, in order (``matched_lines`` and lists only in JSON)
ROW_FIELDS = ("record", "file", "input_sha256", "start_time", "status", "error", "skipped",
              "report_dir", "speed_rpm", "duration_s", "fs_hz", "n_channels", "n_peaks",
              "n_matched", "n_unexplained", "n_natural_candidates", "n_risk_flags",
              "crossings_to_check", "gt_lines", "gt_found", "elapsed_s")


def settings_hash(settings: dict) -> str:
    """SHA-256 of the report settings (canonical JSON) plus the cmtools version."""
    text = json.dumps({"settings": settings, "cmtools": __version__}, sort_keys=True,
                      default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def is_complete(folder: Path, input_sha256: str, settings_sha256: str):
    """The manifest of a complete report for the same input and settings, else None
    (a set the manifest marks incomplete, or whose files differ from it, is not complete)."""
    from cmtools.outputs import read_manifest, verify_output_set

    man = read_manifest(folder)
    if man is None or man.get("input_sha256") != input_sha256 \
            or man.get("settings_sha256") != settings_sha256 or "row" not in man:
        return None
    ok, _ = verify_output_set(folder)
    return man if ok else None


def _json_safe(v):
    import math

    import numpy as np

    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    return v


def _error_line(exc: BaseException) -> str:
    msg = str(exc).strip().splitlines()
    text = msg[0] if msg else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _base_row(task: dict) -> dict:
    row = {k: None for k in ROW_FIELDS}
    row.update(record=task["name"], file=task["path"], status="error", skipped=False,
               report_dir=task["name"], matched_lines=[], risk_flags=[])
    return row


def report_one(task: dict) -> dict:
    """Report one record (see :func:`cmtools.batch.run_batch`); return its summary row."""
    t0 = time.perf_counter()
    row = _base_row(task)
    try:
        path = Path(task["path"])
        folder = Path(task["out_dir"]) / task["name"]
        from cmtools.outputs import sha256_file

        digest = sha256_file(path)
        row["input_sha256"] = digest
        if task.get("skip_complete", True):
            man = is_complete(folder, digest, task["settings_sha256"])
            if man is not None:
                row.update(man["row"])
                row.update(skipped=True, elapsed_s=time.perf_counter() - t0)
                return row
        from cmtools.report import build_report, write_report

        rep = build_report(path, task["drivetrain"], speed_rpm=task.get("speed_rpm"),
                           channels=task.get("channels"), campbell=task.get("campbell", "auto"),
                           natural_frequencies_hz=task.get("natural_frequencies_hz"),
                           source_sha256=digest, read_options=task.get("read_options"),
                           **task.get("settings", {}))
        s = rep.summary()
        gt = s.get("ground_truth") or {}
        row.update(
            status="ok", error=None, start_time=rep.record["start_time"],
            speed_rpm=rep.speed_rpm, duration_s=rep.record["duration_s"],
            fs_hz=rep.record["fs_hz"], n_channels=rep.record["n_channels"],
            n_peaks=s["n_peaks"], n_matched=s["n_matched"], n_unexplained=s["n_unexplained"],
            n_natural_candidates=s["n_natural_candidates"], n_risk_flags=len(s["risk_flags"]),
            crossings_to_check=s["crossings_to_check"],
            gt_lines=gt.get("lines_below_nyquist"), gt_found=gt.get("found"),
            matched_lines=s["matched_lines"], risk_flags=s["risk_flags"])
        try:                             # condition indicators: their failure is a note
            from cmtools.batch._indicators import indicator_fields

            row.update(indicator_fields(path, task))
        except Exception as exc:  # noqa: BLE001
            row.update(indicators={}, indicator_notes=[f"indicators failed: {_error_line(exc)}"])
        stored = {k: v for k, v in row.items() if k not in ("elapsed_s", "skipped")}
        # one manifest, written last by write_report: files + this input and its row
        write_report(rep, folder, figures=task.get("figures", True), manifest_extra={
            "input": str(path), "input_sha256": digest,
            "settings_sha256": task["settings_sha256"], "row": _json_safe(stored)})
    except Exception as exc:  # noqa: BLE001 - one bad record must not stop the batch
        row.update(status="error", error=_error_line(exc))
        if os.environ.get("CMTOOLS_BATCH_TRACEBACK"):
            row["traceback"] = traceback.format_exc()
    row["elapsed_s"] = time.perf_counter() - t0
    return row
