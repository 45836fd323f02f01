"""One jitted, vmapped, device-sharded batch of sweep cases: model → response → TSA → order spectrum → indicators.

Every case of a sweep shares one model structure: the template carries every fault kind of the sweep at zero
severity (zero severity is the healthy tooth bit for bit), and a case sets its own kind's severity. Each severity
key enters its fault's leaves linearly (a depth, a length, an amplitude; checked when the template is built), so
the case's fault is f(0) + s·∂f/∂s with traced s. Kind, severity, speed and torque are therefore data, and any mix of
cases is one batch of one compiled function. Speed changes the tooth-engagement times, so each case brings its own
jump-aligned step grid (NumPy, outside jit; cached per speed).
"""

from __future__ import annotations

import dataclasses
import math
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import signals
from .._members import MEMBERS
from ..errors import CaseError
from ._spec import SweepSpec

SHAFTS = MEMBERS  # one TSA per member's shaft
PASSBAND = 0.42  # the acquisition filter is flat to this fraction of the sample rate
HARMONICS = 3  # mesh harmonics in the sideband table
SIDEBANDS = 3  # sideband orders ±1 … ±3 per harmonic
INDICATORS = ("rms", "peak", "crest_factor", "kurtosis", "fm0", "fm4", "na4", "nb4", "m6a", "m8a", "energy_ratio",
              "sideband_level_factor", "sideband_level")


def _fault_leaves(fault):
    return jax.tree_util.tree_leaves(eqx.filter(fault, eqx.is_array))


class SweepModel:
    """The template model of a sweep and the map (severities, speed, torque) → the case's model (traceable)."""

    def __init__(self, spec: SweepSpec):
        from ..case import build_mesh, build_model, faults_from_case, load_case

        case = load_case(spec.case_path) if spec.case_path is not None else None
        if case is None:
            from ..case import example_case_path

            case = load_case(example_case_path())
        self.pair = case.pair
        self.kind_names = tuple(k.name for k in spec.kinds)
        deltas, tables = [], []
        for i, k in enumerate(spec.kinds):
            if k.fault is None:
                deltas.append(None)
                continue
            where = f"kind[{i}].fault"
            if k.severity in ("kind", "member", "tooth", "shape", "source"):
                raise CaseError(f"kind[{i}].severity: {k.severity!r} is not a continuous key")
            top = max(abs(v) for v in k.levels) or 1.0

            def make(s, k=k, where=where):
                try:
                    return faults_from_case([{**k.fault, k.severity: s}], case.pair).in_case_order()[0]
                except CaseError as e:
                    msg = str(e).replace("fault[0]", where)
                    raise CaseError(f"{msg} (at {k.severity} = {s:g})") from None

            f0, f1, fh = make(0.0), make(top), make(top / 2)
            l0, l1, lh = _fault_leaves(f0), _fault_leaves(f1), _fault_leaves(fh)
            d = [(b - a) / top for a, b in zip(l0, l1)]
            if not any(np.any(np.asarray(x) != 0) for x in d):
                raise CaseError(f"kind[{i}].severity: {k.severity!r} does not change the {k.fault.get('kind')} fault")
            for a, dd, h in zip(l0, d, lh):
                if not np.allclose(np.asarray(a) + np.asarray(dd) * top / 2, np.asarray(h), rtol=1e-12, atol=1e-15):
                    raise CaseError(f"kind[{i}].severity: {k.severity!r} does not enter the fault model linearly; "
                                    "sweep a key that does (a depth, a length, an amplitude)")
            tables.append({**k.fault, k.severity: 0.0})
            deltas.append((len(tables) - 1, d))
        case0 = dataclasses.replace(case, faults=list(case.faults) + tables)
        mesh0, faults0 = build_mesh(case0)
        op = dict(case0.operating)
        op.setdefault("pinion_speed_rpm", spec.speed_rpm[0])
        op.setdefault("pinion_torque", spec.torque[0])
        case0 = dataclasses.replace(case0, operating=op)
        self.model = build_model(case0, mesh0, faults0)
        n_base = len(case.faults)
        self.slots = []  # where each kind's fault sits: (stiffness faults | gear errors, index, ∂leaves/∂s)
        for dk in deltas:
            if dk is None:
                self.slots.append(None)
                continue
            j, d = dk
            group, g = faults0.order[n_base + j]
            f = getattr(faults0, group)[g]
            if group == "gear_errors":
                self.slots.append(("error", _index_of(self.model.mesh.errors, f), d))
            else:
                self.slots.append(("stiffness", _index_of(mesh0.faults, f), d))
        self.mesh0 = mesh0
        self.base_radius = float(case.pair.base_radius[0])
        self.teeth = tuple(int(z) for z in case.pair.teeth)

    def case_model(self, severities, speed, torque):
        """The model of one case: ``severities`` (n_kinds,) SI, ``speed`` rad/s, ``torque`` N m (all traceable)."""
        from ..stiffness import tabulate

        def shifted(fault, s, d):
            arrays, rest = eqx.partition(fault, eqx.is_array)
            leaves, tree = jax.tree_util.tree_flatten(arrays)
            return eqx.combine(jax.tree_util.tree_unflatten(tree, [a + s * dd for a, dd in zip(leaves, d)]), rest)

        faults = list(self.mesh0.faults)
        errors = list(self.model.mesh.errors)
        for i, slot in enumerate(self.slots):
            if slot is None:
                continue
            where, j, d = slot
            if where == "stiffness":
                faults[j] = shifted(faults[j], severities[i], d)
            else:
                errors[j] = shifted(errors[j], severities[i], d)
        mesh = eqx.tree_at(lambda m: m.faults, self.mesh0, tuple(faults))
        if mesh.load is not None:
            mesh = eqx.tree_at(lambda m: m.load, mesh, torque / self.base_radius)
        model = eqx.tree_at(lambda m: (m.mesh.stiffness, m.mesh.errors, m.speed, m.load), self.model,
                            (tabulate(mesh), tuple(errors), jnp.asarray(speed, float),
                             jnp.asarray(torque / self.base_radius, float)))
        return model


