"""Turn a TOML-like dict into a validated :class:`~cmtools.drivetrain.model.Drivetrain`.

Every problem raises :class:`~cmtools.errors.InputError` with one line that names the field
(``stages[1].pinion``), the value and what is allowed.
"""

from __future__ import annotations

import math
import re
from typing import Any

from cmtools.errors import InputError, field_error
from cmtools.drivetrain.model import (
    Bearing, Damping, Drivetrain, Generator, NaturalFrequencySet, Operating, ParallelStage,
    PlanetaryStage, RatioStage, Rotor, Shaft, PLANETARY_MEMBERS,
)

__all__ = ["parse_drivetrain"]

_TOP_KEYS = {"name", "reference", "blades", "operating", "rotor", "stages", "shafts",
             "generator", "bearings", "damping", "aliases", "natural_frequencies", "source",
             "assumed", "notes"}
_ROTOR_KEYS = {"inertia_kg_m2", "radius_m", "hub_inertia_kg_m2", "blade_inertia_kg_m2",
               "blade_stiffness_nm_per_rad", "blade_damping_nms_per_rad"}
_GEOMETRY_KEYS = {"module_mm", "pressure_angle_deg", "helix_angle_deg"}
_PLANETARY_KEYS = {"type", "sun", "planet", "ring", "planets", "fixed", "input", "output",
                   "planet_angles_deg", "radius_m", "inertia_kg_m2", "mass_kg",
                   "mesh_stiffness_n_per_m", "mesh_damping_ns_per_m", "contact_ratio",
                   "bearing_stiffness_n_per_m", "notes"} | _GEOMETRY_KEYS
_PARALLEL_KEYS = {"type", "gear", "pinion", "radius_m", "inertia_kg_m2", "mass_kg",
                  "bearing_stiffness_n_per_m", "mesh_stiffness_n_per_m",
                  "mesh_damping_ns_per_m", "contact_ratio", "notes"} | _GEOMETRY_KEYS
_RATIO_KEYS = {"type", "ratio", "inertia_kg_m2", "notes"}
_BEARING_KEYS = {"name", "key", "shaft", "member", "rolling_elements", "element_diameter_mm",
                 "pitch_diameter_mm", "contact_angle_deg", "rotating_race"}
_SHAFT_KEYS = {"name", "stiffness_nm_per_rad", "damping_nms_per_rad"}

_PLANETARY_DICTS = {
    "radius_m": {"sun", "planet", "ring", "carrier"},
    "inertia_kg_m2": {"sun", "planet", "carrier", "ring"},   # ring: when it is not fixed
    "mass_kg": {"sun", "planet", "carrier", "ring"},
    "mesh_stiffness_n_per_m": {"sun_planet", "ring_planet"},
    "mesh_damping_ns_per_m": {"sun_planet", "ring_planet"},
    "contact_ratio": {"sun_planet", "ring_planet"},
    "bearing_stiffness_n_per_m": {"sun", "planet", "carrier", "ring"},
}
_PARALLEL_DICTS = {
    "radius_m": {"gear", "pinion"},
    "inertia_kg_m2": {"gear", "pinion"},
    "mass_kg": {"gear", "pinion"},
    "bearing_stiffness_n_per_m": {"gear", "pinion"},
}
# members that may carry zero inertia (merged with another body on the same shaft)
_MAY_BE_ZERO = {"inertia_kg_m2", "mass_kg", "mesh_damping_ns_per_m"}
_DEFAULT_IO = {"ring": ("carrier", "sun"), "sun": ("carrier", "ring"), "carrier": ("ring", "sun")}


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


#: largest physical value of a field, by the unit its name ends in (FORMAT.md "Ranges"):
#: a value beyond it is a typing error (1e308 mm, 2e30 N/m), not a machine
_RANGES = (("_nm_per_rad", 1e16, "N m/rad"), ("_nms_per_rad", 1e12, "N m s/rad"),
           ("_n_per_m", 1e16, "N/m"), ("_ns_per_m", 1e12, "N s/m"),
           ("_kg_m2", 1e12, "kg m^2"), ("_kg", 1e9, "kg"), ("_mm", 1e5, "mm"),
           ("_m", 100.0, "m"), ("_rpm", 1e5, "rpm"), ("_hz", 1e6, "Hz"),
           ("contact_ratio", 10.0, ""), ("ratio", 1e4, ""), ("_deg", 360.0, "deg"))
