"""Discovery from measured data: what the simulation gets wrong, the most likely cause, the extended model's gain.

``diagnose(case, record)`` → :class:`Diagnosis` (see :mod:`._search` for the method). Candidate causes are
:class:`AbstractCandidate` subclasses (:mod:`._candidates`); a user adds one by writing one class.
"""

from ._candidates import (
    CAUSES as CAUSES,
    AbstractCandidate as AbstractCandidate,
    Backlash as Backlash,
    GearEccentricity as GearEccentricity,
    NoCause as NoCause,
    ProfileErrorCandidate as ProfileErrorCandidate,
    SupportStiffness as SupportStiffness,
    ToothCrack as ToothCrack,
    ToothPitting as ToothPitting,
    default_candidates as default_candidates,
)
from ._compare import Settings as Settings, measure as measure
from ._search import Diagnosis as Diagnosis, diagnose as diagnose
