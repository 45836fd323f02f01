"""Finite-element reference for the single-tooth compliance (optional extra ``jgear[fe]``: scikit-fem, triangle).

A 2D linear elastic model of one whole gear (plane stress or plane strain, quadratic triangles, bore fixed), loaded
on one flank along the line of action, optionally with a straight root crack opened as a slit; the compliance is
that of the point where the load line crosses the tooth centre line (no Hertz term). It validates the
potential-energy tooth (``jgear.stiffness``) and serves users' own geometries; it is not on the hot path.

    >>> from jgear.fe import fe_tooth_compliance, CrackSpec          # doctest: +SKIP
    >>> fe_tooth_compliance(pair, "pinion", crack=CrackSpec(depth=1.0)).compliance   # m/N at 9 positions
"""

from ._body import Body as Body
from ._body import CrackSpec as CrackSpec
from ._body import build_body as build_body
from ._body import crack_segment as crack_segment
from ._compliance import FEResult as FEResult
from ._compliance import fe_tooth_compliance as fe_tooth_compliance
from ._geometry import ToothShape as ToothShape
from ._geometry import fillet_point_at_tangent as fillet_point_at_tangent
from ._mesh import Crack as Crack
from ._mesh import Feature as Feature
from ._mesh import open_crack as open_crack
from ._mesh import triangulate as triangulate
from ._solve import ElasticModel as ElasticModel
from ._solve import lame as lame