#: largest tooth count (and rolling-element count, planet count)
_MAX_TEETH = 10_000
_MAX_PLANETS = 100


def _range_for(field: str):
    name = re.sub(r"\[\d+\]$", "", field)
    parts = name.split(".")
    for suffix, high, unit in _RANGES:
        if any(p.endswith(suffix) for p in reversed(parts[-2:])):
            return high, unit
    return None, ""


def _positive_int(v: Any, field: str) -> int:
    high = _MAX_PLANETS if field.endswith(".planets") else _MAX_TEETH
    if isinstance(v, bool) or not isinstance(v, int) or v <= 0 or v > high:
        raise field_error(field, f"must be a positive integer up to {high}", v)
    return v


def _number(v: Any, field: str, *, positive: bool = True, allow_zero: bool = False) -> float:
    if not _is_number(v):
        raise field_error(field, "must be a finite number", v)
    v = float(v)
    if positive and (v < 0 or (v == 0 and not allow_zero)):
        raise field_error(field, "must be " + ("non-negative" if allow_zero else "positive"), v)
    high, unit = _range_for(field)
    if high is not None and abs(v) > high:
        raise field_error(field, f"must be at most {high:g} {unit}".rstrip(), v)
    return v


def _string(v: Any, field: str) -> str:
    if not isinstance(v, str) or not v.strip():
        raise field_error(field, "must be a non-empty string", v)
    return v


def _table(v: Any, field: str) -> dict:
    if not isinstance(v, dict):
        raise field_error(field, "must be a table", v)
    return v


def _check_keys(d: dict, allowed: set, field: str) -> None:
    for k in d:
        if k not in allowed:
            where = f"{field}.{k}" if field else k
            raise InputError(f"{where}: unknown field; allowed: {', '.join(sorted(allowed))}")


def _required(d: dict, key: str, field: str, what: str):
    if key not in d:
        raise InputError(f"{field}.{key}: required ({what})")
    return d[key]


def _member_dict(v: Any, field: str, keys: set, key_name: str) -> dict:
    v = _table(v, field)
    _check_keys(v, keys, field)
    allow_zero = key_name in _MAY_BE_ZERO
    return {k: _number(x, f"{field}.{k}", allow_zero=allow_zero) for k, x in v.items()}


def _strings(v: Any, field: str) -> tuple[str, ...]:
    if isinstance(v, str):
        return (v,)
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise field_error(field, "must be a string or a list of strings", v)
    return tuple(v)


def _slug(name: str) -> str:
    words = re.findall(r"[A-Za-z0-9]+", name.lower())
    abbrev = {"drive": "d", "end": "e", "non": "n", "fan": "f"}
    if len(words) >= 2 and all(w in abbrev for w in words[1:]):
        return words[0] + "_" + "".join(abbrev[w] for w in words[1:])
    return "_".join(words) or "bearing"


def _geometry(d: dict, field: str) -> dict:
    out = {}
    for k in _GEOMETRY_KEYS:
        if k in d:
            out[k] = _number(d[k], f"{field}.{k}", allow_zero=(k == "helix_angle_deg"))
    if "pressure_angle_deg" in out and not 0 < out["pressure_angle_deg"] < 45:
        raise field_error(f"{field}.pressure_angle_deg", "must be between 0 and 45 deg",
                          out["pressure_angle_deg"])
    return out


