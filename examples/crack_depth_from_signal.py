"""jgear as a differentiable layer: recover a crack depth from a "measured" vibration record by gradient
descent through the whole chain — mesh stiffness → 6-DOF dynamics (diffrax) → acquisition filter → TSA → sidebands.

The "measured" record is a simulation at the true depth with 30 dB sensor noise. The model is the same chain without
noise. The residual is the pinion TSA's sideband table (orders n·z ± 1…3 of the first three mesh harmonics) in
decibels. The noise left in the measured TSA adds the same power N to every order (white sensor noise), so the model
is "simulated sidebands + N": the sideband powers relative to their mesh harmonic, times the measured mesh-harmonic
power, plus N, with log N fitted alongside the depth. Without N the small sidebands, noise in the measurement and
near zero in the model, pull the depth up (1.7 mm came out as 2.4 mm).

The depth and log N are fitted by Levenberg–Marquardt (optimistix) with its Jacobian by forward-mode AD through the
solver (one tangent: about one more solve; diffrax's stage loop needs ``scan_kind="bounded"`` for it).
``check_gradient`` compares ``jax.grad`` of the squared residual (back-propagation through the same solve) with a
central finite difference.

Run: ``python examples/crack_depth_from_signal.py [--depth 1.7e-3] [--start 0.8e-3]``.
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp

SWEEP = """
[sweep]
speed_rpm = [{rpm}]
torque = [{torque}]
duration = {duration}
transient = 0.02
sample_rate = 12800.0
noise_snr_db = {snr}
seed = {seed}
batch_size = 1
oversampling = {oversampling}

[[kind]]
name = "crack"
fault = {{kind = "crack", member = "pinion", tooth = 0, angle_deg = 45.0}}
severity = "depth"
levels = [0.1e-3, 3.0e-3]
"""


def layer(rpm: float = 3000.0, torque: float = 20.0, snr_db: float | str = "inf", seed: int = 0,
          duration: float = 0.3, oversampling: int | str = "auto"):
    """``f(depth) -> sideband power table (3 harmonics × 7 orders n·z − 3 … n·z + 3), (m/s²)²``, differentiable in
    the depth (m). ``duration``: record, s (at least three gear revolutions); ``oversampling``: the sweep's."""
    import diffrax

    from jgear.sweep import BatchRunner, parse_sweep

    snr = f'"{snr_db}"' if isinstance(snr_db, str) else snr_db
    over = f'"{oversampling}"' if isinstance(oversampling, str) else oversampling
    runner = BatchRunner(parse_sweep(SWEEP.format(rpm=rpm, torque=torque, snr=snr, seed=seed, duration=duration,
                                                  oversampling=over)))
    one, grid = runner.case_function(diffrax.Dopri8(scan_kind="bounded")), runner.grid(rpm)
    return lambda depth: one(0, depth, rpm, torque, 0, grid)["sidebands_pinion"] ** 2


def residual_fn(measured, f):
    """r((depth in mm, log₁₀ N)) in dB over the 18 sidebands: 10 log₁₀(model sideband power / its mesh harmonic ×
    measured mesh harmonic + N) − 10 log₁₀(measured)."""
    c = measured.shape[1] // 2
    side = jnp.arange(measured.shape[1]) != c

    def r(p, _=None):
        model = f(p[0] * 1e-3)
        predicted = model / model[:, c:c + 1] * measured[:, c:c + 1] + 10.0 ** p[1]
        return (10 * jnp.log10(predicted[:, side]) - 10 * jnp.log10(measured[:, side])).ravel()

    return r


def recover(measured, f, start: float, max_steps: int = 30):
    """Levenberg–Marquardt on (depth in mm, log₁₀ N) from (``start``, the smallest measured sideband power):
    returns (depth in m, noise power N, steps, optimistix result code)."""
    import optimistix as optx

    c = measured.shape[1] // 2
    p0 = jnp.array([start * 1e3, jnp.log10(jnp.min(jnp.delete(measured, c, axis=1)))])
    sol = optx.least_squares(residual_fn(measured, f), optx.LevenbergMarquardt(rtol=1e-6, atol=1e-6), p0,
                             max_steps=max_steps, throw=False)
    return float(sol.value[0]) * 1e-3, float(10 ** sol.value[1]), int(sol.stats["num_steps"]), int(sol.result._value)


def check_gradient(measured, f, depth: float, h: float = 1e-5):
    """(back-propagated, central finite difference) derivative of the loss ½|r|² w.r.t. the depth in mm at ``depth``
    (m), with N at the smallest measured sideband power; ``h`` in m."""
    r = residual_fn(measured, f)
    c = measured.shape[1] // 2
    log_n = jnp.log10(jnp.min(jnp.delete(measured, c, axis=1)))
    loss = lambda d_mm: 0.5 * jnp.sum(r(jnp.stack([d_mm, log_n])) ** 2)
    rev = float(jax.jit(jax.grad(loss))(depth * 1e3))
    fd = float((jax.jit(loss)((depth + h) * 1e3) - jax.jit(loss)((depth - h) * 1e3)) / (2 * h * 1e3))
    return rev, fd


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--depth", type=float, default=1.7e-3, help="true crack depth, m")
    p.add_argument("--start", type=float, default=0.8e-3, help="initial guess, m")
    p.add_argument("--rpm", type=float, default=3000.0)
    a = p.parse_args(argv)
    measured = jax.jit(layer(a.rpm, snr_db=30.0, seed=7))(a.depth)
    f = layer(a.rpm)
    rev, fd = check_gradient(measured, f, a.start)
    print(f"d loss / d depth (1/mm) at {a.start * 1e3:.2f} mm: back-propagated {rev:.6e}, finite difference {fd:.6e}")
    depth, noise, steps, result = recover(measured, f, a.start)
    print(f"true depth {a.depth * 1e3:.3f} mm, start {a.start * 1e3:.3f} mm → recovered {depth * 1e3:.3f} mm "
          f"({100 * (depth / a.depth - 1):+.2f} %) in {steps} Levenberg–Marquardt steps (result {result})")
    return {"depth": depth, "noise": noise, "steps": steps, "result": result, "gradients": (rev, fd)}


if __name__ == "__main__":
    main()
