"""The kinematic lines of a drivetrain at unit reference speed (1 rpm).

Every line is proportional to the reference speed, so the lines are built once at 1 rpm
(frequency per rpm) and scaled for any number of speeds by :func:`frequency_table`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cmtools.drivetrain._names import resolve_shaft
from cmtools.kinematics._planetary import member_speeds

__all__ = ["Line", "shaft_speeds_per_rpm", "lines_per_rpm"]


@dataclass(frozen=True)
class Line:
    name: str
    kind: str
    source: str
    harmonic: float
    hz_per_rpm: float
    carrier: str | None = None
    modulation: str | None = None
    order: int | None = None


def _chain_speeds(dt) -> tuple[list[float], list[dict]]:
    """Signed shaft speeds for rotor speed 1, and each planetary stage's member speeds."""
    speeds = [1.0]
    members = []
    for st in dt.stages:
        w_in = speeds[-1]
        if st.type == "planetary":
            m = member_speeds(st, w_in, st.input)
            members.append(m)
            speeds.append(m[st.output])
        elif st.type == "parallel":
            members.append({"gear": w_in, "pinion": -w_in * st.gear / st.pinion})
            speeds.append(-w_in * st.gear / st.pinion)
        else:
            members.append({})
            speeds.append(w_in * st.ratio)
    return speeds, members


def _per_reference_rpm(dt, shaft: str | None) -> tuple[dict[str, float], list[dict]]:
    """Signed shaft speeds and planetary member speeds, both per rpm of ``shaft``."""
    key = resolve_shaft(dt, shaft) if shaft is not None else dt.reference
    speeds, members = _chain_speeds(dt)
    keys = dt.shaft_keys
    scale = 1.0 / abs(speeds[keys.index(key)])
    return ({k: s * scale for k, s in zip(keys, speeds)},
            [{k: v * scale for k, v in m.items()} for m in members])


def shaft_speeds_per_rpm(dt, shaft: str | None = None) -> dict[str, float]:
    """Signed speed of every shaft per rpm of ``shaft`` (default: the reference shaft)."""
    return _per_reference_rpm(dt, shaft)[0]


def _rotor_harmonics(blades: int) -> list[int]:
    return sorted({1, 2, blades, 2 * blades}) if blades else []


