"""Gear geometry: the pair, the involute and the generated tooth profile."""

from .. import _config as _config  # float64 on before any JAX computation
from ._contact_line import contact_line_length as contact_line_length
from ._contact_line import total_contact_line_length as total_contact_line_length
from ._involute import inverse_involute as inverse_involute
from ._involute import involute as involute
from ._pair import GearPair as GearPair
from ._pair import undercut_limit as undercut_limit
from ._pair import validate as validate
from ._profile import fillet_point_at_tangent as fillet_point_at_tangent
from ._profile import fillet_profile as fillet_profile
from ._profile import involute_profile as involute_profile
from ._profile import tooth_profile as tooth_profile
