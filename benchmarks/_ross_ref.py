"""Reference time-varying mesh stiffness (TVMS) from ROSS (ross-rotordynamics).

Plain numpy + ROSS, no JAX.  Used only by the benchmarks to compare jgear against
an independent implementation.

ROSS API used (``ross/gear_element.py``, ross-rotordynamics 2.3.0)::

    Material(name, rho, E=..., Poisson=...)            # G_s = E / (2 (1 + nu))
    GearElementTVMS(n, material, width, bore_diameter, module, n_teeth,
                    pr_angle=None, helix_angle=0, addendum_coeff=1,
                    tip_clearance_coeff=0.25, ...)
    Mesh(driving_gear, driven_gear)                    # pinion = driving gear
    Mesh.get_variable_stiffness(angular_position)      # total k [N/m], one angle

Import note: with plotly >= 6, ``import ross`` fails inside ``ross/plotly_theme.py``
(``Invalid property ... 'scattermapbox'``).  Then ``_load_ross`` registers an empty
``ross`` package pointing at the installed directory, so ``ross.gear_element`` and
``ross.materials`` load without running ``ross/__init__.py``.  No ROSS code changes.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import io
import os
import sys
import time
import types
import warnings

import numpy as np

_ROSS = None  # (gear_element module, materials module) once loaded
_ROSS_ERROR = None
#: messages of the warnings ROSS raised during the last ``ross_tvms`` call
#: (e.g. "Extrapolating gear body coefficients described by Sainsot ...").
LAST_WARNINGS: list[str] = []


def _load_ross():
    global _ROSS, _ROSS_ERROR
    if _ROSS is not None or _ROSS_ERROR is not None:
        return _ROSS
    sink = io.StringIO()
    with warnings.catch_warnings(), contextlib.redirect_stdout(sink), \
            contextlib.redirect_stderr(sink):
        warnings.simplefilter("ignore")
        try:
            try:
                import ross  # noqa: F401  (full import; fails with plotly >= 6)
            except Exception:
                for name in [k for k in sys.modules if k == "ross" or k.startswith("ross.")]:
                    del sys.modules[name]
                spec = importlib.util.find_spec("ross")
                if spec is None or spec.origin is None:
                    raise
                pkg = types.ModuleType("ross")
                pkg.__path__ = [os.path.dirname(spec.origin)]
                pkg.__file__ = spec.origin
                pkg.__version__ = "unknown"
                sys.modules["ross"] = pkg
            ge = importlib.import_module("ross.gear_element")
            mat = importlib.import_module("ross.materials")
            _ROSS = (ge, mat)
        except Exception as exc:  # pragma: no cover - depends on environment
            _ROSS_ERROR = exc
            _ROSS = None
    return _ROSS


def ross_available() -> bool:
    """True if ROSS's ``GearElementTVMS``/``Mesh`` can be imported."""
    return _load_ross() is not None


def default_bore_radius(z, module, addendum_coeff=1.0, clearance_coeff=0.25):
    """Bore radius used when none is given: 0.4 * root radius (Sainsot h = r_f/r_int = 2.5).

    ROSS has no default (``bore_diameter`` is required).  h = 2.5 keeps all four
    gears of the two benchmark pairs inside the range of Sainsot's fitted
    coefficients (ROSS warns "Extrapolating gear body coefficients" outside it).
    """
    r_f = module * (z / 2.0 - addendum_coeff - clearance_coeff)
    return 0.4 * r_f


def _build_mesh(z1, z2, module, face_width, pressure_angle_deg, young, poisson,
                bore_radius, addendum_coeff, clearance_coeff, rho):
    ge, mat = _load_ross()

    class _LazyMesh(ge.Mesh):
        # Mesh.__init__ always samples 1000 points of one mesh period (~2 s);
        # sample only 2 there, callers evaluate the positions they want.
        def get_stiffness_for_mesh_period(self, n_mesh_period=1, n_points=2):
            return super().get_stiffness_for_mesh_period(n_mesh_period, n_points)

    material = mat.Material("jgear_ref_steel", rho=float(rho), E=float(young),
                            Poisson=float(poisson))
    alpha = float(np.deg2rad(pressure_angle_deg))
    gears = []
    for node, (z, rb) in enumerate(zip((z1, z2), bore_radius)):
        gears.append(ge.GearElementTVMS(
            n=node, material=material, width=float(face_width),
            bore_diameter=2.0 * float(rb), module=float(module), n_teeth=int(z),
            pr_angle=alpha, helix_angle=0, addendum_coeff=float(addendum_coeff),
            tip_clearance_coeff=float(clearance_coeff)))
    return _LazyMesh(gears[0], gears[1])


