"""Bad input gives one-line InputErrors; frequency files (CSV/JSON) are read as documented."""

from __future__ import annotations

import json

import pytest

from cmtools.cli import main
from cmtools.errors import InputError
from cmtools.screening import campbell, read_natural_frequencies


def _one_line(exc_info, *words):
    msg = str(exc_info.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, msg


@pytest.mark.parametrize("rng, word", [((1000, 1000), "empty"), ((2000, 1000), "reversed"),
                                       ("2000:1000", "reversed"), ("abc", "LOW:HIGH"),
                                       ((-5, 100), "non-negative"), ((1, float("inf")), "finite")])
def test_bad_speed_range(rng, word):
    with pytest.raises(InputError) as e:
        campbell("zhang2017-2mw", [1.64], speed_range_rpm=rng)
    _one_line(e, "speed_range_rpm", word)


@pytest.mark.parametrize("freqs, word", [([], "at least one"), ([1.64, -2.0], "[1]"),
                                         ([0.0], "positive"), (["x"], "'x'"),
                                         ([float("nan")], "positive")])
def test_bad_frequency_list(freqs, word):
    with pytest.raises(InputError) as e:
        campbell("zhang2017-2mw", freqs)
    _one_line(e, "natural_frequencies", word)


@pytest.mark.parametrize("kw, field", [(dict(margin=1.5), "margin"), (dict(margin="iso"), "margin"),
                                       (dict(strain_threshold=2), "strain_threshold"),
                                       (dict(kinetic_threshold=-0.1), "kinetic_threshold"),
                                       (dict(kinds=()), "kinds"), (dict(include=["nope*"]),
                                                                   "excitations")])
def test_bad_parameters(kw, field):
    with pytest.raises(InputError) as e:
        campbell("zhang2017-2mw", [1.64], **kw)
    _one_line(e, field)


def test_read_csv_and_json(tmp_path):
    p = tmp_path / "f.csv"
    p.write_text("order,label,frequency_hz\n3,torsion,184.18\n4,,224.36\n")
    df = read_natural_frequencies(p)
    assert df.frequency_hz.tolist() == [184.18, 224.36] and df.order.tolist() == [3, 4]
    res = campbell("zhang2017-2mw", df)
    assert {c.mode for c in res.crossings} == {3, 4}
    j = tmp_path / "f.json"
    j.write_text(json.dumps([1.64, 2.08]))
    assert read_natural_frequencies(j).frequency_hz.tolist() == [1.64, 2.08]


@pytest.mark.parametrize("name, text, words", [
    ("a.csv", "frequency_hz\n1.64\nabc\n", [":3.frequency_hz", "'abc'"]),
    ("b.csv", "frequency_hz\n-1.64\n", ["positive", "'-1.64'"]),
    ("c.csv", "freq\n1.64\n", ["frequency_hz", "column"]),
    ("d.json", '[1.64, "x"]', ["[1]", "'x'"]),
    ("e.json", "[1.64, -3]", ["[1]", "-3"]),
    ("f.json", "[1.64,", ["valid JSON"]),
    ("g.json", "[]", ["at least one"]),
])
def test_bad_frequency_files(tmp_path, name, text, words):
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(InputError) as e:
        read_natural_frequencies(p)
    _one_line(e, *words)


def test_cli_bad_input_is_one_line_exit_2(tmp_path, capsys):
    p = tmp_path / "f.csv"
    p.write_text("frequency_hz\nabc\n")
    assert main(["campbell", "-d", "zhang2017-2mw", "--natural-frequencies", str(p),
                 "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "must be a positive number" in err
    good = tmp_path / "g.json"
    good.write_text("[1.64]")
    assert main(["campbell", "-d", "zhang2017-2mw", "--natural-frequencies", str(good),
                 "--speed-range", "1900:1000", "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--speed-range" in err and "reversed" in err
    assert not (tmp_path / "out").exists()


def test_include_exclude_by_name_or_alias():
    import pandas as pd

    res = campbell("zhang2017-2mw", [184.18], include=["mesh2_*"])
    assert {e.name for e in res.excitations} == {"stage2.mesh.1x", "stage2.mesh.2x",
                                                  "stage2.mesh.3x"}
    res = campbell("zhang2017-2mw", [184.18], exclude=["stage*"])
    assert all(e.kind in ("rotor", "shaft") for e in res.excitations)
    with pytest.raises(InputError) as e:
        campbell("zhang2017-2mw", pd.DataFrame({"frequency_hz": [1.0], "order": ["a"]}))
    _one_line(e, "natural_frequencies.order")


def test_one_reader_for_every_format(tmp_path):
    """The one natural-frequency reader (campbell, report, batch): text lines, nested
    reference-style JSON, plain lists, and `cmtools oma` rows without their harmonics."""
    txt = tmp_path / "nat.txt"
    txt.write_text("# Hz\n1.64\n2.08, mode 2\n\n20.1\n")
    assert read_natural_frequencies(txt).frequency_hz.tolist() == [1.64, 2.08, 20.1]
    ref = tmp_path / "ref.json"
    ref.write_text(json.dumps({"table_7": {"frequencies_hz": [1.64, 3.1], "source": "seed 002"}}))
    assert read_natural_frequencies(ref).frequency_hz.tolist() == [1.64, 3.1]
    oma = tmp_path / "modes.json"
    oma.write_text(json.dumps([
        {"frequency_hz": 55.3, "label": "mode", "model_mode": 3},
        {"frequency_hz": 83.84, "label": "harmonic", "model_mode": None},
        {"frequency_hz": 187.1, "label": "mode", "model_mode": None}]))
    df = read_natural_frequencies(oma)
    assert df.frequency_hz.tolist() == [55.3, 187.1] and df.order.tolist() == [1, 2]
    bad = tmp_path / "bad.txt"
    bad.write_text("1.5\nnot a number\n")
    with pytest.raises(InputError, match=r"bad.txt:2: must be a positive number in Hz"):
        read_natural_frequencies(bad)
