"""Speed evidence of a record and the warnings of identification (private).

Speed channel
-------------
A record's ``speed`` channel (rpm of the shaft its component names, e.g. ``rotor/speed``)
is converted to the drivetrain's reference shaft by the kinematics. Its mean is the speed
the lines are computed at; its standard deviation bounds the refinement of the speed from
the peaks: the refined speed stays within ``mean +- 3 sd`` (at least
:data:`MIN_CHANNEL_BOUND` relative, the channel's own resolution), so a drivetrain whose
teeth do not fit the record cannot bend the measured speed.

Warnings (``{code, message}``; thresholds)
------------------------------------------
- ``speed_varies``: the speed channel's 10-90 % range, relative to its mean, times the
  highest first-harmonic mesh frequency in the searched band exceeds one resolution bin
  (the line is smeared over more than a bin): identify analyses the order domain instead.
- ``drivetrain_mismatch``: the speed that best fits the declared lines lies outside the
  speed channel's bound (and fits more peaks), or fewer than half of the gear stages have
  any of their mesh 1x-3x explained while the record has a speed: the declared teeth do not
  fit the record.
- ``speed_tracking_poor``: order analysis without speed or tacho channel, and the tracked
  line is unambiguous (its ridge within 2 % of the expected order and at least 3 dB above
  the second-strongest candidate in the tracking band) over less than
  :data:`TRACKING_GOOD_FRACTION` of the record.
- ``short_record``: the record spans fewer than :data:`MIN_REVOLUTIONS` revolutions of the
  slowest shaft (rotor orders, planet lines and sidebands of slow shafts are not resolved).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cmtools.errors import InputError

#: warning codes (see the module notes for the thresholds)
WARNING_CODES = ("speed_varies", "drivetrain_mismatch", "speed_tracking_poor", "short_record")
#: refined speed stays within this relative distance of a speed channel's mean at least
MIN_CHANNEL_BOUND = 1e-5
#: a record shorter than this many revolutions of its slowest shaft is short
MIN_REVOLUTIONS = 10.0
#: tracking is poor when the tracked line is unambiguous over less of the record than this
TRACKING_GOOD_FRACTION = 0.8


@dataclass(frozen=True)
class SpeedEvidence:
    """Reference-shaft speed from a record's speed channel (rpm): mean, sd, 10/90 %
    percentiles, the channel's name and the factor reference rpm / channel rpm."""

    channel: str
    mean_rpm: float
    sd_rpm: float
    p10_rpm: float
    p90_rpm: float
    to_reference: float

    @property
    def bound_rel(self) -> float:
        """Half-width of the allowed refinement, relative: 3 sd / mean (at least
        :data:`MIN_CHANNEL_BOUND`)."""
        return max(3.0 * self.sd_rpm / self.mean_rpm, MIN_CHANNEL_BOUND)

    @property
    def spread_rel(self) -> float:
        """10-90 % range over the mean."""
        return (self.p90_rpm - self.p10_rpm) / self.mean_rpm


def speed_evidence(record, drivetrain) -> SpeedEvidence | None:
    """The first ``speed`` channel of the record with a positive mean, converted to the
    reference shaft (the channel's component names its shaft; an unknown component is taken
    as the reference shaft); None without one."""
    for ch in record.channels:
        if ch.quantity != "speed":
            continue
        x = np.asarray(ch.data, float)
        x = x[np.isfinite(x)]
        if x.size < 2 or float(np.mean(x)) <= 0:
            continue
        factor = 1.0
        try:
            from cmtools.kinematics import shaft_speeds

            sp = shaft_speeds(drivetrain, 1.0, shaft=ch.component)
            factor = float(sp[sp["shaft"] == drivetrain.reference]["speed_rpm"].abs().iloc[0])
        except (InputError, IndexError, KeyError):
            factor = 1.0
        y = np.abs(x) * factor
        p10, p90 = np.percentile(y, [10, 90])
        return SpeedEvidence(ch.name, float(np.mean(y)), float(np.std(y)), float(p10), float(p90),
                             factor)
    return None


def warning(code: str, message: str) -> dict:
    """One warning row ``{code, message}`` (code from :data:`WARNING_CODES`)."""
    if code not in WARNING_CODES:
        raise ValueError(code)
    return {"code": code, "message": message}


def slowest_shaft_hz(lines) -> float | None:
    """Lowest 1x frequency of a shaft or the rotor in a line table (Hz)."""
    one = lines[lines["kind"].isin(["shaft", "rotor"]) & (lines["harmonic"] == 1)]
    f = one["frequency_hz"].to_numpy(float)
    f = f[f > 0]
    return float(f.min()) if f.size else None
