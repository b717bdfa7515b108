"""The natural frequencies screened by :func:`cmtools.screening.campbell`, with or without shapes.

Two inputs are accepted and normalised into a :class:`ModeSet`:

(a) a user list of natural frequencies (numbers, a pandas Series, or a DataFrame with a
    ``frequency_hz`` column and optional ``order``/``label`` columns): no mode shapes, so the
    coupling of a mode to an excitation cannot be judged;
(b) a modal result, e.g. :class:`cmtools.dynamics.ModalResult`. The protocol is small: an
    object (or dict) with

    - ``frequencies_hz`` (or ``frequency_hz``): natural frequencies, Hz (one per mode,
      rigid-body modes allowed);
    - ``kinetic_energy_share``: per mode, the share of the mode's kinetic energy in each
      named component (a DataFrame modes x components, a dict name -> per-mode values, a
      list of per-mode dicts, or an array modes x components with the names in
      ``components``);
    - ``strain_energy_share``: per mode, the share of the mode's strain energy in each named
      spring element such as ``stage2.mesh`` or ``shaft.lss`` (same forms; array names in
      ``springs``);
    - optionally ``labels`` (a readable label per mode) and ``rigid`` (bool per mode).

    Shares are fractions (0-1) or percent (rows summing to 100); both are accepted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
import pandas as pd

from cmtools.errors import InputError, field_error

__all__ = ["ModeSet", "as_mode_set", "RIGID_BODY_HZ"]

#: natural frequencies at or below this are rigid-body modes of a modal result. Units: Hz.
RIGID_BODY_HZ = 1e-3


@dataclass(frozen=True)
class ModeSet:
    """Natural frequencies to screen, with optional energy shares per mode.

    Attributes
    ----------
    frequencies_hz : numpy.ndarray
        Positive natural frequencies. Units: Hz.
    orders : tuple of int
        Mode number of each frequency (1-based, as the source numbers them).
    labels : tuple of str
        A readable label per mode (``""`` if none).
    kinetic_energy_share : pandas.DataFrame or None
        Rows = modes (same order as ``frequencies_hz``), columns = component names, values =
        fraction (0-1) of the mode's kinetic energy. None without mode shapes.
    strain_energy_share : pandas.DataFrame or None
        Rows = modes, columns = spring element names (e.g. ``stage2.mesh``), values =
        fraction (0-1) of the mode's strain energy. None without mode shapes.
    source : str
        ``"list"`` (user frequencies) or ``"modal"`` (a modal result).
    notes : tuple of str
        Remarks made while reading the input (e.g. rigid-body modes skipped).
    """

    frequencies_hz: np.ndarray
    orders: tuple
    labels: tuple
    kinetic_energy_share: pd.DataFrame | None = None
    strain_energy_share: pd.DataFrame | None = None
    source: str = "list"
    notes: tuple = field(default_factory=tuple)

    @property
    def has_shapes(self) -> bool:
        """True when energy shares are known (coupling can be judged)."""
        return self.kinetic_energy_share is not None or self.strain_energy_share is not None

    def __len__(self) -> int:
        return len(self.frequencies_hz)

    def mode_name(self, i: int) -> str:
        """Short name of mode ``i`` (0-based position), e.g. ``mode 3``."""
        return f"mode {self.orders[i]}"


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or value is None:
        raise field_error(where, "must be a positive finite number", value)
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise field_error(where, "must be a positive finite number", value) from None
    if not math.isfinite(x) or x <= 0:
        raise field_error(where, "must be a positive finite number", value)
    return x


def _from_list(values: Sequence, orders=None, labels=None) -> ModeSet:
    values = list(values)
    if not values:
        raise InputError("natural_frequencies: must give at least one natural frequency, got []")
    freqs = np.array([_number(v, f"natural_frequencies[{i}]") for i, v in enumerate(values)])
    if orders is None:
        orders = range(1, len(freqs) + 1)
    try:
        orders = tuple(int(o) for o in orders)
    except (TypeError, ValueError):
        raise field_error("natural_frequencies.order", "must be integers", list(orders)) \
            from None
    if len(orders) != len(freqs):
        raise field_error("natural_frequencies.order", f"must give one order per frequency "
                          f"({len(freqs)})", len(orders))
    labels = tuple("" if lb is None else str(lb) for lb in labels) if labels is not None \
        else ("",) * len(freqs)
    return ModeSet(freqs, orders, labels, source="list")


def _share_frame(obj: Any, n_modes: int, what: str, names=None) -> pd.DataFrame | None:
    if obj is None:
        return None
    if callable(obj) and not isinstance(obj, pd.DataFrame):
        obj = obj()
    if isinstance(obj, pd.DataFrame):
        df = obj.copy()
    elif isinstance(obj, np.ndarray) and obj.ndim == 2:   # modes x names, names given apart
        if names is None or len(names) != obj.shape[1]:
            raise field_error(what, "must come with one name per column",
                              None if names is None else len(names))
        df = pd.DataFrame(obj, columns=list(names))
    elif isinstance(obj, dict):           # name -> per-mode array
        df = pd.DataFrame({k: np.asarray(v, dtype=float) for k, v in obj.items()})
    else:                                 # list of per-mode dicts
        df = pd.DataFrame(list(obj))
    try:
        df = df.astype(float)
    except (TypeError, ValueError):
        raise field_error(what, "must hold numeric energy shares", list(df.dtypes.astype(str)))\
            from None
    df = df.fillna(0.0).reset_index(drop=True)
    if len(df) != n_modes:
        raise field_error(what, f"must have one row per mode ({n_modes})", len(df))
    if (df.to_numpy() < -1e-9).any():
        raise field_error(what, "must hold non-negative energy shares", float(df.min().min()))
    sums = df.sum(axis=1).to_numpy()
    if np.nanmax(sums, initial=0.0) > 1.5:     # percent
        df = df / 100.0
    return df


def _get(obj: Any, *names: str):
    for n in names:
        if isinstance(obj, dict) and n in obj:
            return obj[n]
        if not isinstance(obj, dict) and hasattr(obj, n):
            return getattr(obj, n)
    return None


def _from_modal(obj: Any) -> ModeSet:
    freqs = _get(obj, "frequencies_hz", "natural_frequencies_hz", "frequency_hz")
    freqs = np.asarray(freqs() if callable(freqs) else freqs, dtype=float).ravel()
    n = len(freqs)
    if n == 0:
        raise InputError("modes: must hold at least one mode, got 0")
    kin = _share_frame(_get(obj, "kinetic_energy_share", "kinetic_share"), n,
                       "modes.kinetic_energy_share", _get(obj, "components"))
    strain = _share_frame(_get(obj, "strain_energy_share", "strain_share"), n,
                          "modes.strain_energy_share", _get(obj, "springs", "elements"))
    labels = _get(obj, "labels", "label")
    labels = list(labels() if callable(labels) else labels) if labels is not None else [""] * n
    rigid = _get(obj, "rigid", "is_rigid")
    rigid = np.asarray(rigid, dtype=bool) if rigid is not None else np.zeros(n, bool)
    rigid = rigid | ~np.isfinite(freqs) | (freqs <= RIGID_BODY_HZ)
    keep = np.flatnonzero(~rigid)
    notes = []
    if rigid.any():
        notes.append(f"{int(rigid.sum())} rigid-body mode(s) skipped (no crossing at "
                     "non-zero speed)")
    if keep.size == 0:
        raise InputError("modes: must hold at least one elastic mode, got only rigid-body modes")
    pick = (lambda df: None if df is None else df.iloc[keep].reset_index(drop=True))
    return ModeSet(freqs[keep], tuple(int(i) + 1 for i in keep),
                   tuple(str(labels[i]) for i in keep), pick(kin), pick(strain),
                   source="modal", notes=tuple(notes))


def as_mode_set(natural_frequencies_or_modes: Any) -> ModeSet:
    """Normalise a frequency list or a modal result into a :class:`ModeSet`.

    Parameters
    ----------
    natural_frequencies_or_modes : ModeSet, modal result, dict, DataFrame, Series or sequence
        See the module docstring. Frequencies in Hz.

    Returns
    -------
    ModeSet

    Raises
    ------
    InputError
        Empty input, a non-numeric, non-finite, zero or negative frequency in a user list.
    """
    obj = natural_frequencies_or_modes
    if isinstance(obj, ModeSet):
        return obj
    from cmtools.drivetrain.model import NaturalFrequencySet

    if isinstance(obj, NaturalFrequencySet):       # published set of the description
        import dataclasses

        ms = _from_list(obj.frequencies_hz)
        return dataclasses.replace(ms, notes=ms.notes + (
            f"natural frequencies: published set {obj.name!r} ({obj.source}); no mode shapes",))
    if isinstance(obj, pd.DataFrame):
        if "frequency_hz" not in obj.columns:
            raise field_error("natural_frequencies", "must have a 'frequency_hz' column",
                              list(obj.columns))
        orders = obj["order"].tolist() if "order" in obj.columns else None
        labels = obj["label"].tolist() if "label" in obj.columns else None
        return _from_list(obj["frequency_hz"].tolist(), orders, labels)
    if isinstance(obj, pd.Series):
        return _from_list(obj.tolist())
    if (hasattr(obj, "frequency_hz") if not isinstance(obj, dict) else "frequency_hz" in obj) or \
            _get(obj, "frequencies_hz", "natural_frequencies_hz") is not None:
        return _from_modal(obj)
    if isinstance(obj, (str, bytes)) or not hasattr(obj, "__iter__"):
        raise field_error("natural_frequencies", "must be a list of frequencies in Hz or a "
                          "modal result", obj)
    return _from_list(list(np.asarray(obj, dtype=object).ravel()))
