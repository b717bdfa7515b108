"""Published natural-frequency sets carried by a description, and their use in screening."""

from __future__ import annotations

import pytest

from cmtools.drivetrain import load_drivetrain, parse_drivetrain
from cmtools.errors import InputError
from cmtools.screening import campbell


def test_zhang2017_sets_equal_the_papers_tables(reference):
    dt = load_drivetrain("zhang2017-2mw")
    t7 = reference("seed002_zhang2017")["table_7_natural_frequencies"]["frequencies"]
    t4 = reference("seed004_zhu2015")["table_4_natural_frequencies"]["frequencies"]
    assert list(dt.natural_frequency_set().frequencies_hz) == t7
    assert list(dt.natural_frequency_set("zhu2015-table4").frequencies_hz) == t4


def test_campbell_defaults_to_the_published_set_and_marks_it_unassessed():
    res = campbell("zhang2017-2mw")
    assert any("zhang2017-table7" in n for n in res.notes)
    crossings = res.to_frame("crossings")
    risks = res.to_frame("risks")
    # seed 002's headline pair: order 1 (1.64 Hz) x Rotor_6p at 1.64 / (6 x f_rotor per rpm)
    row = crossings[(crossings.excitation == "rotor.6p") & (crossings.natural_frequency_hz == 1.64)]
    n_star = 1.64 * 60 * (129883 / 1127) / 6            # = 1890.0 rpm
    assert float(row.crossing_speed_rpm.iloc[0]) == pytest.approx(n_star, rel=1e-12)
    inside = risks[risks.verdict != "clear"]
    assert len(inside) and (inside.verdict == "unassessed").all()   # no shapes: never "safe"


def test_bad_sets():
    with pytest.raises(InputError, match=r"^natural_frequencies\[0\]\.frequencies_hz\[1\]: must be positive"):
        parse_drivetrain({"natural_frequencies": [{"name": "a", "frequencies_hz": [1.0, -2.0]}]})
    with pytest.raises(InputError, match=r"^natural_frequencies: unknown set 'b'; sets are a"):
        parse_drivetrain({"natural_frequencies": [{"name": "a", "frequencies_hz": [1.0]}]}
                         ).natural_frequency_set("b")
