"""Fleet batches: a report for every record of a folder or glob, and a fleet summary.

Locally on a process pool (``workers=N``) or on a Dask distributed cluster
(``scheduler=ADDRESS``, extra ``cmtools[distributed]``). One bad record becomes an error row;
a re-run skips records whose report is complete for the same input hash and settings.
"""

from cmtools.batch._run import BatchResult, discover_inputs, run_batch
from cmtools.batch._summary import TIMING_FIELDS, summary_frame
from cmtools.batch._task import MANIFEST, ROW_FIELDS

__all__ = ["run_batch", "BatchResult", "discover_inputs", "summary_frame", "ROW_FIELDS",
           "TIMING_FIELDS", "MANIFEST"]
