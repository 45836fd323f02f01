"""An adaptive-quadrature (scipy.integrate.quad) version of the potential-energy formulas, written from beam theory
independently of jgear's Gauss–Legendre code: the tooth section is built from the involute point
(x, h) = r_b (cos α − (α₂−α) sin α, sin α + (α₂−α) cos α), the bending moment from the contact point and force
direction, I = 2h³L/3, A = 2hL; the root-to-base segment (r_f < r_b) is integrated numerically too."""

import math

from scipy.integrate import quad

OPTS = dict(epsabs=0.0, epsrel=1e-12, limit=200)


def tooth_parts(alpha1, alpha2, rb, rf, E, nu, L):
    G = E / (2 * (1 + nu))
    t_c = alpha1 + alpha2
    xc = rb * (math.cos(alpha1) + t_c * math.sin(alpha1))
    hc = rb * (t_c * math.cos(alpha1) - math.sin(alpha1))

    def section(a):
        t = alpha2 - a
        return rb * (math.cos(a) - t * math.sin(a)), rb * (math.sin(a) + t * math.cos(a)), rb * t * math.cos(a)

    def moment(x):  # per unit force
        return math.cos(alpha1) * (xc - x) - hc * math.sin(alpha1)

    def fb(a):
        x, h, dx = section(a)
        return moment(x) ** 2 / (E * 2 * h**3 * L / 3) * dx

    def fs(a):
        x, h, dx = section(a)
        return 1.2 * math.cos(alpha1) ** 2 / (G * 2 * h * L) * dx

    def fa(a):
        x, h, dx = section(a)
        return math.sin(alpha1) ** 2 / (E * 2 * h * L) * dx

    if rf < rb:
        upper = alpha2
    else:
        upper = alpha2 - math.sqrt((rf / rb) ** 2 - 1)
    out = [quad(f, -alpha1, upper, **OPTS)[0] for f in (fb, fs, fa)]
    if rf < rb:  # constant-thickness segment from the root circle to the base circle
        h1 = rb * math.sin(alpha2)
        x0 = math.sqrt(rf**2 - h1**2)
        x1 = rb * math.cos(alpha2)
        I1, A1 = 2 * h1**3 * L / 3, 2 * h1 * L
        out[0] += quad(lambda x: moment(x) ** 2 / (E * I1), x0, x1, **OPTS)[0]
        out[1] += 1.2 * math.cos(alpha1) ** 2 / (G * A1) * (x1 - x0)
        out[2] += math.sin(alpha1) ** 2 / (E * A1) * (x1 - x0)
    return out
