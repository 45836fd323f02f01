"""The acquisition chain of a simulated record: an oversampled converter with a linear-phase decimation filter.

A real record is band-limited below its Nyquist frequency by the anti-alias filter (design.md). A simulated channel
sampled directly is not: the mesh stiffness jumps at tooth engagement, so accelerations and forces jump too, their
spectra fall only as 1/f, and every mesh harmonic above Nyquist folds onto a non-mesh order (with 51.2 kHz and a
40 Hz pinion, harmonic 47 of a 23-tooth mesh lands on order 1280 − 1081 = 199). Those folded tones are deterministic
and shaft-synchronous: they survive time-synchronous averaging and ruin the difference signal (a healthy FM4 of ~30
instead of 3). Here the model is sampled at ``factor`` × the output rate, filtered by a linear-phase FIR that is flat
to ``passband`` and stops from ``stopband`` (fractions of the output rate), and decimated. For an acceleration the
filter also differentiates twice the sampled displacement, which is C¹ (its spectrum falls as 1/f³): what still
folds is far below the mesh fundamental (a directly sampled acceleration folds at ~−30 dB, a differentiated velocity
at ~−40 dB: both enough to make a healthy FM4 meaningless).
"""

from __future__ import annotations

import jax as _jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float


def decimation_filter(output_rate: float, factor: int = 2, derivative: int = 0, taps: int = 383,
                      passband: float = 0.42, stopband: float = 0.5, beta: float = 10.0) -> np.ndarray:
    """FIR taps (odd length) at the input rate factor·output_rate: the band-limited ``derivative``-th derivative
    (d/dt)^n with a raised-cosine edge from ``passband`` to ``stopband`` × output_rate, by frequency sampling on a
    fine grid and a Kaiser window (defaults: flat to 4e-8 in the passband, a sine's derivative to 5e-9). Units: the
    output of a derivative is in x's units per second^n."""
    if taps % 2 == 0:
        raise ValueError(f"decimation_filter.taps: must be odd (linear phase, integer delay), got {taps}")
    rate = factor * output_rate
    n_fft = 1 << 16
    f = np.fft.rfftfreq(n_fft, 1.0 / rate)
    lo, hi = passband * output_rate, stopband * output_rate
    edge = np.clip((f - lo) / (hi - lo), 0.0, 1.0)
    amp = 0.5 * (1 + np.cos(np.pi * edge))
    resp = amp * (2j * np.pi * f) ** derivative
    h = np.fft.irfft(resp, n=n_fft)  # zero-phase impulse response, centred on sample 0
    half = taps // 2
    h = np.concatenate([h[-half:], h[: half + 1]]) * np.kaiser(taps, beta)
    return h


def decimate(x: Float[ArrayLike, "... n"], filt: np.ndarray, factor: int) -> Float[Array, "... m"]:
    """Filter by ``filt`` (its 'valid' part only: no edge effects) and keep every ``factor``-th sample. Output sample
    k sits at input sample factor·k + (len(filt) − 1)/2. One strided convolution: only the kept outputs are computed
    (the same sums as ``jnp.convolve(x, filt, "valid")[::factor]``)."""
    x = jnp.asarray(x, dtype=float)
    h = jnp.asarray(filt, dtype=float)
    lhs = x.reshape(-1, 1, x.shape[-1])
    y = _jax.lax.conv_general_dilated(lhs, h[::-1].reshape(1, 1, -1), window_strides=(int(factor),), padding="VALID",
                                      precision=_jax.lax.Precision.HIGHEST)
    return y.reshape(x.shape[:-1] + (-1,))


def acquisition_filter(output_rate: float, factor: int = 2, derivative: int = 0) -> np.ndarray:
    """The decimation filter jgear's sweeps use: for a value or a first derivative 383 Kaiser-windowed taps (flat to
    4e-8, a sine's derivative to 5e-9); for a second derivative 511 unwindowed taps (a window's smoothing adds a
    constant to −ω²: with none, a sine's second derivative is right to 2e-4 at 920 Hz, 5e-6 at 15 kHz, and the
    stopband from 0.58 of the output rate is ~100 dB down)."""
    if derivative == 2:
        return decimation_filter(output_rate, factor, 2, taps=511, beta=0.0)
    return decimation_filter(output_rate, factor, derivative)


