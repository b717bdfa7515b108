"""The report's resonance screening (private): which drivetrain, which natural frequencies.

By default the record's own drivetrain is screened with what its description offers, in
this order: the natural frequencies the user gives (their mode shapes taken from the
description's dynamic model where each pairs one-to-one with a model mode, so the verdict
can be reached), else the modes of the dynamic model (exactly what ``cmtools campbell -d
NAME`` screens), else the description's published natural frequencies (no shapes: the
crossings are "unassessed"). With none of these the section says so. Another drivetrain
is screened only on request (``campbell={"drivetrain": ...}``) and labelled as such.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from cmtools.errors import InputError, field_error
from cmtools.report._model import CampbellSection

__all__ = ["campbell_section", "PAIR_TOLERANCE_REL", "paired_modes"]

#: a given natural frequency takes the shape of the model mode nearest to it when they are
#: within this fraction of each other and the pairing is one-to-one (a lumped model's
#: frequencies are typically within 5-10 % of measured ones; seed 004 Table 3 vs test)
PAIR_TOLERANCE_REL = 0.10


def _load(dt):
    from cmtools.drivetrain import load_drivetrain

    return load_drivetrain(str(dt)) if not hasattr(dt, "operating") else dt


def _model(dt):
    """(modal result or None, NaturalFrequencySet or None, error text)."""
    from cmtools.screening._model import model_modes

    try:
        m = model_modes(dt)
    except InputError as exc:
        text = str(exc).split("(", 1)[-1].rstrip(")")
        return None, None, text if len(text) < 140 else text[:137] + "..."
    if hasattr(m, "strain_energy_share"):
        return m, None, ""
    return None, m, ""


def paired_modes(frequencies_hz, modal, rel_tol: float = PAIR_TOLERANCE_REL):
    """Given natural frequencies with the energy shares of the model modes they pair with.

    Frequencies and elastic model modes are paired one-to-one (the assignment of least total
    ``|log(f / f_model)|``); a pair counts when the two are within ``rel_tol`` of each other.

    Parameters
    ----------
    frequencies_hz : sequence of float
        Units: Hz.
    modal : modal result (``cmtools.dynamics.ModalResult``)
    rel_tol : float
        Fraction.

    Returns
    -------
    (ModeSet or None, list of (frequency_hz, model mode order, model frequency_hz))
        The ModeSet (frequencies as given, shapes from the model) when every frequency pairs,
        else None; and the pairs found.
    """
    from cmtools.screening import as_mode_set

    ms = as_mode_set(modal)
    f_model = np.asarray(ms.frequencies_hz, float)
    given = np.asarray(frequencies_hz, float)
    from scipy.optimize import linear_sum_assignment

    # one-to-one assignment minimising the total relative distance (close modes, e.g. the
    # planets' near-degenerate ones, pair in order instead of all claiming the nearest)
    cost = np.abs(np.log(given[:, None] / f_model[None, :]))
    rows, cols = linear_sum_assignment(cost)
    pairs = [(int(i), int(j)) for i, j in zip(rows, cols)
             if abs(f_model[j] - given[i]) <= rel_tol * given[i]]
    out = [(float(given[i]), int(ms.orders[j]), float(f_model[j])) for i, j in pairs]
    if len(pairs) != len(given) or ms.strain_energy_share is None:
        return None, out
    rows = [j for _, j in pairs]
    pick = (lambda df: None if df is None else df.iloc[rows].reset_index(drop=True))
    labels = tuple(f"paired with model mode {ms.orders[j]} ({f_model[j]:.4g} Hz): "
                   f"{ms.labels[j]}" for j in rows)
    return dataclasses.replace(
        ms, frequencies_hz=given.copy(), orders=tuple(ms.orders[j] for j in rows),
        labels=labels, kinetic_energy_share=pick(ms.kinetic_energy_share),
        strain_energy_share=pick(ms.strain_energy_share), source="list+model shapes",
        notes=()), out


def _modes_for(dt, frequencies, label):
    """(modes argument for campbell, basis text, notes) or (None, note, notes)."""
    notes = []
    modal, published, error = _model(dt)
    if frequencies is None:
        if modal is not None:
            name = getattr(modal, "model_name", "") or "dynamic"
            if name.endswith(")") and "(" in name:      # "<drivetrain> (torsional-lateral)"
                name = name.rsplit("(", 1)[-1][:-1]
            return modal, (f"modes of the {name} model of {label} (as `cmtools campbell -d "
                           f"{label}`)"), notes
        if published is not None:
            return published, (f"published natural frequencies {published.name!r} of "
                               f"{label} ({published.source}; no mode shapes)"), notes
        return None, (f"{label} has no buildable dynamic model ({error}) and no published "
                      "natural frequencies; give natural frequencies (--natural-frequencies) "
                      "to screen it"), notes
    if not isinstance(frequencies, (list, tuple, np.ndarray, pd.Series)):
        return frequencies, "the given modes", notes
    if modal is not None:
        ms, pairs = paired_modes(frequencies, modal)
        if ms is not None:
            return ms, (f"the {len(frequencies)} given natural frequencies, with the mode "
                        f"shapes of the {label} model modes they pair with (within "
                        f"{100 * PAIR_TOLERANCE_REL:g} %)"), notes
        notes.append(f"{len(pairs)} of {len(frequencies)} given natural frequencies pair with "
                     f"a mode of the {label} model (within {100 * PAIR_TOLERANCE_REL:g} %, "
                     "one-to-one); without a shape for each, every crossing is unassessed")
    return list(frequencies), (f"the {len(frequencies)} given natural frequencies "
                               "(no mode shapes)"), notes


def _frame(result, name):
    v = getattr(result, name, None)
    if isinstance(v, pd.DataFrame):
        return v
    try:
        return result.to_frame(name)
    except Exception:  # noqa: BLE001 - an object without that table
        return pd.DataFrame(list(v) if v is not None else [])


def campbell_section(spec, record_drivetrain, user_frequencies, margin, notes: list,
                     record_label: str | None = None):
    """The Campbell section of :func:`build_report`, or None (with a note saying why).

    ``spec``: ``"auto"`` (the record's drivetrain, see the module docstring), ``None`` /
    ``False`` (skipped on request), a dict ``{"drivetrain", "natural_frequencies_hz" (or
    "modes"), "margin"}`` (a drivetrain on request; without frequencies its own model or
    published set), or a ready screening result.
    """
    from cmtools.screening import campbell

    if spec is None or spec is False:
        return None
    own = record_label or record_drivetrain.name
    extra = []
    label = own
    if spec == "auto":
        dt, freqs, m = record_drivetrain, user_frequencies, margin
    elif isinstance(spec, dict):
        unknown = set(spec) - {"drivetrain", "natural_frequencies_hz", "modes", "margin"}
        if unknown:
            raise field_error("campbell", "must be a dict with keys drivetrain, "
                              "natural_frequencies_hz (or modes), margin", sorted(unknown))
        given = spec.get("drivetrain", record_drivetrain)
        dt = _load(given)
        label = str(given) if not hasattr(given, "operating") else given.name
        if dt.name == record_drivetrain.name:
            label = own
        freqs = spec.get("modes", spec.get("natural_frequencies_hz"))
        m = spec.get("margin", margin)
    else:
        dt, freqs, m = getattr(spec, "drivetrain", None), None, margin
    if isinstance(spec, (str, dict)):
        modes, basis, extra = _modes_for(dt, freqs, label)
        if modes is None:
            notes.append(f"resonance not screened: {basis}")
            return None
        result = campbell(dt, modes, margin=m)
    else:
        result, basis = spec, "a screening result given to build_report"
        label = getattr(dt, "name", str(dt))
    name = label
    modes = getattr(result, "modes", None)
    return CampbellSection(
        drivetrain=name, natural_frequencies_hz=[float(v) for v in
                                                 np.asarray(getattr(modes, "frequencies_hz", []))],
        margin=float(getattr(result, "margin", m)),
        operating_range_rpm=tuple(getattr(result, "operating_range_rpm", (np.nan, np.nan))),
        speed_range_rpm=tuple(getattr(result, "speed_range_rpm", (np.nan, np.nan))),
        rated_rpm=float(getattr(result, "rated_rpm", np.nan)), crossings=_frame(result, "crossings"),
        risks=_frame(result, "risks"), result=result,
        notes=list(getattr(result, "notes", ())) + extra, basis=basis,
        own_drivetrain=getattr(dt, "name", None) == record_drivetrain.name,
        record_drivetrain=own)