def _planet_angles(d: dict, field: str, sun: int, ring: int, planets: int) -> tuple:
    period = 360.0 / (ring + sun)   # angular step that keeps the sun and ring teeth in phase
    if "planet_angles_deg" not in d:
        if (ring + sun) % planets:
            raise InputError(
                f"{field}: planets cannot be equally spaced: (ring + sun) / planets = "
                f"({ring} + {sun}) / {planets} = {(ring + sun) / planets:.4g} is not an integer; "
                "declare planet_angles_deg")
        return tuple(360.0 * i / planets for i in range(planets)), True
    angles = d["planet_angles_deg"]
    f = f"{field}.planet_angles_deg"
    if not isinstance(angles, list) or not all(_is_number(a) for a in angles):
        raise field_error(f, "must be a list of numbers (deg)", angles)
    if len(angles) != planets:
        raise field_error(f, f"must list one angle per planet ({planets})", angles)
    for i, a in enumerate(angles):
        steps = a / period
        if abs(steps - round(steps)) > 0.02:
            lo, hi = math.floor(steps) * period, math.ceil(steps) * period
            raise InputError(
                f"{f}[{i}]: a planet cannot be assembled at {a:g} deg: (ring + sun) x angle / 360 "
                f"= {steps:.3f} must be an integer (nearest allowed angles {lo:.3f} and {hi:.3f})")
    if len({round(a % 360, 6) for a in angles}) != len(angles):
        raise field_error(f, "must not repeat an angle", angles)
    return tuple(float(a) for a in angles), False


def _planetary(d: dict, field: str) -> PlanetaryStage:
    _check_keys(d, _PLANETARY_KEYS, field)
    what = "a planetary stage needs sun, planet, ring"
    sun = _positive_int(_required(d, "sun", field, what), f"{field}.sun")
    planet = _positive_int(_required(d, "planet", field, what), f"{field}.planet")
    ring = _positive_int(_required(d, "ring", field, what), f"{field}.ring")
    planets = _positive_int(d.get("planets", 3), f"{field}.planets")
    notes = list(_strings(d.get("notes", []), f"{field}.notes"))
    shift = ring - (sun + 2 * planet)
    if abs(shift) > 2:
        raise InputError(
            f"{field}.ring: teeth cannot mesh: ring must be within 2 teeth of sun + 2 x planet "
            f"= {sun + 2 * planet}, got {ring}")
    if shift:
        notes.append(f"profile-shifted set: ring {ring} = sun + 2 x planet {shift:+d} teeth")
    fixed = d.get("fixed", "ring")
    if fixed not in PLANETARY_MEMBERS:
        raise field_error(f"{field}.fixed", "must be one of sun, carrier, ring", fixed)
    default_in, default_out = _DEFAULT_IO[fixed]
    inp, out = d.get("input", default_in), d.get("output", default_out)
    for key, val in (("input", inp), ("output", out)):
        if val not in PLANETARY_MEMBERS or val == fixed:
            others = [m for m in PLANETARY_MEMBERS if m != fixed]
            raise field_error(f"{field}.{key}", f"must be {' or '.join(others)} "
                              f"(the members that are not fixed)", val)
    if inp == out:
        raise field_error(f"{field}.output", "must differ from the input member", out)
    angles, equal = _planet_angles(d, field, sun, ring, planets)
    # the carrier's radius is the sun-planet centre distance
    geom, dicts, radius = _geometry_and_members(
        d, field, _PLANETARY_DICTS,
        {"sun": sun, "planet": planet, "ring": ring, "carrier": sun + planet})
    return PlanetaryStage(sun=sun, planet=planet, ring=ring, planets=planets, fixed=fixed,
                          input=inp, output=out, planet_angles_deg=angles, equally_spaced=equal,
                          radius_m=radius, notes=tuple(notes), **geom, **dicts)


def _geometry_and_members(d: dict, field: str, dict_keys: dict, teeth: dict):
    """Geometry scalars, per-member tables and radii of a stage; with a module, each
    member's radius defaults to ``teeth * module / 2`` (``teeth``: member -> tooth count)."""
    geom = _geometry(d, field)
    dicts = {k: _member_dict(d[k], f"{field}.{k}", keys, k)
             for k, keys in dict_keys.items() if k in d}
    radius = dict(dicts.pop("radius_m", {}))
    m = geom.get("module_mm")
    if m is not None:
        for member, z in teeth.items():
            radius.setdefault(member, z * m / 2000.0)
    return geom, dicts, radius


def _parallel(d: dict, field: str) -> ParallelStage:
    _check_keys(d, _PARALLEL_KEYS, field)
    what = "a parallel stage needs gear and pinion teeth"
    gear = _positive_int(_required(d, "gear", field, what), f"{field}.gear")
    pinion = _positive_int(_required(d, "pinion", field, what), f"{field}.pinion")
    geom, dicts, radius = _geometry_and_members(d, field, _PARALLEL_DICTS,
                                                {"gear": gear, "pinion": pinion})
    scalars = {}
    for k in ("mesh_stiffness_n_per_m", "mesh_damping_ns_per_m", "contact_ratio"):
        if k in d:
            scalars[k] = _number(d[k], f"{field}.{k}", allow_zero=(k in _MAY_BE_ZERO))
    return ParallelStage(gear=gear, pinion=pinion, radius_m=radius,
                         notes=_strings(d.get("notes", []), f"{field}.notes"),
                         **geom, **dicts, **scalars)


