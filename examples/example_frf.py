"""Make ``jgear/data/example_support_frf.uff``: a measured-like housing FRF of the example case's pinion for
``jgear update``.

The pinion of jgear's built-in example case (``jgear.case.example_case_path()``, mass 0.22 kg, support 1e8 N/m and
1e3 N s/m in total, i.e. 5e7 N/m and 500 N s/m on each of its two bearings) is put on a softer, cross-coupled
"true" support, per bearing::

    k_xx = 7e7, k_xy = 0.15 sqrt(k_xx k_yy), k_yx = -0.10 sqrt(k_xx k_yy), k_yy = 4e7  N/m
    c_xx, c_yy from damping ratios 0.02, 0.03 (c = zeta sqrt(2 k m)), c_xy = c_yx = 0.10 sqrt(c_xx c_yy)  N s/m

Its 2x2 accelerances (:func:`jgear.updating.support_frf`, m/s^2 per N) at 200 frequencies from 0.3 x the lower to
2.5 x the upper resonance get complex noise of relative standard deviation sqrt((1 - g)/g) for a coherence
g = 0.999 (seeded), and are written as UFF type-58 records (function type 4, accelerance) with their coherences
(function type 6) by :func:`jgear.updating.write_uff`. ``jgear update`` on it should find these values within its
95 % intervals::

    jgear update "$(python -c 'from jgear.case import example_case_path; print(example_case_path())')" \\
        --frf jgear/data/example_support_frf.uff --out updated.toml

Run: ``python examples/example_frf.py [--out PATH]`` (the default regenerates the shipped file, byte for byte).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "jgear" / "data" / "example_support_frf.uff"
COHERENCE = 0.999
POINTS = 200
SEED = 7


def true_support(mass: float):
    """The per-bearing support the example FRF is made from (module docstring)."""
    from jgear.updating import SupportParams

    kxx, kyy, zx, zy = 7e7, 4e7, 0.02, 0.03
    cxx, cyy = zx * math.sqrt(2 * kxx * mass), zy * math.sqrt(2 * kyy * mass)
    sk, sc = math.sqrt(kxx * kyy), math.sqrt(cxx * cyy)
    return SupportParams.from_values(kxx, kyy, cxx, cyy, mass, 0.15 * sk, -0.10 * sk, 0.10 * sc, 0.10 * sc)


def example_frf(seed: int = SEED):
    """The measured FRF (:class:`jgear.updating.MeasuredFRF`) and the true support it was made from."""
    from jgear.case import build_mesh, build_model, example_case_path, load_case
    from jgear.updating import MeasuredFRF, support_frf

    case = load_case(example_case_path())
    model = build_model(case, *build_mesh(case))
    truth = true_support(float(model.mass[0]))  # the pinion
    fn = np.sqrt(2 * np.diagonal(np.asarray(truth.stiffness)) / float(truth.mass)) / (2 * np.pi)
    f = np.geomspace(0.3 * fn.min(), 2.5 * fn.max(), POINTS)
    a = np.asarray(support_frf(truth, f))
    rng = np.random.default_rng(seed)
    level = math.sqrt((1 - COHERENCE) / COHERENCE)
    a = a * (1 + level * (rng.normal(size=a.shape) + 1j * rng.normal(size=a.shape)) / math.sqrt(2))
    return MeasuredFRF.from_arrays(f, a, coherence=np.full(a.shape, COHERENCE), source="example"), truth


def main(argv=None) -> int:
    from jgear.updating import write_uff

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"UFF file (default {DEFAULT_OUT})")
    args = parser.parse_args(argv)
    measured, truth = example_frf()
    write_uff(args.out, measured, name="pinion")
    values = ", ".join(f"{n} {v:.4g}" for n, v in zip(("k_xx", "k_xy", "k_yx", "k_yy", "c_xx", "c_xy", "c_yx", "c_yy"),
                                                        np.asarray(truth.values()), strict=True))
    print(f"wrote {args.out}: {POINTS} frequencies, channels {', '.join(measured.channels)}, coherence {COHERENCE}; "
          f"true support per bearing {values}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
