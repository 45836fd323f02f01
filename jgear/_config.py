"""Numerical configuration applied on ``import jgear``.

jgear enables float64 (``jax_enable_x64``) by design: mesh stiffness is ~1e8 N/m while tooth
deflections are ~1e-6 m, and the quadrature references agree to 1e-12 only in double precision.
"""

import jax

jax.config.update("jax_enable_x64", True)