def _ratio_stage(d: dict, field: str) -> RatioStage:
    _check_keys(d, _RATIO_KEYS, field)
    ratio = _number(_required(d, "ratio", field, "a ratio stage needs its ratio"), f"{field}.ratio")
    inertia = (_member_dict(d["inertia_kg_m2"], f"{field}.inertia_kg_m2", {"input", "output"},
                            "inertia_kg_m2") if "inertia_kg_m2" in d else {})
    return RatioStage(ratio=ratio, inertia_kg_m2=inertia,
                      notes=_strings(d.get("notes", []), f"{field}.notes"))


_STAGE_PARSERS = {"planetary": _planetary, "parallel": _parallel, "ratio": _ratio_stage}


def _stage(d: Any, field: str):
    d = _table(d, field)
    kind = d.get("type")
    if kind is None:
        raise InputError(f"{field}.type: required (one of {', '.join(_STAGE_PARSERS)})")
    if kind not in _STAGE_PARSERS:
        raise field_error(f"{field}.type", f"must be one of {', '.join(_STAGE_PARSERS)}", kind)
    return _STAGE_PARSERS[kind](d, field)


def _shafts(raw: Any, n_stages: int) -> tuple[Shaft, ...]:
    keys = ["rotor"] + [f"shaft{k}" for k in range(1, n_stages + 1)]
    raw = _table(raw, "shafts") if raw is not None else {}
    last = keys[-1]
    for k in raw:
        if k not in keys and k != "generator":
            raise InputError(f"shafts.{k}: unknown shaft; shafts are {', '.join(keys)} "
                             f"(generator = {last})")
    if "generator" in raw and last in raw:
        raise InputError(f"shafts.generator: given twice (generator is an alias of {last})")
    out, names = [], set()
    for key in keys:
        spec = raw.get(key, raw.get("generator") if key == last else None) or {}
        field = f"shafts.{key}"
        spec = _table(spec, field)
        _check_keys(spec, _SHAFT_KEYS, field)
        name = _string(spec.get("name", key), f"{field}.name")
        if name in names or (name in keys and name != key) or (name == "generator" and key != last):
            raise field_error(f"{field}.name", "must be unique and not another shaft's key", name)
        names.add(name)
        vals = {k: _number(spec[k], f"{field}.{k}", allow_zero=(k == "damping_nms_per_rad"))
                for k in ("stiffness_nm_per_rad", "damping_nms_per_rad") if k in spec}
        out.append(Shaft(key=key, name=name, **vals))
    return tuple(out)


