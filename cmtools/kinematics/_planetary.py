"""Planetary-stage speeds from the Willis equation.

With the ring fixed, the sun-planet and ring-planet meshes run at
``Z_ring * f_carrier = Z_sun * (f_sun - f_carrier)``. In general, for sun speed ``w_s``,
carrier ``w_c`` and ring ``w_r`` (signed):

    (w_s - w_c) / (w_r - w_c) = -Z_ring / Z_sun                  (Willis)
    w_p - w_c = -(Z_sun / Z_planet) (w_s - w_c)                  (planet spin relative to carrier)
"""

from __future__ import annotations

__all__ = ["member_speeds"]


def member_speeds(stage, speed: float, member: str) -> dict[str, float]:
    """Signed speeds of sun, carrier, ring and planet for ``speed`` of ``member``.

    Parameters
    ----------
    stage : PlanetaryStage
    speed : float
        Speed of ``member`` (any unit; the results are in the same unit).
    member : {"sun", "carrier", "ring"}
        Which member turns at ``speed``; the stage's fixed member is at rest.

    Returns
    -------
    dict
        ``sun``, ``carrier``, ``ring``, ``planet`` (absolute) and ``planet_rel`` (relative to
        the carrier), signed (positive = direction of the given member).
    """
    zs, zr, zp = stage.sun, stage.ring, stage.planet
    fixed = stage.fixed
    if member == fixed:
        raise ValueError(f"member {member} is fixed")
    # unknowns: the third member. Willis: (ws - wc) = -(zr/zs) (wr - wc)
    w = {fixed: 0.0, member: float(speed)}
    third = ({"sun", "carrier", "ring"} - {fixed, member}).pop()
    if third == "sun":
        w["sun"] = w["carrier"] - zr / zs * (w["ring"] - w["carrier"])
    elif third == "ring":
        w["ring"] = w["carrier"] - zs / zr * (w["sun"] - w["carrier"])
    else:  # carrier: ws - wc = -(zr/zs)(wr - wc)  ->  wc (1 + zr/zs) = ws + (zr/zs) wr
        w["carrier"] = (w["sun"] + zr / zs * w["ring"]) / (1.0 + zr / zs)
    w["planet_rel"] = -(zs / zp) * (w["sun"] - w["carrier"])
    w["planet"] = w["carrier"] + w["planet_rel"]
    return w