# ---- the acquisition chain of a simulated record: one code path for simulate, the sweep and the demo -------------

PASSBAND = 0.42  # the filters are flat to this fraction of the output rate (decimation_filter's default)
STOPBAND = 0.5  # … and stop from this one


FOLD_MARGIN = 10.0  # what folds into the flat band comes from at least this many times the highest mode


# XLA options of the record's programs. XLA:CPU's LLVM IR emitters instead of its newer fusion emitters: the same
# kernels' arithmetic, compiled in about half the time (measured on the record's solve and chain; the solve's loop
# runs as fast); a program that runs once on small data also at the lowest backend optimisation level (the table of
# the example pair then compiles in a fifth of the default time). Options this XLA does not know are dropped
# (compile_with).
FAST_COMPILE = {"xla_cpu_use_fusion_emitters": False}
ONE_SHOT = {**FAST_COMPILE, "xla_backend_optimization_level": 0}


def compile_with(lowered, options: dict):
    """``lowered.compile(options)``, without the options this XLA does not have (an error names them)."""
    options = dict(options)
    while True:
        try:
            return lowered.compile(options) if options else lowered.compile()
        except Exception as e:
            unknown = [k for k in options if k in str(e) and "compile option" in str(e)]
            if not unknown:
                raise
            for k in unknown:
                del options[k]


def run_once(fn, *args):
    """``eqx.filter_jit(fn)(*args)`` for a program that runs once on small data (a table, an equilibrium, a
    Jacobian), compiled with :data:`ONE_SHOT` (a fifth of the default compile time; IEEE arithmetic either way:
    results equal to rounding, ~1e-16 of the table's values). Under a trace (jit, vmap, grad) it is ``fn(*args)``."""
    import equinox as eqx

    if any(isinstance(x, _jax.core.Tracer) for x in _jax.tree_util.tree_leaves(args)):
        return fn(*args)
    return compile_with(eqx.filter_jit(fn).lower(*args), ONE_SHOT)(*args)


def run_once_then(first, args, build, second):
    """``x = first(*args)``, ``b = build(x)`` (Python: assembles a pytree of x), then ``second(b)``: two one-shot
    programs (:func:`run_once`) compiled at the same time: the first's in a second thread (XLA compiles without
    holding Python's lock) while this one runs ``build`` on placeholders of x's shapes (its imports and its errors
    come then, before any result) and compiles the second. Returns (b, second(b)). Should ``build`` give another
    structure for the real x, the second program is compiled again for it."""
    import threading

    import equinox as eqx

    lowered = eqx.filter_jit(first).lower(*args)
    done: dict = {}

    def compile_first():
        try:
            done["first"] = compile_with(lowered, ONE_SHOT)
        except BaseException as e:  # re-raised below
            done["error"] = e

    worker = threading.Thread(target=compile_first, name="jgear-compile-first", daemon=True)
    worker.start()
    try:
        shapes = lowered.postprocess(lowered.lowered.out_info)
        placeholder = _jax.tree_util.tree_map(
            lambda s: np.zeros(s.shape, s.dtype) if isinstance(s, _jax.ShapeDtypeStruct) else s, shapes)
        planned = build(placeholder)
        try:
            compiled_second = compile_with(eqx.filter_jit(second).lower(planned), ONE_SHOT)
        except Exception:  # compiled again below for the real model, where the error shows
            compiled_second = None
    finally:
        worker.join()
    if "error" in done:
        raise done["error"]
    b = build(done["first"](*args))
    if compiled_second is not None and _same_static(planned, b):
        try:
            return b, compiled_second(b)
        except (TypeError, ValueError):  # the real arrays' types differ from the placeholders' (weak types)
            pass
    return b, run_once(second, b)


