"""Gear geometry: the pair, the involute and the generated tooth profile."""

from ._involute import involute as involute, inverse_involute as inverse_involute
from ._pair import GearPair as GearPair, undercut_limit as undercut_limit, validate as validate
from ._profile import fillet_profile as fillet_profile, involute_profile as involute_profile, tooth_profile as tooth_profile
from ._contact_line import (
    contact_line_length as contact_line_length,
    total_contact_line_length as total_contact_line_length,
)