def _bearing(d: Any, field: str, shaft_names: set, planetary: set) -> Bearing:
    d = _table(d, field)
    _check_keys(d, _BEARING_KEYS, field)
    what = "a bearing needs name, shaft, rolling_elements, element_diameter_mm, pitch_diameter_mm"
    name = _string(_required(d, "name", field, what), f"{field}.name")
    shaft = _string(_required(d, "shaft", field, what), f"{field}.shaft")
    planet_ref = re.fullmatch(r"stage(\d+)\.(planet|carrier)", shaft)
    if planet_ref:
        k = int(planet_ref.group(1))
        if k not in planetary:
            raise field_error(f"{field}.shaft", "names a planetary stage that does not exist", shaft)
    elif shaft not in shaft_names:
        raise InputError(f"{field}.shaft: unknown shaft {shaft!r}; shafts are "
                         f"{', '.join(sorted(shaft_names))} (or stageK.planet)")
    n = _positive_int(_required(d, "rolling_elements", field, what), f"{field}.rolling_elements")
    de = _number(_required(d, "element_diameter_mm", field, what), f"{field}.element_diameter_mm")
    dp = _number(_required(d, "pitch_diameter_mm", field, what), f"{field}.pitch_diameter_mm")
    if de >= dp:
        raise InputError(f"{field}.element_diameter_mm: must be smaller than pitch_diameter_mm "
                         f"({dp:g}), got {de:g}")
    angle = _number(d.get("contact_angle_deg", 0.0), f"{field}.contact_angle_deg", allow_zero=True)
    if angle >= 90:
        raise field_error(f"{field}.contact_angle_deg", "must be below 90", angle)
    race = d.get("rotating_race", "outer" if planet_ref else "inner")
    if race not in ("inner", "outer"):
        raise field_error(f"{field}.rotating_race", "must be inner or outer", race)
    key = d.get("key", _slug(name))
    if not isinstance(key, str) or not re.fullmatch(r"[a-z][a-z0-9_]*", key):
        raise field_error(f"{field}.key", "must be lower-case letters, digits and _", key)
    member = d.get("member")
    if member is not None and not (isinstance(member, str)
                                   and re.fullmatch(r"[a-z][a-z0-9_]*", member)):
        raise field_error(f"{field}.member", "must be a model body name (lower-case letters, "
                          "digits and _, e.g. gear3)", member)
    return Bearing(name=name, key=key, shaft=shaft, rolling_elements=n, element_diameter_mm=de,
                   pitch_diameter_mm=dp, contact_angle_deg=angle, rotating_race=race,
                   member=member)


def _natural_frequencies(raw: Any) -> tuple:
    if not isinstance(raw, list):
        raise field_error("natural_frequencies", "must be an array of tables "
                          "([[natural_frequencies]])", raw)
    sets, names = [], set()
    for i, d in enumerate(raw):
        field = f"natural_frequencies[{i}]"
        d = _table(d, field)
        _check_keys(d, {"name", "source", "frequencies_hz", "screening_default"}, field)
        name = _string(_required(d, "name", field, "name and frequencies_hz"), f"{field}.name")
        if name in names:
            raise field_error(f"{field}.name", "must be unique", name)
        names.add(name)
        freqs = _required(d, "frequencies_hz", field, "name and frequencies_hz")
        if not isinstance(freqs, list) or not freqs:
            raise field_error(f"{field}.frequencies_hz", "must be a non-empty list of numbers", freqs)
        values = tuple(_number(f, f"{field}.frequencies_hz[{j}]") for j, f in enumerate(freqs))
        default = d.get("screening_default", False)
        if not isinstance(default, bool):
            raise field_error(f"{field}.screening_default", "must be true or false", default)
        sets.append(NaturalFrequencySet(name=name, frequencies_hz=values,
                                        source=str(d.get("source", "")),
                                        screening_default=default))
    return tuple(sets)


def _operating(d: Any) -> Operating:
    d = _table(d, "operating")
    _check_keys(d, {"speed_rpm"}, "operating")
    sp = _table(_required(d, "speed_rpm", "operating", "cut_in, rated, cut_out"),
                "operating.speed_rpm")
    _check_keys(sp, {"cut_in", "rated", "cut_out"}, "operating.speed_rpm")
    vals = {k: _number(_required(sp, k, "operating.speed_rpm", "cut_in, rated, cut_out"),
                       f"operating.speed_rpm.{k}") for k in ("cut_in", "rated", "cut_out")}
    if not vals["cut_in"] <= vals["rated"] <= vals["cut_out"] or vals["cut_in"] == vals["cut_out"]:
        raise InputError(f"operating.speed_rpm: must satisfy cut_in <= rated <= cut_out with "
                         f"cut_in < cut_out, got {vals}")
    return Operating(vals["cut_in"], vals["rated"], vals["cut_out"])


