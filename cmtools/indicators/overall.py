"""Overall values: band-limited RMS acceleration and velocity, and their zone verdicts.

The band RMS is Parseval over one FFT of the record: bins in ``[lo, hi]`` Hz (both edges
inclusive; brick-wall, so every band of a component comes from the same spectrum). Velocity
is the acceleration integrated in the frequency domain (``a / (j 2 pi f)``), in mm/s. The
numerics live in :mod:`cmtools.analysis.units`, beside
:func:`cmtools.analysis.integrate_to_velocity`, which uses the same transform.
"""

from __future__ import annotations

from cmtools.analysis._checks import as_band, as_fs, as_signal
from cmtools.analysis.units import _band_rms, _power

from .zones import ZONE_NOTE, ZONE_SOURCE, zone_of, zone_table

__all__ = ["band_rms", "overall_values"]


def band_rms(x, fs, band_hz, *, quantity: str = "acceleration", unit: str = "m/s^2") -> float:
    """RMS of an acceleration record in a band, as acceleration or velocity.

    Parameters
    ----------
    x : array_like
        Acceleration samples in ``unit``.
    fs : float
        Sample rate, Hz.
    band_hz : (float, float)
        Band, Hz (edges inclusive).
    quantity : {"acceleration", "velocity"}
        Acceleration RMS in m/s^2, or velocity RMS in mm/s.
    unit : str
        Unit of ``x``: ``m/s^2``, ``g``, ``mg`` or ``mm/s^2``.

    Returns
    -------
    float
        m/s^2 or mm/s.

    Notes
    -----
    ``sum_k |X_k|^2`` over the band's bins of the one-sided spectrum, scaled so that the sum
    over every bin is the record's mean square (Parseval); a record shorter than a period of
    the band's low edge loses that content.
    """
    x = as_signal(x)
    fs = as_fs(fs)
    band = as_band(band_hz, fs)
    if quantity not in ("acceleration", "velocity"):
        from cmtools.errors import field_error

        raise field_error("quantity", "must be 'acceleration' or 'velocity'", quantity)
    f, p = _power(x, fs, unit)
    return _band_rms(f, p, band, quantity == "velocity")


def overall_values(x, fs, component: str, *, unit: str = "m/s^2", boundaries: dict | None = None,
                   channel: str = "") -> list[dict]:
    """Every zoned overall value of one component's channel, with its verdict.

    Parameters
    ----------
    x : array_like
        Acceleration samples in ``unit``.
    fs : float
        Sample rate, Hz.
    component : {"gearbox", "generator", "rotor_bearing", "nacelle_tower"}
    unit : str
        Unit of ``x``.
    boundaries : dict, optional
        Overrides, see :func:`cmtools.indicators.zones.zone_table`.

    Returns
    -------
    list of dict
        ``indicator`` (``acceleration_rms`` / ``velocity_rms``), ``source`` (the component),
        ``channel``, ``value``, ``unit``, ``band_hz``, ``zone``, ``boundaries``
        (``{"bc", "cd"}``), ``overridden``, ``zone_source``, ``note``. A band above the
        record's Nyquist frequency is left out.
    """
    x = as_signal(x)
    fs = as_fs(fs)
    table = zone_table(component, boundaries)
    f, p = _power(x, fs, unit)
    rows = []
    for z in table:
        lo, hi = z["band_hz"]
        if lo >= fs / 2:
            continue
        hi = min(hi, fs / 2)
        v = _band_rms(f, p, (lo, hi), z["quantity"] == "velocity")
        rows.append({"indicator": f"{z['quantity']}_rms", "source": component, "channel": channel,
                     "value": v, "unit": z["unit"], "band_hz": [lo, hi],
                     "zone": zone_of(v, z["bc"], z["cd"]),
                     "boundaries": {"bc": z["bc"], "cd": z["cd"]}, "overridden": z["overridden"],
                     "zone_source": ZONE_SOURCE, "note": ZONE_NOTE})
    return rows
