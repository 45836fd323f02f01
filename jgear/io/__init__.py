"""Input/output helpers below every layer: atomic, all-or-nothing writing of result files and tables."""

from ._describe import describe_text as describe_text
from ._describe import parameter_name as parameter_name
from ._outputs import Outputs as Outputs
from ._outputs import atomic_write as atomic_write
from ._outputs import temporary_beside as temporary_beside
from ._progress import progress as progress
from ._progress import stage as stage
from ._tables import write_csv as write_csv