def _same_static(a, b) -> bool:
    """Whether two pytrees have the same structure and the same non-array leaves (what a compiled program bakes in)."""
    import equinox as eqx

    sa, sb = eqx.filter(a, eqx.is_array, inverse=True), eqx.filter(b, eqx.is_array, inverse=True)
    return _jax.tree_util.tree_structure(a) == _jax.tree_util.tree_structure(b) and bool(eqx.tree_equal(sa, sb))


def highest_natural_frequency(state_matrix, rigid_tol: float = 1e-6) -> float:
    """The highest damped natural frequency (Hz) of a linearised model's state matrix A (the rule of
    :func:`jgear.dynamics.natural_frequencies`: eigenvalues −ζω ± iω_d, rigid-body modes dropped)."""
    lam = np.linalg.eig(np.asarray(state_matrix))[0]
    scale = np.max(np.abs(lam))
    keep = (lam.imag > rigid_tol * scale) & (np.abs(lam) > rigid_tol * scale)
    return float(np.max(lam.imag[keep]) / (2 * np.pi))


def _record_setup(model):
    """(prepared model, static equilibrium, state matrix at the mean stiffness): :func:`prepare_record`'s program."""
    from ..dynamics import linearised
    from ..dynamics._mesh_interface import prepare

    prepared = prepare(model)
    return prepared, prepared.initial_state(), linearised(prepared)[0]


def prepare_record(model):
    """What the record of a concrete ``model`` needs before its solve, from one program (:func:`run_once`):
    (the model with the mean stiffness of its meshes cached (``jgear.dynamics`` ``prepare``: the solve would
    compute it again), its initial state (the static equilibrium), its highest natural frequency in Hz (for
    :func:`oversampling_factor`'s ``f_max``)). The solve's program then holds neither the mean nor the equilibrium."""
    prepared, y0, a = run_once(_record_setup, model)
    return prepared, y0, highest_natural_frequency(a)


def tabulate_and_prepare(mesh, build):
    """:func:`prepare_record` of the model ``build(table)`` of the mesh stiffness ``mesh`` (``build``: Python that
    assembles the model from its table, e.g. ``jgear.case.build_model(..., table=table)``): the tabulation's program
    and the preparation's compiled at the same time (:func:`run_once_then`). Returns (model, y0, f_max) as
    :func:`prepare_record` does."""
    from ..stiffness import tabulate

    _, (prepared, y0, a) = run_once_then(tabulate, (mesh,), build, _record_setup)
    return prepared, y0, highest_natural_frequency(a)


def oversampling_factor(model, sample_rate: float, fold_margin: float | None = FOLD_MARGIN,
                        f_max: float | None = None) -> int:
    """The oversampling R of a simulated record at ``sample_rate`` for ``model`` (concrete; its highest natural
    frequency f_max linearised at the mean mesh stiffness): the smallest integer R >= 2 with

    1. R × fs >= 4 f_max: the internal Nyquist frequency at least twice the highest mode, and R a power of two (the
       sweep's rule, ``fold_margin=None``: at R·fs = 25.6 kHz the 23/84 pair, highest mode 13 kHz, folded the 26th
       mesh harmonic onto pinion order 25 at 2465 rpm, a healthy sideband level of 0.055 instead of 0.0007);
    2. (R − 0.42) × fs >= ``fold_margin`` × f_max: what the internal sampling folds into the filter's flat band
       (up to 0.42 fs) comes from at least ``fold_margin`` × f_max, where the displacement the filter differentiates
       has fallen as 1/f³ (the stiffness jumps make it C¹) by 60 dB at the default 10 — the filter then multiplies
       it by (f_folded / f)² on top. With the sweep's rule alone the 23/84 pair at 51.2 kHz (R = 2) shows mesh
       harmonic 141 folded onto 21.3 kHz at −54 dB of the strongest mesh line; R = 3 puts it at −67 dB, R = 4 at
       −76 dB. Any integer R then (not only powers of two): the filter and the decimation take any.

    ``f_max``: the highest natural frequency if known (:func:`prepare_record`), else computed here."""
    import math

    if f_max is None:
        from ..dynamics import natural_frequencies

        f_max = float(np.max(natural_frequencies(model).frequencies))
    r = max(2, int(2 ** math.ceil(math.log2(4.0 * f_max / sample_rate))))
    if fold_margin is not None:
        r = max(r, int(math.ceil(fold_margin * f_max / sample_rate + PASSBAND - 1e-12)))
    return r


