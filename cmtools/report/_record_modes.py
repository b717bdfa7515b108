"""The report's "natural frequencies from this record" section (operational modal analysis).

:func:`record_modes_section` runs :func:`cmtools.oma.natural_frequencies` (SSI-cov, harmonics
labelled, modes paired with the drivetrain's torsional-lateral model) on the report's
vibration channels when the record is long enough and has enough of them
(:data:`MIN_DURATION_S`, :data:`MIN_CHANNELS`); otherwise the section says why it was not
computed. On field-stripped simulated srikanth2016 records (accelerations + a speed
channel) 120 s is the shortest length measured to find every mode the record's excitation
reaches (``benchmarks/validate_oma.py``); a shorter record gives damping errors of 100 %
on the lightly damped modes, so the report does not print them.
"""

from __future__ import annotations

from cmtools.errors import InputError

__all__ = ["record_modes_section", "MIN_DURATION_S", "MIN_CHANNELS", "FIELDS", "BAND_MAX_HZ"]

#: upper edge of the report's identification band (Hz; and 0.4 fs at most): the drivetrain
#: modes the low mesh harmonics and shaft orders cross. The record is decimated to about 2.5x
#: this edge first, so the cost no longer grows with the sample rate: on 8 channels x 10 min
#: at 25.6 kHz the full 1 Hz - 0.4 fs band cost 91 s (19x one rfft of every channel) and made
#: the report miss its 20x budget. ``cmtools oma --band`` identifies any other band.
BAND_MAX_HZ = 1000.0

#: shortest record (s) for which the report identifies natural frequencies
MIN_DURATION_S = 120.0
#: fewest vibration channels (shapes, MPC and MAC need two)
MIN_CHANNELS = 2
#: keys of each row of ``modes``
FIELDS = ("frequency_hz", "damping_ratio", "frequency_std_hz", "damping_std", "mpc",
          "mac_to_model", "model_mode", "model_frequency_hz", "label", "line")


def _rule() -> str:
    return (f"computed when the record lasts at least {MIN_DURATION_S:g} s and has at least "
            f"{MIN_CHANNELS} analysed vibration channels")


def record_modes_section(record, drivetrain, channels, speed_rpm, *, enabled=True) -> dict:
    """``natural_frequencies_from_record`` of report.json (see ``SCHEMA.md``).

    Parameters
    ----------
    record : Record
    drivetrain : Drivetrain
    channels : list of Channel
        The report's analysed channels; the vibration ones
        (:data:`cmtools.oma.record.VIBRATION_QUANTITIES`) are used.
    speed_rpm : float
        The report's reference-shaft speed. Units: rpm.
    enabled : bool
        False (the report's ``oma=False``): a note, no identification.
    """
    from cmtools.oma.record import VIBRATION_QUANTITIES

    names = [c.name for c in channels if c.quantity in VIBRATION_QUANTITIES]
    out = {"computed": False, "method": "ssi", "rule": _rule(), "channels": names,
           "band_hz": None, "modes": [], "notes": []}
    why = [] if enabled else ["it was turned off (oma=False)"]
    if record.duration_s < MIN_DURATION_S:
        why.append(f"the record lasts {record.duration_s:.4g} s")
    if len(names) < MIN_CHANNELS:
        why.append(f"it has {len(names)} vibration channel(s)")
    if why:
        out["note"] = ("natural frequencies not identified from this record: "
                       + " and ".join(why) + f" ({_rule()})")
        return out
    from cmtools.oma import natural_frequencies

    band = (1.0, min(0.4 * record.fs_hz, BAND_MAX_HZ))
    try:
        res = natural_frequencies(_decimated(record, names, band[1]), drivetrain=drivetrain,
                                  channels=names, band_hz=band, speed_rpm=speed_rpm)
    except InputError as exc:
        out["note"] = f"natural frequencies not identified from this record: {exc}"
        return out
    rows = [{k: r.get(k) for k in FIELDS} for r in res.to_records()]
    n_modes = sum(r["label"] == "mode" for r in rows)
    n_paired = sum(r["label"] == "mode" and r["model_mode"] is not None for r in rows)
    out.update(computed=True, band_hz=list(band), modes=rows, notes=list(res.notes),
               n_modes=n_modes, n_paired=n_paired,
               note=(f"{n_modes} natural frequencies identified from this record by SSI-cov "
                     f"({n_paired} paired with a model mode), "
                     f"{len(rows) - n_modes} poles labelled harmonic"))
    return out


