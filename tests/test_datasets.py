"""Shipped datasets: catalogue, name lookup, and regeneration from the catalogue's settings."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from cmtools.cli import main
from cmtools.datasets import dataset, list_datasets, regenerate
from cmtools.errors import InputError
from cmtools.records import Record, read_record


def test_catalogue_lists_existing_files_made_by_cmtools():
    sets = list_datasets()
    assert len(sets) >= 3
    for d in sets:
        assert d.path.is_file(), d.name
        assert d.command.startswith("cmtools simulate ") and f"-o datasets/{d.file}" in d.command
        rec = Record.load(d.path)
        assert rec.metadata["source"] == "simulated"
        assert rec.metadata["drivetrain"] == d.drivetrain
        assert rec.ground_truth is not None and len(rec.ground_truth)


def test_a_dataset_name_stands_in_for_a_path(capsys):
    rec = read_record("srikanth2016-table1")
    assert rec.fs_hz == 1000 and rec.duration_s == pytest.approx(10.0)
    assert main(["datasets", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows] == [d.name for d in list_datasets()]
    with pytest.raises(InputError, match=r"^dataset: unknown dataset 'nope'; datasets are srikanth2016"):
        dataset("nope")


def test_regeneration_reproduces_the_shipped_file(tmp_path):
    """Exact where exactly reproducible, else within tolerances from the conditioning.

    - Same machine, twice: the same bytes (the simulator is deterministic).
    - Input-derived ground truth (names, kinds, kinematic and intermodulation frequencies:
      sums and products of tooth counts and the speed): exact to rounding, rtol 1e-12.
    - Load lobes (kind ``gust``) are peaks of the simulated torque's spectrum: a channel
      known to 1e-7 moves an interpolated peak by at most 1e-7 of a bin, 1e-7 / T
      (2.6e-12 Hz measured with OPENBLAS_CORETYPE=Haswell).
    - Natural frequencies come from an eigen-solution whose BLAS kernels differ between
      CPUs: a relative error of about 1e3 eps (f_max / f_i)^2 (the stiffness matrix's
      condition number scales as (f_max / f_i)^2 for mode i).
    - Channels are integrated through M^-1 K with kappa = 1.3e6: a per-CPU kernel change of
      a few eps grows to ~1e-9 of a channel's own maximum (3.5e-9 measured on the rotor
      channel, AMD EPYC without AVX-512); 1e-7 of the largest value of the same quantity
      bounds it with margin and still catches a changed model (1e-3 and more).
    """
    name = "srikanth2016-steady"
    shipped = Record.load(dataset(name).path)
    a = regenerate(name, tmp_path / "a")            # the Python API, from the settings
    # the catalogue's command, through the CLI: the same bytes (deterministic, and the
    # command and the settings say the same thing)
    argv = dataset(name).command.split()[1:]
    argv[argv.index("-o") + 1] = str(tmp_path / "b.h5")
    assert main(argv) == 0
    b = tmp_path / "b.h5"
    assert hashlib.sha256(a.read_bytes()).digest() == hashlib.sha256(b.read_bytes()).digest()
    again = Record.load(a)
    assert again.names == shipped.names
    scale: dict = {}
    for ch in shipped.channels:
        scale[ch.quantity] = max(scale.get(ch.quantity, 0.0), float(np.max(np.abs(ch.data))))
    for ch in shipped.channels:
        tol = 1e-7 * max(scale[ch.quantity], 1e-300)
        assert np.max(np.abs(again[ch.name] - ch.data)) <= tol, ch.name
    pd_a, pd_b = again.ground_truth, shipped.ground_truth
    assert list(pd_a.name) == list(pd_b.name)
    assert list(pd_a.kind) == list(pd_b.kind)
    nat = (pd_b.kind == "natural").to_numpy()
    lobes = (pd_b.kind == "gust").to_numpy()     # peaks of the simulated torque's spectrum
    exact = ~nat & ~lobes
    np.testing.assert_allclose(pd_a.frequency_hz[exact], pd_b.frequency_hz[exact], rtol=1e-12)
    # a peak interpolated from a channel known to 1e-7 moves by <= 1e-7 of a bin (1/T)
    np.testing.assert_allclose(pd_a.frequency_hz[lobes], pd_b.frequency_hz[lobes], rtol=0,
                               atol=1e-7 / shipped.duration_s)
    f_b = pd_b.frequency_hz[nat].to_numpy()
    f_a = pd_a.frequency_hz[nat].to_numpy()
    rtol = 1e3 * np.finfo(float).eps * (f_b.max() / f_b) ** 2
    assert np.all(np.abs(f_a - f_b) <= rtol * f_b)
    prov = again.metadata["provenance"]
    assert {"cmtools", "numpy", "scipy", "numba", "blas", "cpu"} <= set(prov)



def test_regeneration_calls_no_cli_and_checks_its_settings(tmp_path, monkeypatch):
    """regenerate() uses the public simulation API; a broken entry gets one line, no file."""
    import cmtools.datasets as ds

    assert "cmtools.cli" not in open(ds.__file__, encoding="utf-8").read()
    bad = tmp_path / "cat"
    bad.mkdir()
    (bad / "catalogue.toml").write_text(
        '[[dataset]]\nname = "x"\nfile = "x.h5"\ndrivetrain = "srikanth2016"\n'
        'description = "d"\ncommand = "cmtools simulate"\n'
        '[dataset.simulate]\ndrivetrain = "srikanth2016"\nduration_s = 1.0\nfs_hz = 1000.0\n'
        'seed = 1\nwind = "gale"\n', encoding="utf-8")
    monkeypatch.setenv("CMTOOLS_DATASETS", str(bad))
    with pytest.raises(InputError, match=r"^dataset x: simulate.wind must be one of table1, "
                                         r"steady, got 'gale'$"):
        regenerate("x", tmp_path / "out")
    assert not (tmp_path / "out").exists()
