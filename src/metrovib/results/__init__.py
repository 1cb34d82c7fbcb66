"""Results: the record of a run, its file formats and safe (atomic) output.

:mod:`~metrovib.results.result`
    :class:`Result` and :func:`open_result`: histories, coordinates, units and the resolved case.
:mod:`~metrovib.results.result_format`
    the result-file contract: the format version and the variables the propagation adds.
:mod:`~metrovib.results.writers`
    NetCDF and CSV writers without xarray or pandas (the files ``metrovib run`` writes).
:mod:`~metrovib.results.safe_output`
    :func:`atomic_write` and the output-folder checks: all outputs or none, clear errors.
"""

from .result import COORDS, VARIABLES, Result, open_result
from .result_format import FORMAT_ATTRIBUTE, RESULT_FORMAT_VERSION, check_result_format
from .safe_output import OutputError, atomic_write, check_output_folder

__all__ = ["Result", "open_result", "atomic_write", "COORDS", "VARIABLES", "FORMAT_ATTRIBUTE",
           "RESULT_FORMAT_VERSION", "check_result_format", "OutputError", "check_output_folder"]
