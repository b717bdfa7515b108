"""Drivetrain description: plain dataclasses, no physics.

A :class:`Drivetrain` is data: the rotor, a chain of gear stages, the shafts between them,
bearings, the operating range and (optionally) the physical parameters that the dynamic
models need. Physics and analysis are functions over it (:mod:`cmtools.kinematics`,
:mod:`cmtools.dynamics`). Build one with :func:`cmtools.drivetrain.load_drivetrain` (preset
name or TOML file) or :func:`cmtools.drivetrain.parse_drivetrain` (a dict).

Shafts are named ``rotor`` (the input of stage 1), ``shaft1`` ... ``shaftN`` (the output of
stage k) and ``generator`` (an alias of the last one); users may rename them. A drivetrain
with no stages has the single shaft ``rotor`` (a bearing test rig).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Union

__all__ = [
    "Operating", "Rotor", "PlanetaryStage", "ParallelStage", "RatioStage", "Stage", "Shaft",
    "Generator", "Bearing", "Damping", "NaturalFrequencySet", "Drivetrain", "PLANETARY_MEMBERS",
]

PLANETARY_MEMBERS = ("sun", "carrier", "ring")


@dataclass(frozen=True)
class Operating:
    """Operating speed range of the reference shaft.

    Attributes
    ----------
    cut_in_rpm, rated_rpm, cut_out_rpm : float
        Speeds of the reference shaft. Units: rpm.
    """

    cut_in_rpm: float
    rated_rpm: float
    cut_out_rpm: float

    @property
    def range_rpm(self) -> tuple[float, float]:
        """(cut-in, cut-out) in rpm."""
        return (self.cut_in_rpm, self.cut_out_rpm)


@dataclass(frozen=True)
class Rotor:
    """The rotor (hub and blades) as one body, or split into hub and blades (seed 001).

    Attributes
    ----------
    blades : int
        Number of blades (0 for a test rig: then the rotor has shaft lines, not nP lines).
    inertia_kg_m2 : float or None
        Whole-rotor inertia about the shaft axis. Units: kg m^2.
    radius_m : float or None
        Rotor radius (aerodynamics). Units: m.
    hub_inertia_kg_m2, blade_inertia_kg_m2 : float or None
        Hub inertia and the inertia of all blades together, for split-rotor models.
        Units: kg m^2.
    blade_stiffness_nm_per_rad, blade_damping_nms_per_rad : float or None
        Hub-blade torsional (edgewise) spring and damper of the split rotor.
        Units: N m/rad and N m s/rad.
    """

    blades: int = 3
    inertia_kg_m2: float | None = None
    radius_m: float | None = None
    hub_inertia_kg_m2: float | None = None
    blade_inertia_kg_m2: float | None = None
    blade_stiffness_nm_per_rad: float | None = None
    blade_damping_nms_per_rad: float | None = None


@dataclass(frozen=True)
class PlanetaryStage:
    """A planetary (epicyclic) stage: sun, planets on a carrier, ring.

    Attributes
    ----------
    sun, planet, ring : int
        Tooth counts.
    planets : int
        Number of planets.
    fixed : {"ring", "sun", "carrier"}
        The member held by the housing.
    input, output : {"sun", "carrier", "ring"}
        Members on the input (rotor) side and output (generator) side.
    planet_angles_deg : tuple of float
        Angular positions of the planets on the carrier. Units: deg.
    equally_spaced : bool
        True when the angles were not given (360/planets apart).
    module_mm, pressure_angle_deg, helix_angle_deg : float or None
        Gear geometry. Units: mm, deg, deg.
    radius_m : dict
        Pitch radii of ``sun``, ``planet``, ``ring``, ``carrier`` (centre distance). Units: m.
        Derived from the teeth and the module when not given.
    inertia_kg_m2, mass_kg : dict
        Per member (``sun``, ``planet`` (each), ``carrier``). Units: kg m^2, kg.
    mesh_stiffness_n_per_m, contact_ratio, mesh_damping_ns_per_m : dict
        Per mesh, keys ``sun_planet`` and ``ring_planet``. Units: N/m, -, N s/m.
    bearing_stiffness_n_per_m : dict
        Transverse bearing stiffness per member (``sun``, ``planet``, ``carrier``). Units: N/m.
    notes : tuple of str
        Remarks made while loading (e.g. a profile-shifted tooth set).
    """

    sun: int
    planet: int
    ring: int
    planets: int = 3
    fixed: Literal["ring", "sun", "carrier"] = "ring"
    input: str = "carrier"
    output: str = "sun"
    planet_angles_deg: tuple[float, ...] = ()
    equally_spaced: bool = True
    module_mm: float | None = None
    pressure_angle_deg: float | None = None
    helix_angle_deg: float | None = None
    radius_m: dict = field(default_factory=dict)
    inertia_kg_m2: dict = field(default_factory=dict)
    mass_kg: dict = field(default_factory=dict)
    mesh_stiffness_n_per_m: dict = field(default_factory=dict)
    mesh_damping_ns_per_m: dict = field(default_factory=dict)
    contact_ratio: dict = field(default_factory=dict)
    bearing_stiffness_n_per_m: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    type: str = field(default="planetary", init=False)

    def teeth(self, member: str) -> int:
        """Tooth count of ``sun``, ``planet`` or ``ring``."""
        return {"sun": self.sun, "planet": self.planet, "ring": self.ring}[member]

    @property
    def ratio(self) -> float:
        """Output speed / input speed (signed: negative for a reversing star stage)."""
        from cmtools.kinematics._planetary import member_speeds

        return member_speeds(self, 1.0, self.input)[self.output]


@dataclass(frozen=True)
class ParallelStage:
    """A parallel (external spur or helical) gear pair: the gear drives the pinion.

    Attributes
    ----------
    gear, pinion : int
        Tooth counts of the driving gear (input side) and the driven pinion (output side).
    module_mm, pressure_angle_deg, helix_angle_deg : float or None
        Gear geometry. Units: mm, deg, deg.
    radius_m : dict
        Pitch radii of ``gear`` and ``pinion``. Units: m. Derived from teeth and module
        when not given.
    inertia_kg_m2, mass_kg, bearing_stiffness_n_per_m : dict
        Per member (``gear``, ``pinion``). Units: kg m^2, kg, N/m.
    mesh_stiffness_n_per_m, contact_ratio, mesh_damping_ns_per_m : float or None
        Of the one mesh. Units: N/m, -, N s/m.
    """

    gear: int
    pinion: int
    module_mm: float | None = None
    pressure_angle_deg: float | None = None
    helix_angle_deg: float | None = None
    radius_m: dict = field(default_factory=dict)
    inertia_kg_m2: dict = field(default_factory=dict)
    mass_kg: dict = field(default_factory=dict)
    bearing_stiffness_n_per_m: dict = field(default_factory=dict)
    mesh_stiffness_n_per_m: float | None = None
    mesh_damping_ns_per_m: float | None = None
    contact_ratio: float | None = None
    notes: tuple[str, ...] = ()

    type: str = field(default="parallel", init=False)

    @property
    def input(self) -> str:
        return "gear"

    @property
    def output(self) -> str:
        return "pinion"

    @property
    def ratio(self) -> float:
        """Output speed / input speed (magnitude; an external mesh reverses the direction)."""
        return self.gear / self.pinion


@dataclass(frozen=True)
class RatioStage:
    """A stage known only by its speed ratio (teeth unknown): shaft lines but no mesh lines.

    Attributes
    ----------
    ratio : float
        Output speed / input speed (> 0).
    inertia_kg_m2 : dict
        Optional ``input`` and ``output`` inertias. Units: kg m^2.
    """

    ratio: float
    inertia_kg_m2: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    type: str = field(default="ratio", init=False)

    @property
    def input(self) -> str:
        return "input"

    @property
    def output(self) -> str:
        return "output"


Stage = Union[PlanetaryStage, ParallelStage, RatioStage]


@dataclass(frozen=True)
class Shaft:
    """A shaft of the chain: ``rotor`` (stage 1 input), ``shaft1`` ... ``shaftN``.

    Attributes
    ----------
    key : str
        Canonical name (``rotor``, ``shaft1``, ...).
    name : str
        Display name (the key unless renamed, e.g. ``lss``).
    stiffness_nm_per_rad, damping_nms_per_rad : float or None
        Torsional stiffness and damping between the two bodies the shaft carries (for
        ``rotor``: rotor and stage-1 input; for ``shaftK``: stage-K output and stage-K+1
        input, or the generator for the last one). None: the bodies are rigidly joined.
        Units: N m/rad, N m s/rad.
    """

    key: str
    name: str
    stiffness_nm_per_rad: float | None = None
    damping_nms_per_rad: float | None = None


@dataclass(frozen=True)
class Generator:
    """The generator rotor on the last shaft.

    Attributes
    ----------
    inertia_kg_m2 : float or None
        Units: kg m^2.
    clamped : bool
        True to hold the generator fixed in the dynamic model (grid-locked).
    """

    inertia_kg_m2: float | None = None
    clamped: bool = False


@dataclass(frozen=True)
class Bearing:
    """A rolling-element bearing.

    Attributes
    ----------
    name : str
        Display name, e.g. ``HSS drive end``.
    key : str
        Identifier used in line names, e.g. ``hss_de`` (from ``name`` unless given).
    shaft : str
        Shaft it supports (canonical key, alias or display name), or ``stageK.planet`` for a
        planet bearing (turns at the planet speed relative to the carrier).
    rolling_elements : int
    element_diameter_mm, pitch_diameter_mm : float
        Units: mm.
    contact_angle_deg : float
        Units: deg.
    rotating_race : {"inner", "outer"}
        The race that turns with the shaft (planet bearings: ``outer``).
    member : str or None
        Body of the dynamic model whose bearing seat this is (``gear3``, ``sun``...): where
        the simulator puts a bearing fault on that body (``Fault(kind, location=member)``).
        None: a fault on a body uses the only bearing of that body's shaft, if it has one.
    """

    name: str
    key: str
    shaft: str
    rolling_elements: int
    element_diameter_mm: float
    pitch_diameter_mm: float
    contact_angle_deg: float = 0.0
    rotating_race: Literal["inner", "outer"] = "inner"
    member: str | None = None

    @property
    def diameter_ratio(self) -> float:
        """d/D cos(alpha)."""
        return (self.element_diameter_mm / self.pitch_diameter_mm
                * math.cos(math.radians(self.contact_angle_deg)))


@dataclass(frozen=True)
class Damping:
    """Rayleigh damping of the dynamic model.

    Attributes
    ----------
    ratio : float
        Modal damping ratio at the two anchor frequencies (0.05 = 5 %).
    frequencies_hz : tuple of float
        The two anchor frequencies. Units: Hz.
    """

    ratio: float = 0.05
    frequencies_hz: tuple[float, float] | None = None


@dataclass(frozen=True)
class NaturalFrequencySet:
    """Natural frequencies published for a drivetrain (e.g. from a model we cannot rebuild).

    Attributes
    ----------
    name : str
        Identifier, e.g. ``zhang2017-table7``.
    frequencies_hz : tuple of float
        Units: Hz.
    source : str
        Where they come from.
    screening_default : bool
        Campbell screening (and the report's resonance section) uses this set when no
        natural frequencies are given, even when the description can build a dynamic model:
        for a machine whose published model is more complete than the one its (partly
        assumed) parameters build (``zhang2017-2mw``: a 100-DOF SIMPACK model).
    """

    name: str
    frequencies_hz: tuple
    source: str = ""
    screening_default: bool = False


@dataclass(frozen=True)
class Drivetrain:
    """A drivetrain description (data only).

    Attributes
    ----------
    name : str
    reference : str
        Canonical key of the shaft that operating speeds refer to.
    rotor : Rotor
    stages : tuple of Stage
    shafts : tuple of Shaft
        ``rotor``, ``shaft1`` ... in chain order (one more than the stages).
    generator : Generator
    bearings : tuple of Bearing
    operating : Operating or None
    damping : Damping
    aliases : dict
        Line name -> tuple of paper names (e.g. ``stage2.mesh.1x`` -> ``("mesh2_1p",)``).
    natural_frequencies : tuple of NaturalFrequencySet
        Published natural frequencies (the first set is the default for screening when the
        description has no dynamic parameters).
    source : str
        Citation of where the numbers come from.
    assumed : tuple of str
        Which values are assumed rather than taken from the source.
    notes : tuple of str
        Remarks made while loading.
    """

    name: str
    reference: str
    rotor: Rotor
    stages: tuple
    shafts: tuple
    generator: Generator = Generator()
    bearings: tuple = ()
    operating: Operating | None = None
    damping: Damping = Damping()
    aliases: dict = field(default_factory=dict)
    natural_frequencies: tuple = ()
    source: str = ""
    assumed: tuple = ()
    notes: tuple = ()

    @property
    def blades(self) -> int:
        return self.rotor.blades

    def natural_frequency_set(self, name: str | None = None) -> NaturalFrequencySet:
        """A published natural-frequency set by name (default: the first)."""
        from cmtools.errors import InputError

        if not self.natural_frequencies:
            raise InputError(f"natural_frequencies: drivetrain {self.name!r} has no published "
                             "natural frequencies")
        if name is None:
            return self.natural_frequencies[0]
        for s in self.natural_frequencies:
            if s.name == name:
                return s
        raise InputError(f"natural_frequencies: unknown set {name!r}; sets are "
                         f"{', '.join(s.name for s in self.natural_frequencies)}")

    @property
    def shaft_keys(self) -> tuple[str, ...]:
        return tuple(s.key for s in self.shafts)

    def shaft(self, name: str) -> Shaft:
        """The shaft called ``name`` (canonical key, ``generator`` alias or display name)."""
        from cmtools.drivetrain._names import resolve_shaft

        return self.shafts[self.shaft_keys.index(resolve_shaft(self, name))]

    @property
    def ratio(self) -> float:
        """Overall speed ratio |generator speed / rotor speed|."""
        r = 1.0
        for st in self.stages:
            r *= st.ratio
        return abs(r)
