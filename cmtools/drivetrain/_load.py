"""Loading drivetrain descriptions from presets and TOML files."""

from __future__ import annotations

import os
import tomllib
from importlib import resources
from pathlib import Path

from cmtools.errors import InputError
from cmtools.drivetrain._parse import parse_drivetrain
from cmtools.drivetrain.model import Drivetrain

__all__ = ["load_drivetrain", "list_presets", "preset_path"]

_PRESET_PACKAGE = "cmtools.drivetrain.presets"


def list_presets() -> list[str]:
    """Names of the presets shipped with cmtools, sorted."""
    folder = resources.files(_PRESET_PACKAGE)
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def preset_path(name: str) -> Path:
    """Path of the TOML file of preset ``name``."""
    if name not in list_presets():
        raise InputError(f"drivetrain: unknown preset {name!r}; presets are "
                         f"{', '.join(list_presets())} (or give a .toml file)")
    return Path(str(resources.files(_PRESET_PACKAGE) / f"{name}.toml"))


def _read_toml(path: Path) -> dict:
    from cmtools.guard import LIMITS, check_nesting, decode_text, text_nesting_depth

    try:
        if path.stat().st_size > LIMITS.text_bytes:
            raise InputError(f"drivetrain: must be a TOML file under {LIMITS.text_bytes} bytes, "
                             f"got {path.stat().st_size} bytes in {path.name}")
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"drivetrain: cannot read {path}: {exc.strerror}") from None
    text = decode_text(data, f"drivetrain {path.name}")
    if text_nesting_depth(text) > LIMITS.nesting:
        raise InputError(f"drivetrain {path.name}: must nest arrays and tables at most "
                         f"{LIMITS.nesting} deep, got {text_nesting_depth(text)}")
    try:
        out = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path.name}: TOML syntax error: {exc}") from None
    except RecursionError:
        raise InputError(f"drivetrain {path.name}: must nest arrays and tables at most "
                         f"{LIMITS.nesting} deep") from None
    check_nesting(out, f"drivetrain {path.name}")
    return out


def load_drivetrain(name_or_path: str | os.PathLike | Drivetrain) -> Drivetrain:
    """Load a drivetrain from a preset name or a TOML file.

    Parameters
    ----------
    name_or_path : str or path-like or Drivetrain
        A preset name (see :func:`list_presets`), or the path of a TOML description
        (format: ``cmtools/drivetrain/FORMAT.md``). A Drivetrain is returned as is.

    Returns
    -------
    Drivetrain

    Raises
    ------
    InputError
        Unknown preset (the message lists the presets), unreadable file, TOML syntax error
        (the message gives the line) or an invalid description (the message names the field).
    """
    if isinstance(name_or_path, Drivetrain):
        return name_or_path
    text = os.fspath(name_or_path)
    path = Path(text)
    is_file_like = path.suffix.lower() == ".toml" or os.sep in text or path.is_file()
    if not is_file_like:
        path = preset_path(text)
    elif not path.is_file():
        raise InputError(f"drivetrain: file {text!r} not found")
    return parse_drivetrain(_read_toml(path), default_name=path.stem)