def _decimated(record, names, f_top_hz):
    """The vibration channels ``names`` of ``record`` decimated by the largest integer
    factor that keeps 2.5x ``f_top_hz`` (``scipy.signal.decimate``, zero-phase FIR of 20q + 1
    Hamming taps: within 0.03 dB up to 0.8 of the new Nyquist, so to ``f_top_hz``, and what
    folds below ``f_top_hz`` comes from above 1.2 new Nyquists, attenuated by 52 dB or
    more); the record itself when that factor is 1."""
    import math

    from scipy.signal import decimate

    from cmtools.records import Channel, Record

    q = int(math.floor(record.fs_hz / (2.5 * f_top_hz)))
    if q < 2:
        return record
    chans = []
    for n in names:
        c = record.channel(n)
        chans.append(Channel(c.name, decimate(c.data, q, ftype="fir", zero_phase=True),
                             c.quantity, c.unit))
    return Record(chans, record.fs_hz / q, start_time=record.start_time,
                  metadata=dict(record.metadata or {}))


def card_lines(section, model_frequencies_hz=()) -> list[str]:
    """Lines for the resonance card: identified modes beside the model's."""
    if not section:
        return []
    if not section.get("computed"):
        return [section.get("note", "")]
    lines = [section["note"]]
    for r in section["modes"]:
        if r["label"] != "mode":
            continue
        z = r["damping_ratio"]
        zs = f" ({100 * z:.2g} % damping)" if z is not None else ""
        pair = (f" = model mode {r['model_mode']} at {r['model_frequency_hz']:.4g} Hz"
                if r["model_mode"] is not None else ", no model mode within 3 %")
        lines.append(f"from the record: {r['frequency_hz']:.4g} Hz{zs}{pair}")
    if section.get("n_in_verdict"):
        lines.append(f"the verdict uses the {section['n_in_verdict']} paired identified "
                     "frequencies in place of the model's (with the model's shapes)")
    return lines


def measured_mode_set(drivetrain, section):
    """The screening's model modes with the paired ones at the frequencies identified from
    the record (their shapes, hence the coupling verdicts, stay the model's).

    Returns ``(ModeSet or None, number of modes replaced)``; None when nothing was
    identified, nothing paired, or the drivetrain has no dynamic model.
    """
    import dataclasses

    import numpy as np

    from cmtools.report._resonance import _model
    from cmtools.screening import as_mode_set

    if not section or not section.get("computed"):
        return None, 0
    modal, _, _ = _model(drivetrain)
    if modal is None:
        return None, 0
    ms = as_mode_set(modal)
    f = np.array(ms.frequencies_hz, dtype=float)
    labels = list(ms.labels)
    orders = list(ms.orders)
    replaced: set[int] = set()
    for r in section["modes"]:
        if r["label"] != "mode" or r["model_mode"] is None or r["model_mode"] not in orders:
            continue
        j = orders.index(r["model_mode"])
        # the OMA pairs with the same torsional-lateral model: its frequency must be this
        # one; a model mode takes the first identified mode paired with it
        if abs(f[j] - r["model_frequency_hz"]) > 1e-6 * f[j] or j in replaced:
            continue
        labels[j] = (f"{labels[j]}; {r['frequency_hz']:.4g} Hz identified from the record "
                     f"(model {f[j]:.4g} Hz)")
        f[j] = float(r["frequency_hz"])
        replaced.add(j)
    used = len(replaced)
    if not used:
        return None, 0
    return dataclasses.replace(ms, frequencies_hz=f, labels=tuple(labels),
                               source=f"{ms.source}+record"), used
