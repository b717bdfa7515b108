"""Records: named channels with quantity and SI unit, metadata, ground truth; files.

The one type every analysis takes and the simulator produces (:class:`Record`), its HDF5
file format (``FORMAT.md`` beside this file) and importers for CSV, WAV, MATLAB (v5 and v7.3),
TDMS and UFF 58 files. :func:`read_record` picks the importer from the file's suffix.

- ``Channel(name, data, quantity=None, unit=None)``: ``<component>/<quantity>[/<axis>]``,
  1-D finite float64 samples (read-only), in ``QUANTITIES[quantity]`` (SI; speed in rpm).
- ``Record(channels, fs_hz, start_time=..., metadata=None, ground_truth=None)`` with
  ``channel``, ``names``, ``n_samples``, ``duration_s``, ``time_s``, ``select``, ``segment``,
  ``to_frame``, ``summary``, ``plot``, ``save``/``load``, ``to_csv``, ``from_arrays``.
- ``read_record(path, **options)``; ``from_csv``, ``from_wav``, ``from_mat``, ``from_tdms``
  (extra ``cmtools[tdms]``), ``from_uff`` (extra ``cmtools[uff]``).
- ``to_si(values, unit, quantity)`` converts to the SI unit and says what it did.
"""

from cmtools.records._channel import Channel, check_channel_name
from cmtools.records._hdf5 import FORMAT_VERSION
from cmtools.records._meta import GROUND_TRUTH_COLUMNS
from cmtools.records._record import Record
from cmtools.records._units import QUANTITIES, UNIT_CONVERSIONS, quantity_for_unit, to_si
from cmtools.records._csv import from_csv
from cmtools.records._wav import from_wav
from cmtools.records._mat import from_mat
from cmtools.records._tdms import from_tdms
from cmtools.records._uff import from_uff
from cmtools.records._read import SUFFIXES, read_record

__all__ = [
    "Channel", "Record", "QUANTITIES", "UNIT_CONVERSIONS", "GROUND_TRUTH_COLUMNS",
    "FORMAT_VERSION", "to_si", "quantity_for_unit", "check_channel_name", "load_record",
    "read_record", "SUFFIXES", "from_csv", "from_wav", "from_mat", "from_tdms", "from_uff",
]


def load_record(path, names=None) -> Record:
    """Read a cmtools HDF5 record (same as :meth:`Record.load`)."""
    return Record.load(path, names=names)