def channel_sources(channels, known) -> tuple[tuple[str, str, int], ...]:
    """(channel, source, derivative) for each of ``channels``: the smoothest state the channel derives from among
    the ``known`` channels (``x_acceleration`` ← ``x_displacement`` twice differentiated by the filter, else ←
    ``x_velocity`` once; ``x_velocity`` ← ``x_displacement`` once), else the channel itself."""
    known = set(known)
    out = []
    for c in channels:
        src, d = c, 0
        candidates = ((2, "_displacement"), (1, "_velocity")) if c.endswith("_acceleration") else \
            ((1, "_displacement"),) if c.endswith("_velocity") else ()
        stem = c.rsplit("_", 1)[0]
        for dd, suffix in candidates:
            if stem + suffix in known:
                src, d = stem + suffix, dd
                break
        out.append((c, src, d))
    return tuple(out)


class Acquired:
    """What :meth:`AcquisitionPlan.run` returns (a pytree: it passes through jit and vmap): ``time`` (s, the
    simulation's own time, at which the nominal pinion angle is Ω t: the phase reference of ``jgear diagnose``),
    ``channels`` (name → values at the output rate), the solver's ``result`` code and its number of ``steps``."""

    def __init__(self, time, channels, result, steps):
        self.time, self.channels, self.result, self.steps = time, channels, result, steps

    @property
    def ok(self):
        return self.result == 0


_jax.tree_util.register_pytree_node(Acquired, lambda a: ((a.time, a.channels, a.result, a.steps), None),
                                    lambda _, c: Acquired(*c))