def _index_of(items, f):
    for j, g in enumerate(items):
        if g is f:
            return j
    raise RuntimeError("sweep: a fault of the template was not found in its model")


class BatchRunner:
    """Runs batches of a sweep's cases: one compiled function (per process), inputs sharded over the local devices.

    ``run(indices)`` → (outputs dict of NumPy arrays with the case axis first, timing dict). The solver time is the
    compiled call; the rest (grids, transfer) is reported separately, so a benchmark can show where time goes."""

    def __init__(self, spec: SweepSpec):
        self.spec = spec
        self.sm = SweepModel(spec)
        self.cases = spec.cases()
        z1, z2 = self.sm.teeth
        self.n = int(round(spec.duration * spec.sample_rate))
        fp_max = max(spec.speed_rpm) / 60.0
        fp_min = min(spec.speed_rpm) / 60.0
        slowest = fp_min * z1 / z2
        if (self.n - 1) / spec.sample_rate * slowest < 3:
            raise CaseError(f"sweep.duration: {spec.duration:g} s holds "
                            f"{(self.n - 1) / spec.sample_rate * slowest:.2f} revolutions of the gear "
                            f"at {min(spec.speed_rpm):g} rpm; the TSA needs at least 3 "
                            f"(duration >= {3 / slowest + 1 / spec.sample_rate:.4g} s)")
        if spec.sample_rate <= 2 * fp_max * z1:
            raise CaseError(f"sweep.sample_rate: must exceed twice the mesh frequency ({2 * fp_max * z1:g} Hz)")
        self.R = spec.oversampling if spec.oversampling != "auto" else self.auto_oversampling()
        if spec.steps_per_sample == "auto":
            self.steps = 1
        elif spec.steps_per_sample % self.R:
            raise CaseError(f"sweep.steps_per_sample: must be a multiple of the oversampling ({self.R}), "
                            f"got {spec.steps_per_sample}")
        else:
            self.steps = spec.steps_per_sample // self.R
        known = self._channels()
        if spec.channel not in known:
            raise CaseError(f"sweep.channel: unknown channel {spec.channel!r}; known: {', '.join(sorted(known))}")
        # the acquisition chain (jgear.signals.AcquisitionPlan: the one code path of simulate, sweep and demo)
        self.plan = signals.AcquisitionPlan(self.sm.model, spec.duration, spec.sample_rate, spec.transient,
                                            channels=(spec.channel,), factor=self.R, steps_per_sample=self.steps,
                                            where="sweep.")
        (_, self.source, _), = self.plan.sources
        self.filt, = self.plan.filters.values()
        self.n_int, self.t0 = self.plan.n_int, self.plan.t0
        self.max_revs = tuple(int(math.floor(spec.duration * fp_max * zr)) + 1 for zr in (1.0, z1 / z2))
        # samples per revolution: the power of two at or above the record's own rate at the slowest speed (the TSA
        # then only upsamples, by band-limited interpolation)
        shaft_min = (fp_min, fp_min * z1 / z2)
        self.spr = tuple(int(2 ** math.ceil(math.log2(spec.sample_rate / f))) for f in shaft_min)
        self.max_order = {sh: min(spr // 2, (HARMONICS + 1) * z + SIDEBANDS)
                          for sh, spr, z in zip(SHAFTS, self.spr, (z1, z2))}
        self.devices = jax.local_devices()
        self.batch = spec.batch_size
        self._fn = None
        self._grids: dict[float, object] = {}
        self._width = max(self.grid(v).width for v in (min(spec.speed_rpm), max(spec.speed_rpm))) + 1

    def auto_oversampling(self) -> int:
        """The smallest power of two R >= 2 with R × sample_rate >= 4 × the highest natural frequency of the model
        (at the mean mesh stiffness). The solution's content above the internal Nyquist frequency R·fs/2 folds onto
        the record before the anti-alias filter can remove it; at R·fs = 25.6 kHz the 23/84 pair (highest mode
        13 kHz) folded the 26th mesh harmonic onto pinion order 25 at 2465 rpm (a healthy sideband level of 0.055
        instead of 0.0007)."""
        return signals.oversampling_factor(self.sm.model, self.spec.sample_rate, fold_margin=None)

    def _channels(self):
        return jax.eval_shape(lambda m: m.channels(jnp.zeros(1), m.initial_state()[None]), self.sm.model)  # shapes only

    def grid(self, rpm: float):
        """The jump-aligned step grid of a case at ``rpm`` (cached per speed)."""
        if rpm not in self._grids:
            if len(self._grids) > 64:  # a Latin hypercube has a speed per case: keep a few
                self._grids.pop(next(iter(self._grids)))
            self._grids[rpm] = self.plan.grid(self.sm.model, rpm * 2 * math.pi / 60)
        return self._grids[rpm]

    def case_function(self, solver=None):
        """The per-case function ``one(kind, severity, rpm, torque, index, grid) -> outputs dict`` that the sweep
        vmaps: model → solve → acquisition chain (decimation, sensor noise seeded by ``index``) → TSA per shaft →
        order spectra, indicators, sidebands. It is differentiable in ``severity``, ``rpm`` and ``torque`` (a
        differentiable layer: ``jax.grad`` of a loss on its outputs reaches the fault size). ``solver``: a diffrax
        solver (default Dopri8); forward-mode derivatives (``jax.jvp``, ``jax.jacfwd``) need one whose stage loop
        supports them, e.g. ``diffrax.Dopri8(scan_kind="bounded")``."""
        spec, sm, n_kinds = self.spec, self.sm, len(self.spec.kinds)
        z1, z2 = sm.teeth
        key0 = jax.random.key(spec.seed)

        def one(kind, severity, rpm, torque, index, grid):
            sev = jnp.where(jnp.arange(n_kinds) == kind, severity, 0.0)
            speed = rpm * (2 * jnp.pi / 60)
            model = sm.case_model(sev, speed, torque)
            r = self.plan.run(model, grid, solver=solver, throw=False)  # the acquisition chain
            x = r.channels[spec.channel]
            x = x - x.mean()
            if math.isfinite(spec.noise_snr_db):
                sigma = signals.rms(x) * 10 ** (-spec.noise_snr_db / 20)
                x = x + sigma * jax.random.normal(jax.random.fold_in(key0, index), x.shape)
            out = {"solver_result": r.result}
            f_p = speed / (2 * jnp.pi)
            for shaft, shaft_hz, z, max_revs, spr in zip(SHAFTS, (f_p, f_p * z1 / z2), (z1, z2), self.max_revs,
                                                          self.spr):
                n_revs = jnp.floor((self.n - 1) * shaft_hz / spec.sample_rate).astype(int)
                tsa = signals.time_synchronous_average(x, spec.sample_rate, shaft_hz, spr, n_revs, max_revs=max_revs)
                # keep the orders inside the acquisition filter's flat band (above it: interpolation images)
                orders = jnp.arange(spr // 2 + 1)
                spec_c = jnp.where(orders * shaft_hz <= PASSBAND * spec.sample_rate, jnp.fft.rfft(tsa), 0.0)
                tsa = jnp.fft.irfft(spec_c, n=spr)
                amp = jnp.abs(spec_c) * 2 / spr
                ind = signals.indicators(tsa, z)
                h = jnp.arange(1, HARMONICS + 1)[:, None] * z + jnp.arange(-SIDEBANDS, SIDEBANDS + 1)[None, :]
                out[f"tsa_{shaft}"] = tsa
                out[f"order_spectrum_{shaft}"] = amp[: self.max_order[shaft] + 1]
                out[f"indicators_{shaft}"] = jnp.stack([ind[k] for k in INDICATORS])
                out[f"sidebands_{shaft}"] = amp[h]
            return out

        return one

    def _compiled(self):
        if self._fn is None:
            batched = jax.vmap(self.case_function())
            if len(self.devices) > 1:
                from jax.sharding import Mesh, NamedSharding, PartitionSpec

                sh = NamedSharding(Mesh(np.array(self.devices), ("batch",)), PartitionSpec("batch"))
                self._fn = jax.jit(batched, in_shardings=sh, out_shardings=sh)
            else:
                self._fn = jax.jit(batched)
        return self._fn

    def padded_size(self) -> int:
        d = len(self.devices)
        return -(-self.batch // d) * d

    def run(self, indices: np.ndarray) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        from ..dynamics import stack_grids

        t0 = time.perf_counter()
        indices = np.asarray(indices, dtype=int)
        size = self.padded_size()
        idx = np.concatenate([indices, np.repeat(indices[-1:], size - indices.size)])
        c = self.cases
        grids = [self.grid(float(c["speed_rpm"][i])) for i in idx]
        grid = stack_grids(grids)
        self._width = max(self._width, grid.width)  # wider than estimated: one more compile
        grid = grid.padded(self._width)
        args = (jnp.asarray(c["kind"][idx]), jnp.asarray(c["severity"][idx]), jnp.asarray(c["speed_rpm"][idx]),
                jnp.asarray(c["torque"][idx]), jnp.asarray(idx), grid)
        t1 = time.perf_counter()
        out = self._compiled()(*args)
        out = jax.tree_util.tree_map(lambda a: np.asarray(a)[: indices.size], jax.device_get(out))
        t2 = time.perf_counter()
        return out, {"prepare": t1 - t0, "solve": t2 - t1}