def ross_tvms(z1, z2, module, face_width, pressure_angle_deg=20.0, young=2.06e11,
              poisson=0.3, bore_radius=None, n_positions=200, addendum_coeff=1.0,
              clearance_coeff=0.25, rho=7810.0):
    """ROSS total mesh stiffness over ONE pinion tooth-mesh period (2*pi/z1).

    Returns ``(angles_rad, k)``: ``angles_rad = 2*pi/z1 * arange(n)/n`` (pinion
    rotation, endpoint excluded) and ``k`` in N/m from
    ``Mesh.get_variable_stiffness(angle)``.  ROSS's TVMS is exactly periodic with
    2*pi/z1 (every tooth identical), so one revolution is this array tiled z1 times.

    ROSS parameters set (SI units, floats):
      * ``Material(rho=rho, E=young, Poisson=poisson)``, so G_s = E/(2(1+nu)).
        rho only affects mass/inertia, not stiffness.  Both gears share it.
      * ``GearElementTVMS(width=face_width, bore_diameter=2*bore_radius[i],
        module=module, n_teeth=z_i, pr_angle=deg2rad(pressure_angle_deg),
        helix_angle=0, addendum_coeff, tip_clearance_coeff=clearance_coeff)``.
      * ``Mesh(pinion, gear)`` with the pinion (z1) as driving gear.
      * ``bore_radius=(r1, r2)`` in m; None gives ``default_bore_radius`` (0.4*r_f).

    Angle origin: theta = 0 is the start of the double-contact zone.  A pinion
    tooth is then at ROSS's *start point* alpha_c (involute start / form radius
    of the generating rack, not the real start of active profile set by the gear
    tip circle), and the pair ahead of it is one "d_meshing" further on.  ROSS
    maps pinion rotation linearly onto the pinion pressure angle,
    alpha_1 = alpha_c1 + (alpha_a1 - alpha_c1)/eps * theta/(2*pi/z1), and
    alpha_2 = alpha_a2 - (z1/z2)(alpha_1 - alpha_c1) for the gear; a pair is in
    contact while its offset <= eps*d_meshing (eps = contact ratio, < 2 only).
    Angles that are nonzero multiples of the period are sent to the period
    *end* by ROSS's ``mod``, a single-contact value; hence endpoint excluded.

    Things ROSS fixes that cannot be set:
      * rack cutter tip radius rho = c*m/(1 - sin alpha) (full round for clearance c);
        fillet is the trochoid that rack generates, from the root circle
        r_f = r_p - (h_a + c) m to the involute start; no profile shift, no helix
        in the stiffness, standard centre distance (z1+z2) m/2, no backlash.
      * Hertz stiffness constant: k_h = pi*E*b / (4(1 - nu^2)) from the driving
        gear's material only, in series once with the two teeth.
      * fillet foundation: Sainsot et al. (2004) polynomial fits with h = r_f/r_int.
      * Sainsot coefficients are extrapolated with only a warning (``LAST_WARNINGS``).
      * integrals by ``scipy.integrate.quad`` with default tolerances.
    """
    if not ross_available():
        raise RuntimeError(f"ROSS not available: {_ROSS_ERROR!r}")
    if bore_radius is None:
        bore_radius = (default_bore_radius(z1, module, addendum_coeff, clearance_coeff),
                       default_bore_radius(z2, module, addendum_coeff, clearance_coeff))
    angles = 2.0 * np.pi / z1 * np.arange(n_positions) / n_positions
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mesh = _build_mesh(z1, z2, module, face_width, pressure_angle_deg, young,
                           poisson, bore_radius, addendum_coeff, clearance_coeff, rho)
        k = np.array([float(mesh.get_variable_stiffness(float(a))) for a in angles])
    LAST_WARNINGS[:] = sorted({str(w.message) for w in caught})
    return angles, k


if __name__ == "__main__":
    if not ross_available():
        print("ROSS not available:", repr(_ROSS_ERROR))
        sys.exit(1)
    n = 200
    cases = [(23, 84, 2e-3), (30, 60, 3e-3)]
    print(f"E=2.06e11 Pa, nu=0.3, b=20 mm, alpha=20 deg, ha*=1, c*=0.25, "
          f"{n} positions over one mesh period")
    for label, frac in [("default bore r = 0.40 r_f (h=2.5)", 0.40),
                        ("bore r = 0.35 r_f (h=2.86)", 0.35)]:
        print(label)
        for z1, z2, m in cases:
            rb = (frac * m * (z1 / 2 - 1.25), frac * m * (z2 / 2 - 1.25))
            t0 = time.perf_counter()
            _, k = ross_tvms(z1, z2, m, 0.02, bore_radius=rb, n_positions=n)
            dt = (time.perf_counter() - t0) / n
            print(f"  {z1}/{z2} m={m*1e3:g}mm bore r=({rb[0]*1e3:.2f},{rb[1]*1e3:.2f})mm: "
                  f"mean {k.mean():.4e} min {k.min():.4e} max {k.max():.4e} N/m, "
                  f"{dt*1e3:.2f} ms/position"
                  + (f"  [warn: {LAST_WARNINGS[0][:40]}...]" if LAST_WARNINGS else ""))