def parse_drivetrain(data: dict, *, default_name: str = "drivetrain") -> Drivetrain:
    """Validate a drivetrain description given as a dict (the parsed TOML).

    Parameters
    ----------
    data : dict
        The description; the format is documented in ``cmtools/drivetrain/FORMAT.md``.
    default_name : str
        Name used when ``data`` has no ``name``.

    Returns
    -------
    Drivetrain

    Raises
    ------
    InputError
        One line naming the field, the value and what is allowed.
    """
    data = _table(data, "drivetrain")
    _check_keys(data, _TOP_KEYS, "")
    name = _string(data.get("name", default_name), "name")
    blades = data.get("blades", 3 if data.get("stages") else 0)
    if isinstance(blades, bool) or not isinstance(blades, int) or blades < 0:
        raise field_error("blades", "must be a non-negative integer", blades)
    rotor_raw = _table(data.get("rotor", {}), "rotor")
    _check_keys(rotor_raw, _ROTOR_KEYS, "rotor")
    rotor = Rotor(blades=blades, **{k: _number(v, f"rotor.{k}") for k, v in rotor_raw.items()})

    stages_raw = data.get("stages", [])
    if not isinstance(stages_raw, list):
        raise field_error("stages", "must be an array of tables ([[stages]])", stages_raw)
    stages = tuple(_stage(s, f"stages[{i}]") for i, s in enumerate(stages_raw))
    shafts = _shafts(data.get("shafts"), len(stages))
    keys = [s.key for s in shafts]
    shaft_names = set(keys) | {s.name for s in shafts} | {"generator"}

    reference = data.get("reference", "generator")
    if reference not in shaft_names:
        raise InputError(f"reference: unknown shaft {reference!r}; shafts are "
                         f"{', '.join(sorted(shaft_names))}")
    from cmtools.drivetrain._names import canonical_key
    reference = canonical_key(shafts, reference)

    gen_raw = _table(data.get("generator", {}), "generator")
    _check_keys(gen_raw, {"inertia_kg_m2", "clamped"}, "generator")
    clamped = gen_raw.get("clamped", False)
    if not isinstance(clamped, bool):
        raise field_error("generator.clamped", "must be true or false", clamped)
    generator = Generator(
        inertia_kg_m2=(_number(gen_raw["inertia_kg_m2"], "generator.inertia_kg_m2")
                       if "inertia_kg_m2" in gen_raw else None), clamped=clamped)

    planetary = {i + 1 for i, s in enumerate(stages) if s.type == "planetary"}
    bearings_raw = data.get("bearings", [])
    if not isinstance(bearings_raw, list):
        raise field_error("bearings", "must be an array of tables ([[bearings]])", bearings_raw)
    bearings = tuple(_bearing(b, f"bearings[{i}]", shaft_names, planetary)
                     for i, b in enumerate(bearings_raw))
    seen = set()
    for i, b in enumerate(bearings):
        if b.key in seen:
            raise field_error(f"bearings[{i}].key", "must be unique (give key = ...)", b.key)
        seen.add(b.key)

    operating = _operating(data["operating"]) if "operating" in data else None
    damp_raw = _table(data.get("damping", {}), "damping")
    _check_keys(damp_raw, {"ratio", "frequencies_hz"}, "damping")
    ratio = _number(damp_raw.get("ratio", 0.05), "damping.ratio", allow_zero=True)
    if ratio >= 1:
        raise field_error("damping.ratio", "must be below 1 (0.05 = 5 %)", ratio)
    freqs = damp_raw.get("frequencies_hz")
    if freqs is not None:
        if (not isinstance(freqs, list) or len(freqs) != 2
                or not all(_is_number(f) and f > 0 for f in freqs) or freqs[0] == freqs[1]):
            raise field_error("damping.frequencies_hz", "must be two different positive numbers",
                              freqs)
        freqs = (float(freqs[0]), float(freqs[1]))
    aliases_raw = _table(data.get("aliases", {}), "aliases")
    aliases = {k: _strings(v, f"aliases.{k}") for k, v in aliases_raw.items()}
    notes = [n for st in stages for n in getattr(st, "notes", ())]
    nat_sets = _natural_frequencies(data.get("natural_frequencies", []))
    if not stages and not bearings and not rotor_raw and not nat_sets:
        raise InputError("stages: a description must declare at least one stage, bearing, rotor or "
                         "natural-frequency set, got an empty description")
    return Drivetrain(
        name=name, reference=reference, rotor=rotor, stages=stages, shafts=shafts,
        generator=generator, bearings=bearings, operating=operating,
        damping=Damping(ratio=ratio, frequencies_hz=freqs), aliases=aliases,
        natural_frequencies=nat_sets,
        source=str(data.get("source", "")),
        assumed=_strings(data.get("assumed", []), "assumed"),
        notes=tuple(notes) + _strings(data.get("notes", []), "notes"),
    )
