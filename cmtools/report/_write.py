"""``write_report``: the report folder (HTML, Markdown, JSON, figures), written atomically."""

from __future__ import annotations

import json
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


def validate_report_json(data: dict, *, required: bool = True) -> bool:
    """Validate ``report.json`` data against the schema; raise InputError on the first error.

    Needs ``jsonschema`` (in the ``test`` extra). Without it, ``required=True`` raises an
    InputError saying so (a check is never skipped silently) and ``required=False`` returns
    False (:func:`write_report` then records ``"schema_validated": false`` in the manifest).
    Returns True when the data were validated.
    """
    try:
        import jsonschema
    except ImportError:
        if required:
            raise InputError("report.json: must be validated with the package 'jsonschema', "
                             "which is not installed (pip install jsonschema)") from None
        return False
    schema = load_schema()
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(data), key=lambda e: list(e.absolute_path))
    if errors:
        e = errors[0]
        where = "/".join(str(p) for p in e.absolute_path) or "(root)"
        raise InputError(f"report.json {where}: must match the report schema, {e.message}")
    return True


def _render_into(report, output_set, embed_figures: bool = True, progress=None,
                 figures: bool = True, jobs=1) -> list[dict]:
    from cmtools.report._figures import render_figures
    from cmtools.report._render import render_html, render_markdown
    from cmtools.report._tables import write_tables

    def pages(listed):
        """Everything but the HTML page (which embeds the figures): done while the
        figures are drawn."""
        tables = write_tables(report, output_set.stage)
        data = report.to_dict()
        data["figures"] = listed
        data["figures_drawn"] = bool(figures)
        data["tables"] = tables
        output_set.extra["schema_validated"] = validate_report_json(data, required=False)
        output_set.path("report.md").write_text(
            render_markdown(report, listed, tables, figures_drawn=figures), encoding="utf-8")
        return tables, data

    if figures:
        listed, (tables, data) = render_figures(report, output_set.path("figures"), progress,
                                                jobs, meanwhile=pages)
    else:
        listed = []
        tables, data = pages(listed)
    output_set.path("report.html").write_text(
        render_html(report, listed, output_set.stage, tables, embed_figures,
                    figures_drawn=figures), encoding="utf-8")
    output_set.path("report.json").write_text(
        json.dumps(data, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    return listed


def write_report(report, out_dir, *, embed_figures: bool = True, figures: bool = True,
                 jobs: int | str = 1, progress=None, manifest_extra: dict | None = None) -> Path:
    """Write ``report.html`` (self-contained), ``report.md``, ``report.json``,
    ``figures/*.png``, ``tables/*.csv`` (the long tables) and, last, ``manifest.json`` into
    ``out_dir``.

    The files are written into a staging folder and put in place as one unit by
    :class:`cmtools.outputs.OutputSet`: a new ``out_dir`` appears by one rename; in an
    existing one the manifest says ``"complete": false`` while the files are being replaced
    and lists every file with its size and SHA-256 once they all are
    (:func:`cmtools.outputs.verify_output_set` checks it). Files of a previous report that
    the new one lacks are removed; files cmtools did not write (e.g. the record itself) are
    left alone.

    Parameters
    ----------
    report : Report
        From :func:`cmtools.report.build_report`.
    out_dir : path-like
        Target folder (created when missing).
    embed_figures : bool
        True: the figures are embedded in report.html (one self-contained file); False:
        linked from ``figures/`` (a lighter page for large reports).
    figures : bool
        False: no figures are drawn (``report.json`` says ``"figures_drawn": false`` and
        the pages say so). Drawing is most of a small record's report time (about 80 % for
        a 2 s one-channel record); a fleet run that reads the summary, the tables and
        report.json can leave them out and draw them later for the records that matter.
    jobs : int or "auto"
        Processes that draw the figures (``"auto"``: one per core, at most 4). They are
        forked from this process, so only where that is safe: with other Python threads
        running (a test runner, a Dask worker) or without ``fork`` one process draws them
        all. The figures are the same bytes either way.
    progress : callable, optional
        Called with one line per figure drawn.
    manifest_extra : dict, optional
        More entries for ``manifest.json`` (a batch stores the input hash and its row).

    Returns
    -------
    pathlib.Path
        ``out_dir``.
    """
    from cmtools import __version__
    from cmtools.outputs import OutputSet

    from cmtools._workers import worker_count

    worker_count(jobs)                          # a bad value is refused before any work
    extra = {"cmtools": __version__, **(manifest_extra or {})}
    with OutputSet(out_dir, option="--output", kind="cmtools-report", extra=extra) as out:
        _render_into(report, out, embed_figures, progress, figures, jobs)
    return Path(out_dir)
