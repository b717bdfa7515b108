"""Shipped datasets: small records simulated with cmtools, each with the settings that make it.

The catalogue is ``datasets/catalogue.toml`` in the source tree (set ``CMTOOLS_DATASETS`` to
use another folder). Each entry holds the simulation settings (its ``[dataset.simulate]``
table: keyword arguments of :func:`cmtools.simulation.simulate`, with ``wind`` one of
``"table1"`` or ``"steady"``) and the equivalent ``cmtools simulate`` command for people;
:func:`regenerate` calls the public simulation API with those settings, never the CLI.
Every command that takes a record file also takes a dataset's name;
:func:`resolve_record_path` does the lookup. No third-party measured data is shipped.
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from cmtools.errors import InputError

__all__ = ["Dataset", "datasets_dir", "list_datasets", "dataset", "resolve_record_path",
           "regenerate"]


@dataclass(frozen=True)
class Dataset:
    """One shipped record.

    Attributes
    ----------
    name : str
    file : str
        File name inside the datasets folder.
    drivetrain : str
        Preset the record was simulated for.
    description : str
    command : str
        The equivalent ``cmtools simulate`` command (run from the repository root).
    simulate : dict
        Settings of :func:`cmtools.simulation.simulate` that make the file: ``drivetrain``,
        ``duration_s``, ``fs_hz``, ``seed`` and ``wind`` (``"table1"`` or ``"steady"``).
    """

    name: str
    file: str
    drivetrain: str
    description: str
    command: str
    simulate: dict = field(default_factory=dict)

    @property
    def path(self) -> Path:
        return datasets_dir() / self.file


def datasets_dir() -> Path:
    """Folder of the shipped datasets (``CMTOOLS_DATASETS`` or ``<repo>/datasets``)."""
    env = os.environ.get("CMTOOLS_DATASETS")
    return Path(env) if env else Path(__file__).resolve().parents[1] / "datasets"


def list_datasets() -> list[Dataset]:
    """The catalogue, in its order (empty when the datasets folder is not there)."""
    cat = datasets_dir() / "catalogue.toml"
    if not cat.is_file():
        return []
    data = tomllib.loads(cat.read_text(encoding="utf-8"))
    return [Dataset(**entry) for entry in data.get("dataset", [])]


def dataset(name: str) -> Dataset:
    """The dataset called ``name``; unknown names get a one-line error listing the datasets."""
    for d in list_datasets():
        if d.name == name:
            return d
    names = ", ".join(d.name for d in list_datasets()) or "none installed"
    raise InputError(f"dataset: unknown dataset {name!r}; datasets are {names}")


def resolve_record_path(name_or_path) -> Path:
    """A record path, or the file of a shipped dataset given by name.

    A string that is not an existing file, has no suffix and names a dataset resolves to
    that dataset's file; anything else is returned as a path unchanged.
    """
    path = Path(os.fspath(name_or_path))
    if path.exists() or path.suffix or os.sep in str(name_or_path):
        return path
    for d in list_datasets():
        if d.name == str(name_or_path):
            return d.path
    return path


_SETTINGS = {"drivetrain": str, "duration_s": (int, float), "fs_hz": (int, float),
             "seed": int, "wind": str}
_WINDS = ("table1", "steady")


def _settings(d: Dataset) -> dict:
    """The entry's simulation settings, checked (one line naming the field on error)."""
    got = dict(d.simulate)
    missing = [k for k in _SETTINGS if k not in got]
    extra = [k for k in got if k not in _SETTINGS]
    if missing or extra:
        raise InputError(f"dataset {d.name}: [dataset.simulate] must have exactly the keys "
                         f"{', '.join(_SETTINGS)}; missing {missing or 'none'}, "
                         f"unknown {extra or 'none'}")
    for key, kind in _SETTINGS.items():
        if not isinstance(got[key], kind) or isinstance(got[key], bool):
            raise InputError(f"dataset {d.name}: simulate.{key} has the wrong type "
                             f"({got[key]!r})")
    if got["wind"] not in _WINDS:
        raise InputError(f"dataset {d.name}: simulate.wind must be one of {', '.join(_WINDS)}, "
                         f"got {got['wind']!r}")
    if got["drivetrain"] != d.drivetrain:
        raise InputError(f"dataset {d.name}: simulate.drivetrain {got['drivetrain']!r} differs "
                         f"from the entry's drivetrain {d.drivetrain!r}")
    return got


def regenerate(name: str, out_dir: str | os.PathLike | None = None) -> Path:
    """Simulate a dataset again from its catalogue settings, writing into ``out_dir``.

    Parameters
    ----------
    name : str
        The dataset's name.
    out_dir : path, optional
        Folder to write the file into (default: the datasets folder).

    Returns
    -------
    Path
        The file written (the entry's file name inside ``out_dir``): bit for bit the same on
        the same machine; elsewhere channels within 1e-7 of the largest value of the same
        quantity (``tests/test_datasets.py`` states the tolerances and why).
    """
    from cmtools.outputs import check_output_file
    from cmtools.simulation import simulate
    from cmtools.wind import WindSpec

    d = dataset(name)
    cfg = _settings(d)
    out = Path(out_dir) if out_dir is not None else datasets_dir()
    target = out / d.file
    check_output_file(target, "out_dir")
    wind = WindSpec.srikanth2016()
    if cfg["wind"] == "steady":
        wind = WindSpec.srikanth2016(turbulence_intensity=0.0, ramp_amplitude_m_s=0.0,
                                     gust_amplitude_m_s=0.0)
    record = simulate(cfg["drivetrain"], float(cfg["duration_s"]), float(cfg["fs_hz"]),
                      cfg["seed"], wind=wind)
    return record.save(target, compression=None)