class AcquisitionPlan:
    """The acquisition chain of a simulated record, fixed before any solve (concrete numbers only, so that the part
    that runs — :meth:`run` — works under jit and vmap).

    The model is solved on the jump-aligned step grid (``steps_per_sample`` fixed Dopri8 steps per internal sample
    interval plus the stiffness jumps) at ``factor`` × ``sample_rate``, from its static equilibrium at t = 0; each
    channel is filtered by :func:`acquisition_filter` from the smoothest state it derives from
    (:func:`channel_sources`) and decimated (:func:`decimate`, linear phase: no delay). The first output sample lies
    at t = ``transient``; the simulation starts the longest filter's half length before it, so ``transient`` must be
    at least :attr:`min_transient`. ``raw=True``: no filter, the model's channels sampled at ``sample_rate`` (the
    states as they are; with ``factor`` × ``steps_per_sample`` steps per sample, the same steps as the filtered
    record). Use :func:`acquire` for one concrete model; a batch (the sweep) builds the plan once, a
    :meth:`grid` per speed outside jit, and vmaps :meth:`run`."""

    def __init__(self, model, duration: float, sample_rate: float = 51200.0, transient: float | None = None,
                 channels=None, factor: int | None = None, raw: bool = False, steps_per_sample: int = 1,
                 where: str = "acquire."):
        import math

        import jax.numpy as jnp

        from ..errors import JGearError

        if not (isinstance(sample_rate, (int, float)) and math.isfinite(sample_rate) and sample_rate > 0):
            raise JGearError(f"{where}sample_rate: must be a finite number > 0, got {sample_rate!r}")
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
            raise JGearError(f"{where}duration: must be a finite number > 0, got {duration!r}")
        n = int(round(duration * sample_rate))
        if n < 2:
            raise JGearError(f"{where}duration: must cover at least 2 samples at {sample_rate:g} Hz, got "
                             f"{duration!r} s")
        if isinstance(steps_per_sample, bool) or not isinstance(steps_per_sample, int) or steps_per_sample < 1:
            raise JGearError(f"{where}steps_per_sample: must be an integer >= 1, got {steps_per_sample!r}")
        if factor is None:
            factor = oversampling_factor(model, sample_rate)
        if isinstance(factor, bool) or not isinstance(factor, (int, np.integer)) or factor < 1:
            raise JGearError(f"{where}factor: must be an integer >= 1, got {factor!r}")
        # shapes only, the initial state included (evaluated eagerly, its many small operations cost seconds); a
        # model whose mesh is a function of time with its mean cached has the channels of its constant-stiffness
        # twin, whose trace holds no table look-up
        from ..dynamics._fixed_grid import samples_mesh_in_time

        names_of = model.at_mean_stiffness() if samples_mesh_in_time(model) else model
        known = _jax.eval_shape(lambda m: m.channels(jnp.zeros(1), m.initial_state()[None]), names_of)
        channels = tuple(sorted(known)) if channels is None else tuple(channels)
        unknown = [c for c in channels if c not in known]
        if unknown:
            raise JGearError(f"{where}channels: unknown channel {unknown[0]!r}; known: {', '.join(sorted(known))}")
        self.sample_rate, self.n, self.factor, self.raw = float(sample_rate), n, int(factor), bool(raw)
        self.steps_per_sample, self.channels = int(steps_per_sample), channels
        if raw:
            self.sources = tuple((c, c, 0) for c in channels)
            self.filters = {}
            self.half = 0
            self.n_int = n
            self.rate = self.sample_rate
            self.steps = self.factor * self.steps_per_sample  # solver steps per output sample interval
        else:
            self.sources = channel_sources(channels, known)
            derivatives = sorted({s[2] for s in self.sources})
            self.filters = {d: acquisition_filter(self.sample_rate, self.factor, d) for d in derivatives}
            self.half = max(f.size for f in self.filters.values()) // 2
            self.n_int = self.factor * (n - 1) + 2 * self.half + 1
            self.rate = self.factor * self.sample_rate
            self.steps = self.steps_per_sample
        self.min_transient = self.half / self.rate
        if transient is None:
            transient = self.min_transient
        if not (isinstance(transient, (int, float)) and math.isfinite(transient)) or transient < self.min_transient:
            what = "the anti-alias filter's half length" if self.half else "the start of the simulation"
            got = f"{transient:g}" if isinstance(transient, (int, float)) else repr(transient)
            raise JGearError(f"{where}transient: must be >= {self.min_transient:.4g} s ({what}), got {got}")
        self.transient = float(transient)
        self.t0 = self.transient - self.min_transient  # the first internal sample (the sweep's formula, to the digit)
        if self.t0 < 0:  # rounding only
            self.t0 = 0.0

    # -- what it is ---------------------------------------------------------------------------------------------
    @property
    def t1(self) -> float:
        """The end of the simulated span (one internal sample past the last)."""
        return self.t0 + self.n_int / self.rate

    @property
    def time(self) -> np.ndarray:
        """The output times (s, from the start of the simulation)."""
        return self.transient + np.arange(self.n) / self.sample_rate

    def describe(self, adaptive: bool = False) -> str:
        """One line: what was applied (for a CSV header comment or a log); ``adaptive``: the record was solved by
        :meth:`run` without a grid."""
        fs = self.sample_rate
        per = "sample" if self.raw else "internal sample"
        solver = ("adaptive Dopri8 (rtol 1e-8, told the jumps)" if adaptive else
                  f"Dopri8 on the jump-aligned grid, {self.steps} step(s) per {per}")
        if self.raw:
            return (f"jgear acquisition: raw (no anti-alias filter): the model's channels sampled at {fs:g} Hz, "
                    f"{solver}; first sample at t = {self.transient:.6g} s")
        derived = "; ".join(f"{c} <- {s} ({'d/dt' if d == 1 else 'd2/dt2'})" for c, s, d in self.sources if d) or "none"
        taps = ", ".join(f"{f.size} taps ({['value', 'first derivative', 'second derivative'][d]})"
                         for d, f in self.filters.items())
        return (f"jgear acquisition: oversampling factor {self.factor} (solved at {self.rate:g} Hz, {solver}), "
                f"linear-phase FIR {taps}, flat band to {PASSBAND * fs:g} Hz ({PASSBAND:g} fs), raised-cosine edge "
                f"to the cut-off {STOPBAND * fs:g} Hz ({STOPBAND:g} fs), decimated by {self.factor} to {fs:g} Hz; "
                f"first sample at t = {self.transient:.6g} s; derived in the filter: {derived}")

    def info(self) -> dict:
        """The filter as numbers (a sidecar or a store's attributes)."""
        return {"raw": self.raw, "sample_rate_hz": self.sample_rate, "oversampling": 1 if self.raw else self.factor,
                "solver_steps_per_sample": self.factor * self.steps_per_sample,
                "fir_taps": {d: int(f.size) for d, f in self.filters.items()},
                "flat_band_hz": None if self.raw else PASSBAND * self.sample_rate,
                "cutoff_hz": None if self.raw else STOPBAND * self.sample_rate, "first_sample_s": self.transient}

    # -- the parts that run ---------------------------------------------------------------------------------------
    def jump_times(self, model, speed: float | None = None) -> np.ndarray:
        """The stiffness jumps in the simulated span at the nominal angle Ω t (NumPy, outside jit)."""
        return np.asarray(model.jump_times(self.t1) if speed is None else model.mesh.jump_times(speed, self.t1))

    def grid(self, model, speed: float | None = None):
        """The jump-aligned step grid (NumPy, outside jit) for ``model`` at pinion ``speed`` rad/s (default the
        model's own)."""
        from ..dynamics import aligned_grid

        ts = self.t0 + np.arange(self.n_int) / self.rate
        return aligned_grid(ts, self.rate, self.steps, self.jump_times(model, speed))

    def run(self, model, grid=None, solver=None, throw: bool = True, jump_ts=None, y0=None) -> Acquired:
        """Solve ``model`` on ``grid`` (:meth:`grid`) and apply the chain (traceable: jit, vmap, grad). Without a
        grid: :func:`~jgear.dynamics.simulate`'s adaptive solver (Dopri8, rtol 1e-8), told the jumps ``jump_ts``
        (:meth:`jump_times`) if given: the reference, not the fast path. ``y0``: the initial state if computed
        already (:func:`prepare_record`; default the model's static equilibrium). :meth:`solve` then
        :meth:`chain`; :meth:`compile` compiles them as two programs at once."""
        return self.chain(*self.solve(model, grid, solver, throw, jump_ts, y0))

    def solve(self, model, grid=None, solver=None, throw: bool = True, jump_ts=None, y0=None):
        """The solve of :meth:`run`: (the model as solved, its states at the internal samples, the solver's result
        code, its number of steps)."""
        from ..dynamics._simulate import solve_states
        from ..dynamics._stepping import AdaptiveStepping, GridStepping

        stepping = (GridStepping(grid=grid, solver=solver) if grid is not None
                    else AdaptiveStepping(solver=solver, jump_ts=jump_ts))
        solved, _, ys, result, steps = solve_states(model, self.n_int / self.rate, self.rate, self.t0, stepping,
                                                    throw=throw, y0=y0)
        return solved, ys, result, steps

    def chain(self, model, ys, result, steps) -> Acquired:
        """The acquisition chain of :meth:`run` on the states ``ys`` at the internal samples (:meth:`solve`): the
        sources of the channels, filtered and decimated (or, raw, the channels)."""
        import jax.numpy as jnp

        from ..dynamics._mesh_interface import prepare

        ts = self.t0 + jnp.arange(self.n_int) / self.rate  # the times of the solve's samples (the same operations)
        channels = prepare(model).channels(ts, ys)  # every channel: the unused ones cost nothing once compiled
        if self.raw:
            out = {c: channels[c] for c in self.channels}
        else:
            filtered = {}
            for d, filt in self.filters.items():  # one strided convolution per filter, over all its sources
                names = tuple(dict.fromkeys(s for _, s, dd in self.sources if dd == d))
                skip = self.half - filt.size // 2  # a shorter filter starts later: every output at the same time
                x = jnp.stack([channels[s] for s in names], axis=-2)
                if skip:
                    x = x[..., skip: x.shape[-1] - skip]
                y = decimate(x, filt, self.factor)
                filtered.update({(s, d): y[..., i, :] for i, s in enumerate(names)})
            out = {c: filtered[s, d] for c, s, d in self.sources}
        return Acquired(jnp.asarray(self.time), out, result, steps)

    def compile(self, model, grid=None, solver=None, throw: bool = True, jump_ts=None, y0=None):
        """:meth:`run` for one concrete ``model`` as two compiled programs, :meth:`solve` and :meth:`chain`, compiled
        at the same time: the chain's in a second thread (XLA compiles without holding Python's lock), so on two
        cores its compilation hides behind the solve's compilation and run. Returns a function of no arguments that
        runs both (the solve first, while the chain may still be compiling) and returns what :meth:`run` returns (to
        rounding: the same operations, compiled apart)."""
        import threading

        import equinox as eqx

        args = (model, grid, jump_ts, y0)
        dynamic, static = eqx.partition(args, eqx.is_array)
        solve = _jax.jit(lambda d: (lambda m, g, j, y: self.solve(m, g, solver, throw, j, y)[1:])(
            *eqx.combine(d, static)))
        traced = solve.trace(dynamic)
        states = traced.out_info  # (ys, result, steps): shapes and types, for the chain's compilation
        m_dyn, m_static = eqx.partition(model, eqx.is_array)
        chain = _jax.jit(lambda d, ys, result, steps: self.chain(eqx.combine(d, m_static), ys, result, steps))
        done: dict = {}

        def compile_chain():
            try:
                done["chain"] = compile_with(chain.trace(m_dyn, *states).lower(), FAST_COMPILE)
            except BaseException as e:  # re-raised in the caller's thread
                done["error"] = e

        worker = threading.Thread(target=compile_chain, name="jgear-compile-chain", daemon=True)
        worker.start()
        try:
            compiled = compile_with(traced.lower(), FAST_COMPILE)
        except BaseException:
            worker.join()
            raise

        def run():  # the solve runs while the chain may still compile
            states = compiled(dynamic)
            worker.join()
            if "error" in done:
                raise done["error"]
            return done["chain"](m_dyn, *states)

        return run