def lines_per_rpm(dt, *, shaft: str | None = None, shaft_harmonics: int = 3,
                  mesh_harmonics: int = 3, sidebands: int = 2, bearing_harmonics: int = 1,
                  ) -> list[Line]:
    """All kinematic lines, with their frequency per rpm of the reference (or given) shaft."""
    speeds, members = _per_reference_rpm(dt, shaft)               # signed, per ref rpm
    hz = {k: abs(v) / 60.0 for k, v in speeds.items()}          # Hz per rpm
    name_of = {s.key: s.name for s in dt.shafts}
    lines: list[Line] = []

    # rotor nP (or shaft orders for a rig without blades)
    if dt.blades:
        for h in _rotor_harmonics(dt.blades):
            lines.append(Line(f"{name_of['rotor']}.{h}p", "rotor", "rotor", h, h * hz["rotor"]))
    shaft_1x = {}
    for key in dt.shaft_keys:
        if key == "rotor" and dt.blades:
            shaft_1x[key] = (f"{name_of['rotor']}.1p", hz[key])
            continue
        for h in range(1, shaft_harmonics + 1):
            lines.append(Line(f"{name_of[key]}.{h}x", "shaft", key, h, h * hz[key]))
        shaft_1x[key] = (f"{name_of[key]}.1x", hz[key])

    def sidebands_of(carrier: Line, mods: list[tuple[str, float]]):
        for mod_name, mod_hz in mods:
            for k in range(1, sidebands + 1):
                for sign in (+1, -1):
                    f = carrier.hz_per_rpm + sign * k * mod_hz
                    if f <= 0:
                        continue
                    lines.append(Line(f"{carrier.name}{'+' if sign > 0 else '-'}{k}*{mod_name}",
                                      "sideband", carrier.source, carrier.harmonic, f,
                                      carrier=carrier.name, modulation=mod_name, order=sign * k))

    keys = dt.shaft_keys
    for i, st in enumerate(dt.stages, start=1):
        src = f"stage{i}"
        in_key, out_key = keys[i - 1], keys[i]
        if st.type == "ratio":
            continue
        if st.type == "parallel":
            f_mesh = st.gear * hz[in_key]
            pairs = [("mesh", st.gear, st.pinion)]
            mods = [shaft_1x[in_key], shaft_1x[out_key]]
        else:
            w = {k: v / 60.0 for k, v in members[i - 1].items()}   # signed, Hz per rpm
            m = {k: abs(v) for k, v in w.items()}
            f_mesh = st.ring * abs(w["ring"] - w["carrier"])
            pairs = [("sun_planet", st.sun, st.planet), ("ring_planet", st.ring, st.planet)]
            lines.append(Line(f"{src}.planet.spin", "planet", src, 1, m["planet"]))
            lines.append(Line(f"{src}.planet.spin_rel", "planet", src, 1, m["planet_rel"]))
            mods = []
            if st.fixed != "carrier":
                pp = Line(f"{src}.planet_pass", "planet", src, 1, st.planets * m["carrier"])
                lines.append(pp)
                mods.append((pp.name, pp.hz_per_rpm))
            lines.append(Line(f"{src}.sun.fault", "planet", src, 1,
                              st.planets * abs(w["sun"] - w["carrier"])))
        mesh_lines = [Line(f"{src}.mesh.{h}x", "mesh", src, h, h * f_mesh)
                      for h in range(1, mesh_harmonics + 1)]
        lines.extend(mesh_lines)
        for pair, z1, z2 in pairs:
            gcd = math.gcd(z1, z2)
            label = f"{src}.mesh" if pair == "mesh" else f"{src}.{pair}"
            lines.append(Line(f"{label}.hunting", "mesh", src, 1, f_mesh * gcd / (z1 * z2)))
            if gcd > 1:
                lines.append(Line(f"{label}.assembly", "mesh", src, 1, f_mesh / gcd))
        for ml in mesh_lines:
            sidebands_of(ml, mods)

    # bearings
    for b in dt.bearings:
        rho = b.diameter_ratio
        if b.shaft.startswith("stage") and "." in b.shaft:
            k, part = b.shaft.split(".")
            mem = members[int(k[5:]) - 1]
            fr = abs(mem["planet_rel"] if part == "planet" else mem["carrier"]) / 60.0
            src = b.shaft
            shaft_line = None
        else:
            key = resolve_shaft(dt, b.shaft)
            fr, src = hz[key], key
            shaft_line = shaft_1x[key]
        ftf = fr / 2 * ((1 - rho) if b.rotating_race == "inner" else (1 + rho))
        base = {
            "bpfo": b.rolling_elements * fr / 2 * (1 - rho),
            "bpfi": b.rolling_elements * fr / 2 * (1 + rho),
            "ftf": ftf,
            "bsf": b.pitch_diameter_mm / (2 * b.element_diameter_mm) * fr * (1 - rho ** 2),
        }
        for defect, f in base.items():
            for h in range(1, bearing_harmonics + 1):
                name = f"{b.key}.{defect}" if h == 1 else f"{b.key}.{defect}.{h}x"
                lines.append(Line(name, "bearing", src, h, h * f))
        if bearing_harmonics < 2:
            lines.append(Line(f"{b.key}.bsf.2x", "bearing", src, 2, 2 * base["bsf"]))
        bpfi = Line(f"{b.key}.bpfi", "bearing", src, 1, base["bpfi"])
        if shaft_line is not None:
            sidebands_of(bpfi, [shaft_line])
        sidebands_of(Line(f"{b.key}.bsf", "bearing", src, 1, base["bsf"]),
                     [(f"{b.key}.ftf", ftf)])
    return lines
