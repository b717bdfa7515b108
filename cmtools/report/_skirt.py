"""The load-modulation skirt test now lives in the identification layer
(:mod:`cmtools.analysis._skirt`); the report only renders what identify returns."""

from cmtools.analysis._skirt import is_skirt

__all__ = ["is_skirt"]
