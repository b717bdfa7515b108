"""``write_report``: the report folder (HTML, Markdown, JSON, figures), written atomically."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path

from cmtools.errors import InputError

__all__ = ["write_report", "load_schema", "validate_report_json", "REPORT_FILES"]

#: the files of a complete report folder
REPORT_FILES = ("report.html", "report.md", "report.json")


def load_schema() -> dict:
    """The JSON Schema (draft 2020-12) of ``report.json``, shipped in ``cmtools/schemas``."""
    from importlib import resources

    text = resources.files("cmtools").joinpath("schemas/report.schema.json").read_text("utf-8")
    return json.loads(text)


def validate_report_json(data: dict) -> None:
    """Validate ``report.json`` data against the schema; raise InputError on the first error.

    Needs ``jsonschema`` (in the ``test`` extra); without it nothing is checked.
    """
    try:
        import jsonschema
    except ImportError:  # pragma: no cover - jsonschema is a test dependency
        return
    schema = load_schema()
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(data), key=lambda e: list(e.absolute_path))
    if errors:
        e = errors[0]
        where = "/".join(str(p) for p in e.absolute_path) or "(root)"
        raise InputError(f"report.json {where}: must match the report schema, {e.message}")


def _render_into(report, folder: Path, embed_figures: bool = True, progress=None) -> list[dict]:
    from cmtools.report._figures import render_figures
    from cmtools.report._render import render_html, render_markdown
    from cmtools.report._tables import write_tables

    figures = render_figures(report, folder / "figures", progress)
    tables = write_tables(report, folder)
    data = report.to_dict()
    data["figures"] = figures
    data["tables"] = tables
    validate_report_json(data)
    (folder / "report.md").write_text(render_markdown(report, figures, tables), encoding="utf-8")
    (folder / "report.html").write_text(render_html(report, figures, folder, tables,
                                                    embed_figures), encoding="utf-8")
    (folder / "report.json").write_text(json.dumps(data, indent=1, allow_nan=False) + "\n",
                                        encoding="utf-8")
    return figures


def write_report(report, out_dir, *, embed_figures: bool = True, progress=None) -> Path:
    """Write ``report.html`` (self-contained), ``report.md``, ``report.json``,
    ``figures/*.png`` and ``tables/*.csv`` (the long tables) into ``out_dir``.

    Everything is first written into a temporary folder beside (or inside) ``out_dir``.
    A new or empty ``out_dir`` is then created by one rename, so a crash leaves either
    no report or a whole one. In a folder that already holds other files (e.g. the record
    itself) the report's own entries are replaced one by one, each by a rename (the
    figures folder first, ``report.json`` last), so every file present is whole; other
    files are left alone.

    Parameters
    ----------
    report : Report
        From :func:`cmtools.report.build_report`.
    out_dir : path-like
        Target folder (created when missing).
    embed_figures : bool
        True: the figures are embedded in report.html (one self-contained file); False:
        linked from ``figures/`` (a lighter page for large reports).
    progress : callable, optional
        Called with one line per figure drawn.

    Returns
    -------
    pathlib.Path
        ``out_dir``.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"out_dir: must be a folder, got the file {str(out)!r}")
    out.parent.mkdir(parents=True, exist_ok=True)
    fresh = not out.exists() or not any(out.iterdir())
    base = out.parent if fresh else out
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.report-", dir=base))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)
    try:
        _render_into(report, tmp, embed_figures, progress)
        if fresh:
            with contextlib.suppress(FileNotFoundError):
                out.rmdir()
            os.replace(tmp, out)
            return out
        olds = []
        for sub in ("figures", "tables"):
            if (out / sub).exists():
                olds.append(out / f".{sub}-old-{tmp.name}")
                os.replace(out / sub, olds[-1])
            os.replace(tmp / sub, out / sub)
        for name in ("report.md", "report.html", "report.json"):
            os.replace(tmp / name, out / name)
        for old in olds:
            shutil.rmtree(old, ignore_errors=True)
        return out
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
