"""Discovery from measured data: what the simulation gets wrong, the most likely cause, the extended model's gain.

``diagnose(case, record)`` → :class:`Diagnosis` (see :mod:`._search` for the method). Candidate causes are
:class:`AbstractCandidate` subclasses (:mod:`._candidates`); a user adds one by writing one class.
"""

from ._candidates import CAUSES as CAUSES
from ._candidates import AbstractCandidate as AbstractCandidate
from ._candidates import Backlash as Backlash
from ._candidates import GearEccentricity as GearEccentricity
from ._candidates import NoCause as NoCause
from ._candidates import ProfileErrorCandidate as ProfileErrorCandidate
from ._candidates import SupportStiffness as SupportStiffness
from ._candidates import ToothCrack as ToothCrack
from ._candidates import ToothPitting as ToothPitting
from ._candidates import default_candidates as default_candidates
from ._compare import Settings as Settings
from ._compare import measure as measure
from ._files import diagnose_files as diagnose_files
from ._result import Diagnosis as Diagnosis
from ._search import diagnose as diagnose
