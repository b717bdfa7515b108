"""Automated frequency reports: one record in, HTML + Markdown + JSON + figures out.

>>> from cmtools.report import build_report, write_report          # doctest: +SKIP
>>> rep = build_report("record.h5", "srikanth2016", speed_rpm=18)  # doctest: +SKIP
>>> write_report(rep, "out/")                                      # doctest: +SKIP

:func:`build_report` analyses (spectra, peaks matched to the kinematic table, wavelet-packet
band energies, ground-truth comparison, Campbell screening) into a :class:`Report` holding
every number; :func:`write_report` draws the figures and writes ``report.html``
(self-contained), ``report.md``, ``report.json`` (schema ``cmtools/schemas/report.schema.json``,
documented in ``SCHEMA.md`` beside this file) and ``figures/*.png``.
"""

from cmtools.report._build import ANALYSED_QUANTITIES, DEFAULTS, build_report
from cmtools.report._identify import confidence_from_snr
from cmtools.report._model import (SCHEMA_VERSION, CampbellSection, ChannelSpectrum, Report,
                                   WaveletSection)
from cmtools.report._write import REPORT_FILES, load_schema, validate_report_json, write_report

__all__ = ["build_report", "write_report", "Report", "ChannelSpectrum", "WaveletSection",
           "CampbellSection", "load_schema", "validate_report_json", "confidence_from_snr",
           "SCHEMA_VERSION", "REPORT_FILES", "DEFAULTS", "ANALYSED_QUANTITIES"]
