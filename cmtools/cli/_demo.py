"""``cmtools demo``: the main job on a shipped default."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("demo", help="run the main job on a shipped default",
                       description="Frequency table of the zhang2017-2mw gearbox at its rated "
                                   "speed (1790 rpm).")
    p.set_defaults(func=run)


def run(args) -> int:
    from types import SimpleNamespace

    from cmtools.cli import _frequencies

    return _frequencies.run(SimpleNamespace(drivetrain="zhang2017-2mw", speed="1790", shaft=None,
                                            kinds="rotor,shaft,mesh,planet,bearing",
                                            sidebands=0, format="table"))