def acquire(model, duration: float, sample_rate: float = 51200.0, transient: float | None = None, channels=None,
            factor: int | None = None, raw: bool = False, steps_per_sample: int = 1, solver=None,
            throw: bool = True, adaptive: bool = False, jit: bool = True) -> tuple[Acquired, AcquisitionPlan]:
    """A simulated record as an acquisition system gives it: ``model`` (concrete) solved at ``factor`` × the
    ``sample_rate`` (default :func:`oversampling_factor`) on the jump-aligned grid, each channel anti-alias filtered
    (linear phase) and decimated; see :class:`AcquisitionPlan`. ``transient``: the first output sample's time
    (default and minimum: the filter's half length, 2.5 ms at 51.2 kHz with factor 2). ``adaptive``: diffrax's
    adaptive Dopri8 (rtol 1e-8, told the jumps) instead of the grid: the reference, slower. Returns the record
    and the plan (``plan.describe()`` says what filter was applied). Under jit or vmap over models, build the plan
    and its grid outside and trace :meth:`AcquisitionPlan.run` (as the sweep does)."""
    import equinox as eqx

    plan = AcquisitionPlan(model, duration, sample_rate, transient, channels, factor, raw, steps_per_sample)
    if adaptive:
        fn, arg = (lambda m, j: plan.run(m, None, solver, throw, jump_ts=j)), plan.jump_times(model)
    else:
        fn, arg = (lambda m, g: plan.run(m, g, solver, throw)), plan.grid(model)
    return (eqx.filter_jit(fn) if jit else fn)(model, arg), plan
