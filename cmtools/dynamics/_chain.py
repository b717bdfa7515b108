"""Bodies of a drivetrain chain: members, rigid groups and their coordinates (private).

Every physical member (rotor, carrier, sun, ring, each planet, each parallel gear, the
generator) is a :class:`Member`. Members joined rigidly (a shaft without stiffness, a ratio
stage) form one *group* with one rotation coordinate: the physical rotation of its
heaviest member; every member's rotation is ``factor * q_group``. Fixed members (the held
planetary member, a clamped generator) put their whole group at rest.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from cmtools.errors import InputError

__all__ = ["Member", "Chain", "build_chain"]


@dataclass
class Member:
    key: str                    # stage1.sun, stage2.gear, rotor, generator, ...
    component: str              # display name: sun, gear1, planet2, rotor, ...
    inertia: float | None       # kg m^2
    inertia_field: str
    mass: float | None = None   # kg
    mass_field: str = ""
    bearing: float | None = None  # N/m
    bearing_field: str = ""
    gear: bool = False          # has teeth (may get transverse DOFs)
    group: int = -1
    factor: float = 1.0


@dataclass
class Chain:
    members: dict = field(default_factory=dict)      # key -> Member
    rigid: list = field(default_factory=list)        # (a, b, ratio): rot b = ratio * rot a
    shafts: list = field(default_factory=list)       # (name, a, b, k, c or None, kind)
    fixed: set = field(default_factory=set)
    groups: list = field(default_factory=list)       # list of member-key lists
    group_fixed: list = field(default_factory=list)
    group_rep: list = field(default_factory=list)
    missing: list = field(default_factory=list)

    def add(self, m: Member) -> Member:
        self.members[m.key] = m
        return m

    def need(self, value, fieldname: str):
        if value is None:
            self.missing.append(fieldname)
        return value


def _planetary_prefix(drivetrain) -> dict:
    n = sum(1 for s in drivetrain.stages if s.type == "planetary")
    return {k: (f"stage{k}." if n > 1 else "") for k in range(1, len(drivetrain.stages) + 1)}


def build_chain(drivetrain, *, rotor: str = "single", planets: str = "individual",
                generator_clamped: bool | None = None) -> Chain:
    """Members, rigid links and shaft springs of ``drivetrain`` (no DOFs yet)."""
    ch = Chain()
    r = drivetrain.rotor
    if rotor == "split":
        for f in ("hub_inertia_kg_m2", "blade_inertia_kg_m2", "blade_stiffness_nm_per_rad"):
            ch.need(getattr(r, f), f"rotor.{f}")
        ch.add(Member("blades", "blades", r.blade_inertia_kg_m2, "rotor.blade_inertia_kg_m2"))
        ch.add(Member("rotor", "hub", r.hub_inertia_kg_m2, "rotor.hub_inertia_kg_m2"))
        if r.blade_stiffness_nm_per_rad is not None:
            ch.shafts.append(("blades", "blades", "rotor", r.blade_stiffness_nm_per_rad,
                              r.blade_damping_nms_per_rad, "blade"))
    elif rotor == "single":
        ch.add(Member("rotor", "rotor", ch.need(r.inertia_kg_m2, "rotor.inertia_kg_m2"),
                      "rotor.inertia_kg_m2"))
    else:
        raise InputError(f"rotor: must be single or split, got {rotor!r}")
    prefix = _planetary_prefix(drivetrain)
    gear_no = 0
    prev_out = "rotor"
    for k, st in enumerate(drivetrain.stages, start=1):
        f = f"stages[{k - 1}]"
        if st.type == "planetary":
            p = prefix[k]
            order = [st.input, st.output, st.fixed]
            for mem in order:
                fixed = st.fixed == mem
                inert = st.inertia_kg_m2.get(mem)
                if not fixed:
                    ch.need(inert, f"{f}.inertia_kg_m2.{mem}")
                ch.add(Member(f"stage{k}.{mem}", p + mem, inert, f"{f}.inertia_kg_m2.{mem}",
                              st.mass_kg.get(mem), f"{f}.mass_kg.{mem}",
                              st.bearing_stiffness_n_per_m.get(mem),
                              f"{f}.bearing_stiffness_n_per_m.{mem}", gear=(mem != "carrier")))
                if fixed:
                    ch.fixed.add(f"stage{k}.{mem}")
            ch.need(st.inertia_kg_m2.get("planet"), f"{f}.inertia_kg_m2.planet")
            ch.need(st.mass_kg.get("planet"), f"{f}.mass_kg.planet")
            ins, out = f"stage{k}.{st.input}", f"stage{k}.{st.output}"
        elif st.type == "parallel":
            names = []
            for mem in ("gear", "pinion"):
                inert = ch.need(st.inertia_kg_m2.get(mem), f"{f}.inertia_kg_m2.{mem}")
                comp = None
                if mem == "gear" and inert == 0 and k >= 2:
                    shaft = drivetrain.shafts[k - 1]
                    pm = ch.members.get(prev_out)
                    if shaft.stiffness_nm_per_rad is None and pm is not None and pm.gear:
                        comp = pm.component          # compound gear on a rigid shaft
                if comp is None:
                    gear_no += 1
                    comp = f"gear{gear_no}"
                names.append(comp)
                ch.add(Member(f"stage{k}.{mem}", comp, inert, f"{f}.inertia_kg_m2.{mem}",
                              st.mass_kg.get(mem), f"{f}.mass_kg.{mem}",
                              st.bearing_stiffness_n_per_m.get(mem),
                              f"{f}.bearing_stiffness_n_per_m.{mem}", gear=True))
            ins, out = f"stage{k}.gear", f"stage{k}.pinion"
        else:  # ratio stage: rigid kinematic link
            for mem in ("input", "output"):
                inert = st.inertia_kg_m2.get(mem, 0.0)
                ch.add(Member(f"stage{k}.{mem}", f"stage{k}.{mem}", inert,
                              f"{f}.inertia_kg_m2.{mem}"))
            ins, out = f"stage{k}.input", f"stage{k}.output"
            ch.rigid.append((ins, out, float(st.ratio)))
        _join(ch, drivetrain.shafts[k - 1], prev_out, ins)
        prev_out = out
    g = drivetrain.generator
    ch.add(Member("generator", "generator", ch.need(g.inertia_kg_m2, "generator.inertia_kg_m2"),
                  "generator.inertia_kg_m2"))
    _join(ch, drivetrain.shafts[len(drivetrain.stages)], prev_out, "generator")
    clamped = g.clamped if generator_clamped is None else generator_clamped
    if clamped:
        ch.fixed.add("generator")
    _group(ch)
    return ch


def _join(ch: Chain, shaft, a: str, b: str) -> None:
    if shaft.stiffness_nm_per_rad is None:
        ch.rigid.append((a, b, 1.0))
    else:
        ch.shafts.append((f"shaft.{shaft.name}", a, b, shaft.stiffness_nm_per_rad,
                          shaft.damping_nms_per_rad, "shaft"))


def _group(ch: Chain) -> None:
    adj: dict = {k: [] for k in ch.members}
    for a, b, ratio in ch.rigid:
        adj[a].append((b, ratio))
        adj[b].append((a, 1.0 / ratio))
    for key in ch.members:
        if ch.members[key].group >= 0:
            continue
        gi = len(ch.groups)
        stack, keys = [key], []
        ch.members[key].group, ch.members[key].factor = gi, 1.0
        while stack:
            cur = stack.pop()
            keys.append(cur)
            for nb, ratio in adj[cur]:
                m = ch.members[nb]
                if m.group < 0:
                    m.group, m.factor = gi, ch.members[cur].factor * ratio
                    stack.append(nb)
        ch.groups.append(keys)
        ch.group_fixed.append(any(k in ch.fixed for k in keys))
        rep = max(keys, key=lambda k: (ch.members[k].inertia or 0.0, -keys.index(k)))
        f0 = ch.members[rep].factor
        for k in keys:
            ch.members[k].factor /= f0
        ch.group_rep.append(rep)
