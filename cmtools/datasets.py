"""Shipped datasets: small records simulated with cmtools, each with the command that makes it.

The catalogue is ``datasets/catalogue.toml`` in the source tree (set ``CMTOOLS_DATASETS`` to
use another folder). Every command that takes a record file also takes a dataset's name;
:func:`resolve_record_path` does the lookup. No third-party measured data is shipped.
"""

from __future__ import annotations

import os
import shlex
import tomllib
from dataclasses import dataclass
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
        The exact command that regenerates the file (run from the repository root).
    """

    name: str
    file: str
    drivetrain: str
    description: str
    command: str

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


def regenerate(name: str, out_dir: str | os.PathLike | None = None) -> Path:
    """Run a dataset's command again, writing into ``out_dir`` (default: the datasets folder).

    Returns the path written. The command is the catalogue's, with its output file moved to
    ``out_dir``; the result is bit for bit the same on the same machine and within 1e-9
    relative elsewhere.
    """
    from cmtools.cli import main

    d = dataset(name)
    argv = shlex.split(d.command)
    if argv[0] != "cmtools":
        raise InputError(f"dataset {name}: command must start with 'cmtools', got {argv[0]!r}")
    argv = argv[1:]
    out = Path(out_dir) if out_dir is not None else datasets_dir()
    target = out / d.file
    i = argv.index("-o")
    argv[i + 1] = str(target)
    status = main(argv)
    if status != 0:
        raise InputError(f"dataset {name}: command exited with status {status}")
    return target
