"""Which part of a mode an excitation acts on: the coupling metric of the risk rule.

- mesh lines (and their sidebands, and planet-pass) excite through the mesh force: the metric
  is the share of the mode's **strain energy** in that stage's mesh springs;
- rotor nP lines excite through the aerodynamic torque on the rotor, shaft kX lines through
  the bodies carried by that shaft: the metric is the share of the mode's **kinetic energy**
  in those components.

Component and element names are matched with shell patterns (case-insensitive); a name also
matches a pattern when it extends it with ``.``, ``/``, ``_`` or a digit (``planet`` matches
``planet1``, ``stage1.mesh`` matches ``stage1.mesh.sun_planet``). The defaults cover the
systematic names (``stage2.gear``, ``stage1.sun``, ``stage2.mesh``) and the plain ones
(``rotor``, ``hub``, ``blades``, ``carrier``, ``sun``, ``generator``); ``acts_on`` overrides.
"""

from __future__ import annotations

import fnmatch
import functools
from typing import Iterable

__all__ = ["coupling_target", "coupling_rule", "match_names"]

_ROTOR = ("rotor", "hub", "blade*", "blades")


def _chain_components(drivetrain) -> dict[str, str]:
    """Systematic member key (``stage2.gear``) -> component name of the dynamic model
    (``gear1``), from :mod:`cmtools.dynamics` when it is installed."""
    try:
        from cmtools.dynamics import member_components
        return member_components(drivetrain)
    except Exception:                    # no dynamics, or a description it cannot chain
        return {}


def _members_on_shafts(drivetrain) -> dict[str, list[str]]:
    """Component-name patterns of the bodies carried by each shaft."""
    keys = drivetrain.shaft_keys
    planetary = [i for i, st in enumerate(drivetrain.stages, 1) if st.type == "planetary"]
    on: dict[str, list[str]] = {k: [] for k in keys}
    on["rotor"].extend(_ROTOR)
    on["rotor"].extend(["main_shaft", "main shaft", "mainshaft"])
    for i, st in enumerate(drivetrain.stages, 1):
        in_key, out_key = keys[i - 1], keys[i]
        for member, key in ((st.input, in_key), (st.output, out_key)):
            on[key].append(f"stage{i}.{member}")
            if st.type == "planetary" and len(planetary) == 1:
                on[key].append(member)
    last = keys[-1]
    on[last].extend(["generator", "gen", "generator_rotor"])
    on["rotor"].extend(["blades", "hub"])
    for key, comp in _chain_components(drivetrain).items():
        for members in on.values():
            if key in members and comp not in members:
                members.append(comp)
    for sh in drivetrain.shafts:
        on[sh.key].append(sh.key)
        if sh.name != sh.key:
            on[sh.key].append(sh.name)
    return on


def coupling_target(drivetrain, excitation, acts_on: dict | None = None
                    ) -> tuple[str, tuple[str, ...]]:
    """The energy metric and the name patterns an excitation couples through.

    Parameters
    ----------
    drivetrain : Drivetrain
    excitation : Excitation
    acts_on : dict, optional
        Overrides: key = excitation name, source (``shaft2``, ``stage1``) or kind (``rotor``),
        looked up in that order; value = ``(metric, patterns)`` with metric
        ``"kinetic_energy_share"`` or ``"strain_energy_share"``, or just a list of patterns
        (the metric then follows the kind).

    Returns
    -------
    metric : str
        ``"strain_energy_share"`` or ``"kinetic_energy_share"``.
    patterns : tuple of str
    """
    return _target(excitation, acts_on, lambda: _members_on_shafts(drivetrain))


def coupling_rule(drivetrain, acts_on: dict | None = None):
    """:func:`coupling_target` of one drivetrain as a function of the excitation alone.

    For screening many excitations: the bodies on each shaft are worked out once, when a
    shaft line first needs them.
    """
    shafts = functools.cache(lambda: _members_on_shafts(drivetrain))
    return lambda excitation: _target(excitation, acts_on, shafts)


def _target(excitation, acts_on, shafts) -> tuple[str, tuple[str, ...]]:
    strain = excitation.kind in ("mesh", "planet", "sideband") and \
        excitation.source.startswith("stage")
    metric = "strain_energy_share" if strain else "kinetic_energy_share"
    if acts_on:
        for key in (excitation.name, excitation.source, excitation.kind):
            if key in acts_on:
                val = acts_on[key]
                if isinstance(val, tuple) and len(val) == 2 and isinstance(val[0], str) \
                        and val[0].endswith("_share"):
                    return val[0], tuple(val[1])
                return metric, tuple([val] if isinstance(val, str) else val)
    if strain:
        s = excitation.source
        return metric, (f"{s}.mesh", f"{s}.sun_planet", f"{s}.ring_planet", f"{s}.*mesh*")
    if excitation.kind == "rotor":
        return metric, _ROTOR
    return metric, tuple(shafts().get(excitation.source, [excitation.source]))


def match_names(names: Iterable[str], patterns: Iterable[str]) -> list[str]:
    """The names (in their order) that match any pattern (see the module docstring)."""
    pats = [p.lower() for p in patterns]
    out = []
    for name in names:
        low = str(name).lower()
        for p in pats:
            if fnmatch.fnmatchcase(low, p) or (
                    low.startswith(p) and len(low) > len(p)
                    and (low[len(p)] in "./_ " or low[len(p)].isdigit())):
                out.append(name)
                break
    return out
