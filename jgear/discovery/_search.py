"""The search: calibrate the nuisances, compare, rank the candidates, localise, fit, score on held-out data.

1. Calibration: the mesh damping ratio and an overall mesh-stiffness scale (and the sensor gain, profiled in closed
   form) are fitted to half A of the record with the baseline model: every real model gets them somewhat wrong.
2. Comparison: the calibrated baseline's χ² per order gives the discrepancies (mesh harmonics, sideband families
   per shaft, low shaft orders, the angle of the TSA residual's peak).
3. Ranking: each candidate's linearised signature (its response at ``directions()`` minus the baseline) is
   projected on the residual; the reduction of χ² is its rank score. Tooth candidates are localised by a matched
   filter over the teeth (the tooth is a delay of k/z revolution), the member by the better of the two members.
4. Fitting: the top candidates' parameters and the nuisances are fitted jointly on half A through the solver
   (diffrax), from multi-start points around the linearised estimate: Levenberg–Marquardt with forward-mode
   Jacobians (default), or optax L-BFGS on χ² with reverse-mode gradients.
5. Scoring: χ² of half B (not fitted). gain = (χ²_base − χ²_ext) / χ²_base; a cause is named only when its
   held-out reduction exceeds ``threshold(p)`` = max(10 + 4p, 1.5 % of χ²_base) for p parameters — else ``none``.
"""

from __future__ import annotations

import dataclasses
import math
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax

from ..errors import JGearError
from ..io import stage
from ._candidates import AbstractCandidate, NoCause, default_candidates, with_mesh_faults
from ._compare import SHAFTS, Settings, calibration_failure, measure
from ._model import NUISANCES, Data, build_simulator

_OPT = optax.lbfgs(memory_size=8, linesearch=optax.scale_by_zoom_linesearch(max_linesearch_steps=10))


def _shift(spec, tooth, teeth: int):
    """The spectrum of a response delayed by ``tooth``/``teeth`` of a revolution (tooth k meshes k pitches later)."""
    q = jnp.arange(spec.shape[0])
    return spec * jnp.exp(-2j * jnp.pi * q * tooth / teeth)


class Library(eqx.Module):
    """The candidates that share one simulated period, as one model: each applies its own slice of θ (its zero()
    leaves the model as it is), then the nuisances. Every candidate of a library is then the same compiled function,
    with the others at zero, and the fit of one candidate moves only its slice and the nuisances."""

    candidates: tuple = eqx.field(static=True)
    period: str = eqx.field(static=True)

    @property
    def sizes(self) -> list[int]:
        return [len(c.names) for c in self.candidates]

    def base(self, nu) -> np.ndarray:
        return np.concatenate([c.zero() for c in self.candidates] + [np.asarray(nu, float)])

    def index(self, cand) -> np.ndarray:
        """Positions in θ of ``cand``'s slice and of the nuisances."""
        j = self.candidates.index(cand)
        start = sum(self.sizes[:j])
        total = sum(self.sizes)
        return np.concatenate([np.arange(start, start + self.sizes[j]), total + np.arange(len(NUISANCES))]).astype(int)

    def model(self, sim, theta):
        slices, i = [], 0
        for p in self.sizes:
            slices.append(theta[i:i + p])
            i += p
        faults = sum((c.mesh_faults(sim, u) for c, u in zip(self.candidates, slices)), ())
        model = with_mesh_faults(sim, sim.model, faults)
        for c, u in zip(self.candidates, slices):
            model = c.extend(sim, model, u)
        return sim.nuisance(model, theta[i:])


def _predict(theta, sim, lib, data, tooth):
    """The prediction on the compared orders at the library's full parameter vector θ, and the solver's result code.
    The response is delayed by ``tooth`` pitches of the period's member (a tooth fault sits on tooth 0; the baseline
    is mesh-periodic, so the delay leaves it unchanged). θ always has the library's full length, so one compiled
    function serves every candidate of the library."""
    spec, result = sim.spectrum(lib.model(sim, theta), lib.period)
    spec = _shift(spec, tooth, sim.teeth[SHAFTS.index(lib.period)])
    return data.predict(spec, lib.period), result


# The diagnosis runs its few compiled programs hundreds of times: always compile them with XLA's full optimisation,
# also where XLA_FLAGS lowers the default (the test suite does, to cut its compile time).
OPTIMISED = {"xla_backend_optimization_level": 3}
_BOX_WIDTH = 0.05  # ν units per unit of whitened residual outside the nuisances' box
_prediction = eqx.filter_jit(_predict, compiler_options=OPTIMISED)


def _residual(theta, sim, lib, data, tooth):
    """Whitened residual of half A (real, stacked real/imaginary parts of both shafts), the gain profiled."""
    pred, _ = _predict(theta, sim, lib, data, tooth)
    _, g = data.chi2(pred, "a")
    r = [(data.a[j] - g * pred[j]) / jnp.sqrt(data.weight[j]) for j in range(2)]
    r = jnp.concatenate(r)
    return jnp.concatenate([jnp.real(r), jnp.imag(r)])


def _loss(c, theta, tangents, sim, lib, data, tooth):
    """χ² of half A per compared order at θ + c·T (c: coordinates along the tangent rows T)."""
    pred, _ = _predict(theta + c @ tangents, sim, lib, data, tooth)
    return data.chi2(pred, "a")[0] / data.size


@eqx.filter_jit(compiler_options=OPTIMISED)
def _residual_and_jacobian(theta, tangents, sim, lib, data, tooth):
    """(r, ∂r/∂c) at c = 0 for θ + c·T, by forward-mode differentiation through the solver. T has a fixed number of
    rows per problem (the largest candidate's parameters plus the nuisances; unused rows are zero), so the
    calibration and every candidate of a library share one compiled function."""
    fun = lambda c: (_residual(theta + c @ tangents, sim, lib, data, tooth),) * 2
    jac, r = jax.jacfwd(fun, has_aux=True)(jnp.zeros(tangents.shape[0]))
    return r, jac


@eqx.filter_jit(compiler_options=OPTIMISED)
def _lbfgs_step(c, state, theta, tangents, sim, lib, data, tooth):
    fun = lambda v: _loss(v, theta, tangents, sim, lib, data, tooth)
    value, grad = optax.value_and_grad_from_state(fun)(c, state=state)
    updates, state = _OPT.update(grad, state, c, value=value, grad=grad, value_fn=fun)
    return optax.apply_updates(c, updates), state, value


class Problem:
    """A diagnosis' compiled pieces: the simulator, the data, the libraries per period; evaluation of a candidate."""

    def __init__(self, sim, data, candidates, box=None):
        self.sim, self.data = sim, data
        # (lo, hi) of the nuisances ν in their own coordinates: the fits' soft box (None: unbounded)
        self.box = None if box is None else tuple(np.asarray(b, float) for b in box)
        none = NoCause()
        groups = {"pinion": [none], "gear": []}
        for c in candidates:
            groups[c.period].append(c)
        self.libs = {k: Library(tuple(v), k) for k, v in groups.items() if v}
        self.none = none
        # tangent rows per Jacobian: the largest candidate's parameters and the nuisances (one compile per library)
        self.n_tangents = max(len(c.names) for c in [none, *candidates]) + len(NUISANCES)

    def theta(self, cand, x):
        """The library's full parameter vector with ``cand``'s slice and the nuisances set to x = (u, ν)."""
        lib = self.libs[cand.period]
        p = len(cand.names)
        th = lib.base(np.asarray(x[p:], float))
        th[lib.index(cand)] = np.asarray(x, float)
        return lib, th

    def tangents(self, cand) -> np.ndarray:
        """Unit rows along x = (u, ν) in θ, zero-padded to ``n_tangents`` rows."""
        lib = self.libs[cand.period]
        index = lib.index(cand)
        t = np.zeros((self.n_tangents, sum(lib.sizes) + len(NUISANCES)))
        t[np.arange(index.size), index] = 1.0
        return t

    def predict(self, cand, u, nu, tooth=0):
        lib, theta = self.theta(cand, np.concatenate([np.asarray(u, float), np.asarray(nu, float)]))
        sim = self.sim
        shift = cand.engagement_shift(sim, np.asarray(u, float))
        if shift is not None:  # steps that land on the moved engagements
            i = SHAFTS.index(lib.period)
            grids = list(sim.grids)
            grids[i] = sim.grid(lib.period, shift)
            sim = eqx.tree_at(lambda s: s.grids, sim, tuple(grids))
        pred, result = _prediction(jnp.asarray(theta), sim, lib, self.data, jnp.asarray(float(tooth)))
        return [np.asarray(v) for v in pred], int(result)

    def scores(self, cand, u, nu, tooth=0, gain=None):
        """(χ² of A, gain on A, χ² of B with A's gain, result code)."""
        pred, result = self.predict(cand, u, nu, tooth)
        ca, g = self.data.chi2(tuple(pred), "a", gain)
        cb, _ = self.data.chi2(tuple(pred), "b", g)
        return float(ca), float(g), float(cb), result

    def fit(self, cand, u0, nu0, tooth, steps: int, method: str = "lm", tol: float = 1e-6):
        """Fit (u, ν) from (u₀, ν₀) on half A; returns (u, ν, loss χ²_A / orders, iterations).

        ``method="lm"`` (default): Levenberg–Marquardt on the whitened residuals with the Jacobian from forward-mode
        differentiation through the solver (exact derivatives; a handful of iterations for these few parameters).
        ``method="lbfgs"``: optax L-BFGS with a zoom line search on the χ² and its reverse-mode gradient."""
        if method == "lbfgs":
            return self.fit_lbfgs(cand, u0, nu0, tooth, steps, tol)
        x = np.concatenate([np.asarray(u0, float), np.asarray(nu0, float)])
        r = self.residual(cand, x, tooth)
        jac = self.jacobian(cand, x, tooth, r)
        cost, lam, iters = float(r @ r), 1e-3, 1
        for it in range(steps):
            iters = it + 1
            g, h = jac.T @ r, jac.T @ jac
            d = np.diag(h).copy()
            d[d <= 0] = 1.0
            accepted = False
            while lam <= 1e8:
                step = np.linalg.solve(h + lam * np.diag(d), -g)
                r_new = self.residual(cand, x + step, tooth)
                cost_new = float(r_new @ r_new)
                if math.isfinite(cost_new) and cost_new <= cost:
                    accepted = True
                    break
                lam *= 10.0
            if not accepted:
                break
            done = cost - cost_new <= tol * cost or np.max(np.abs(step)) < 1e-4
            x, r, cost, lam = x + step, r_new, cost_new, max(lam / 10.0, 1e-7)
            if done:
                break
            jac = self.jacobian(cand, x, tooth, r)
        p = len(cand.names)
        return x[:p], x[p:], cost / self.data.size, iters

    def residual(self, cand, x, tooth) -> np.ndarray:
        """The whitened residual of half A at x = (u, ν), the gain profiled (real: real and imaginary parts)."""
        p = len(cand.names)
        pred, result = self.predict(cand, x[:p], x[p:], tooth)
        if result != 0:
            return np.full(2 * self.data.size + (0 if self.box is None else len(NUISANCES)), np.inf)
        _, g = self.data.chi2(tuple(pred), "a")
        r = np.concatenate([(np.asarray(self.data.a[j]) - float(g) * pred[j]) / np.sqrt(np.asarray(self.data.weight[j]))
                            for j in range(2)])
        return np.concatenate([r.real, r.imag, *self._penalty(x[p:])[:1]])

    def _penalty(self, nu) -> tuple:
        """(rows, their derivative in ν) of the soft box: (ν − clip(ν, lo, hi)) / 0.05, nothing inside the box.
        Empty when there is no box."""
        if self.box is None:
            return ()
        nu = np.asarray(nu, float)
        lo, hi = self.box
        outside = (nu < lo) | (nu > hi)
        return (nu - np.clip(nu, lo, hi)) / _BOX_WIDTH, np.diag(outside / _BOX_WIDTH)

    def jacobian(self, cand, x, tooth, r=None, h: float = 1e-2) -> np.ndarray:
        """∂r/∂x: forward-mode differentiation through the solver, or forward differences (step h in u) for a
        candidate whose parameters move discontinuities of the model (``cand.smooth`` False: derivatives of a
        fixed-grid solve do not see a moved tooth engagement)."""
        p = len(cand.names)
        if cand.smooth:
            lib, theta = self.theta(cand, x)
            _, jac = _residual_and_jacobian(jnp.asarray(theta), jnp.asarray(self.tangents(cand)), self.sim, lib,
                                            self.data, jnp.asarray(float(tooth)))
            jac = np.asarray(jac)[:, :x.size]
            if self.box is not None:
                rows = np.zeros((len(NUISANCES), x.size))
                rows[:, p:] = self._penalty(x[p:])[1]
                jac = np.concatenate([jac, rows])
            return jac
        r = self.residual(cand, x, tooth) if r is None else r
        cols = []
        for i in range(x.size):
            xi = np.array(x, float)
            xi[i] += h
            cols.append((self.residual(cand, xi, tooth) - r) / h)
        return np.stack(cols, axis=1)

    def fit_lbfgs(self, cand, u0, nu0, tooth, steps: int, tol: float = 1e-7):
        """optax L-BFGS over (u, ν) from (u₀, ν₀); returns (u, ν, loss, iterations)."""
        x0 = np.concatenate([np.asarray(u0, float), np.asarray(nu0, float)])
        lib, theta = self.theta(cand, x0)
        theta, tangents = jnp.asarray(theta), jnp.asarray(self.tangents(cand))
        t = jnp.asarray(float(tooth))
        c = jnp.zeros(self.n_tangents)
        state = _OPT.init(c)
        last, iters = np.inf, 1
        for it in range(steps):
            iters = it + 1
            new, state, v = _lbfgs_step(c, state, theta, tangents, self.sim, lib, self.data, t)
            v = float(v)
            if not np.all(np.isfinite(np.asarray(new))) or not math.isfinite(v):
                break
            c = new
            if abs(last - v) <= tol * max(abs(v), 1e-30):
                break
            last = v
        x = x0 + np.asarray(c)[:x0.size]  # the padded rows are zero tangents: their coordinates never move θ
        p = len(cand.names)
        return x[:p], x[p:], float(eqx.filter_jit(_loss)(c, theta, tangents, self.sim, lib, self.data, t)), iters


@dataclasses.dataclass
class Diagnosis:
    """The result: ``report`` (the design's keys and more), spectra and TSA per shaft for figures."""

    report: dict
    spectra: dict
    tsa: dict
    mesh_orders: dict


def threshold(p: int, chi2_base: float) -> float:
    """The held-out χ² reduction a cause with p parameters must exceed to be named."""
    return max(10.0 + 4.0 * p, 0.015 * chi2_base)


def _linear(resid, cols, w, nonneg):
    """Real least squares of the complex residual on complex columns with weights 1/w: (coefficients, Δχ²)."""
    a = np.concatenate([np.real(cols), np.imag(cols)], axis=1) / np.sqrt(np.concatenate([w, w]))[None, :]
    r = np.concatenate([np.real(resid), np.imag(resid)]) / np.sqrt(np.concatenate([w, w]))
    g = a @ a.T
    if not np.all(np.isfinite(g)) or np.max(np.abs(np.diag(g))) <= 0:
        return np.zeros(cols.shape[0]), 0.0
    c = np.linalg.lstsq(g + 1e-12 * np.max(np.diag(g)) * np.eye(len(g)), a @ r, rcond=None)[0]
    if nonneg is not None:
        c = np.where(np.asarray(nonneg) & (c < 0), 0.0, c)
    fit = c @ a
    return c, float(r @ r - (r - fit) @ (r - fit))


def _projector(cols, w):
    """x ↦ x minus its weighted real least-squares fit by the complex columns ``cols`` (the orthogonal complement)."""
    sw = np.sqrt(np.concatenate([w, w]))
    a = np.concatenate([np.real(cols), np.imag(cols)], axis=1) / sw[None, :]
    q, _ = np.linalg.qr(a.T)

    def project(x):
        flat = np.ndim(x) == 1
        x = np.atleast_2d(x)
        xr = np.concatenate([np.real(x), np.imag(x)], axis=1) / sw[None, :]
        xr = xr - (xr @ q) @ q.T
        xr = xr * sw[None, :]
        n = x.shape[1]
        out = xr[:, :n] + 1j * xr[:, n:]
        return out[0] if flat else out

    return project


def diagnose(case, record, candidates: list[AbstractCandidate] | None = None, settings: Settings | None = None,
             n_fit: int = 3, steps: int = 12, method: str = "lm", progress=None) -> Diagnosis:
    """Diagnose a measured ``record`` (:class:`~jgear.discovery.Record`) against the ``case``'s model."""
    settings = Settings() if settings is None else settings
    candidates = default_candidates() if candidates is None else list(candidates)
    say = progress or stage  # stage lines print inside jgear.io.progress() (the command line), else nothing
    t_start = time.perf_counter()
    rpm = float(case.operating["pinion_speed_rpm"])
    z = tuple(int(v) for v in case.pair.teeth)
    say(f"diagnosing {record.duration:.3g} s of {record.channel} at {rpm:g} rpm: measuring the record")
    features = measure(record.values, record.sample_rate, float(record.time[0]), rpm / 60.0, z, settings)
    data = Data.of(features)
    sim = build_simulator(case, features, record.sample_rate, record.channel, settings)
    say("calibrating the nuisances (damping, stiffness scale, sensor gain) on the mesh harmonics")
    box = sim.nuisance_box(settings.damping_range, settings.stiffness_scale_range)
    prob = Problem(sim, data, candidates, box)
    w = np.concatenate([np.asarray(features.weight[s]) for s in SHAFTS])
    none = prob.none

    # 1. nuisance calibration on the mesh harmonics (a fault's sidebands must not pull the nuisances)
    cal = Problem(sim, data.mesh_only(z), candidates, box)
    _, nu, _, _ = cal.fit(cal.none, np.zeros(0), np.zeros(len(NUISANCES)), 0, steps, method)
    ca0, g0, cb0, res0 = prob.scores(none, np.zeros(0), nu)
    if res0 != 0:
        raise JGearError(f"diagnose: the solver failed on the baseline model (diffrax result {res0})")
    t_cal = time.perf_counter()
    say(f"calibrated: {sim.nuisance_values(nu)}, gain {g0:.4g}; chi2 A {ca0:.1f} B {cb0:.1f}")
    failure = calibration_failure(sim.nuisance_values(nu), float(g0), settings)
    if failure is not None:  # a degenerate baseline: no cause is named against it, no level is given against it
        say(f"calibration failed: {failure}")
        t_now = time.perf_counter()
        return _assemble(prob, record, features, nu, g0, cb0, [], None,
                         {"calibration": t_cal - t_start, "ranking": 0.0, "fitting": 0.0, "total": t_now - t_start},
                         cb0, failure)

    # 2. ranking by the linearised signatures (3. the discrepancies are listed at the end)
    say(f"ranking {len(candidates)} candidate causes by their linearised signatures")
    base, _ = prob.predict(none, np.zeros(0), nu)
    resid = np.concatenate([np.asarray(features.a[s]) - g0 * base[j] for j, s in enumerate(SHAFTS)])
    # the nuisances' own linearised signatures (gain, damping, stiffness scale) are projected out of the residual and
    # of every candidate's signature: a candidate is scored by what the nuisances cannot explain, which also undoes
    # a calibration pulled by a strong fault
    nuis = [np.concatenate(base)]
    for k in range(len(NUISANCES)):
        step = np.zeros(len(NUISANCES))
        step[k] = 0.2
        pk, _ = prob.predict(none, np.zeros(0), nu + step)
        nuis.append(g0 * np.concatenate([(pk[j] - base[j]) / 0.2 for j in range(2)]))
    project = _projector(np.array(nuis), w)
    resid = project(resid)
    ranked, zeros = [], {}
    for cand in candidates:
        dirs = cand.directions()
        if cand.period not in zeros:  # every candidate of a library at zero() is the same model
            zeros[cand.period] = prob.predict(cand, cand.zero(), nu)[0]
        p0 = zeros[cand.period]
        cols = []
        for d in dirs:
            pd, _ = prob.predict(cand, d, nu)
            cols.append([g0 * (pd[j] - p0[j]) for j in range(2)])
        best = None
        m = SHAFTS.index(cand.period)
        for k in (range(z[m]) if cand.per_tooth else [0]):
            stacked = []
            for col in cols:
                parts = list(col)
                if cand.per_tooth:  # tooth k: the member's orders delayed by k pitches (mesh harmonics unchanged)
                    parts[m] = parts[m] * np.exp(-2j * np.pi * features.orders[cand.period] * k / z[m])
                stacked.append(np.concatenate(parts))
            coef, score = _linear(resid, project(np.array(stacked)), w, cand.nonnegative)
            if best is None or score > best[0]:
                best = (score, k, coef)
        score, k, coef = best
        u_lin = cand.zero() + coef @ (dirs - cand.zero()[None, :])
        ranked.append({"candidate": cand, "tooth": k if cand.per_tooth else None, "score": score, "u_lin": u_lin})
    ranked.sort(key=lambda r: -r["score"])
    t_rank = time.perf_counter()
    say("ranked: " + ", ".join(f"{r['candidate'].label}[{r['tooth']}] {r['score']:.1f}" for r in ranked))

    # 4. fits of the top candidates; 5. held-out scores
    rows = []
    top = ranked[0]["score"] if ranked else 0.0
    # fit the top candidates whose linearised reduction could matter: within 5 % of the best, and at least half the
    # held-out threshold of a one-parameter cause (below that, nothing can become significant)
    to_fit = [r for r in ranked[:n_fit] if r["score"] >= max(0.05 * top, 0.5 * threshold(1, cb0))]
    # the nested reference: every extension refits the nuisances on all orders of half A (the calibration saw the
    # mesh harmonics only), so a cause is significant only by what it adds to the baseline refitted the same way —
    # else the refit of the nuisances alone can pass for a small cause
    cb_nested = cb0
    if to_fit:
        _, nu_ref, _, _ = prob.fit(none, np.zeros(0), nu, 0, steps, method)
        _, _, cb_ref, res_ref = prob.scores(none, np.zeros(0), nu_ref)
        if res_ref == 0 and math.isfinite(cb_ref):
            cb_nested = min(cb0, cb_ref)
        say(f"nested reference (nuisances refitted on all orders): chi2 B {cb_ref:.1f}")
    for r in to_fit:
        cand, tooth = r["candidate"], r["tooth"] or 0
        t_c = time.perf_counter()
        best = None
        say(f"fitting {cand.label}[{r['tooth']}] through the solver")
        starts = list(cand.starts(r["u_lin"]))
        probes = cand.probes()
        if probes is not None:  # a non-convex loss: the best points of a coarse grid start fits too
            chi = [prob.scores(cand, q, nu, tooth)[0] for q in probes]
            starts += [probes[i] for i in np.argsort(chi)[: cand.probe_starts]]
        for u0 in starts:
            u, nu_c, loss, iters = prob.fit(cand, u0, nu, tooth, steps, method)
            if best is None or loss < best[2]:
                best = (u, nu_c, loss, iters)
        u, nu_c = best[0], best[1]
        ca, g, cb, res = prob.scores(cand, u, nu_c, tooth)
        p = len(cand.names)
        reduction = cb_nested - cb
        significant = bool(res == 0 and reduction > threshold(p, cb0))
        phys = cand.physical(u)
        row = {"cause": cand.cause, "member": phys.pop("member", cand.member), "tooth": r["tooth"],
               "gain": (cb0 - cb) / cb0, "gain_nested": reduction / cb0, "parameters": phys, "misfit": cb,
               "misfit_fit": ca, "rank_score": r["score"], "significant": significant,
               "nuisance": sim.nuisance_values(nu_c), "sensor_gain": g,
               "u": u, "nu": nu_c, "candidate": cand, "solver_result": res}
        row["uncertainty"] = _uncertainty(prob, cand, u, nu_c, tooth, ca, g)
        rows.append(row)
        say(f"fitted {cand.label}[{r['tooth']}] ({best[3]} iterations, {time.perf_counter() - t_c:.1f} s): "
            f"{row['parameters']} held-out gain {row['gain']:.4f} (reduction {reduction:.1f}, needs "
            f"{threshold(p, cb0):.1f})")
    for r in ranked[len(to_fit):]:
        cand = r["candidate"]
        phys = cand.physical(r["u_lin"])
        rows.append({"cause": cand.cause, "member": phys.pop("member", cand.member), "tooth": r["tooth"], "gain": None,
                     "parameters": phys, "misfit": None, "rank_score": r["score"],
                     "significant": False, "uncertainty": {}, "candidate": cand})
    t_fit = time.perf_counter()
    named = [row for row in rows if row["significant"]]
    chosen = max(named, key=lambda row: row["gain"] - 4.0 * len(row["candidate"].names) / cb0) if named else None
    return _assemble(prob, record, features, nu, g0, cb0, rows, chosen,
                     {"calibration": t_cal - t_start, "ranking": t_rank - t_cal, "fitting": t_fit - t_rank,
                      "total": time.perf_counter() - t_start}, cb_nested)


def _uncertainty(prob, cand, u, nu, tooth, chi2_a, gain, h: float = 1e-3):
    """Standard deviations of the physical parameters from the Gauss–Newton covariance (forward differences of the
    prediction in u), scaled by the reduced χ² of the fit."""
    p = len(cand.names)
    if p == 0:
        return {}
    base, _ = prob.predict(cand, u, nu, tooth)
    w = np.concatenate([np.asarray(x) for x in prob.data.weight])
    cols = []
    for i in range(p):
        ui = np.array(u, float)
        ui[i] += h
        pi, _ = prob.predict(cand, ui, nu, tooth)
        cols.append(gain * np.concatenate([(pi[j] - base[j]) / h for j in range(2)]))
    a = np.concatenate([np.real(cols), np.imag(cols)], axis=1) / np.sqrt(np.concatenate([w, w]))[None, :]
    dof = max(2 * prob.data.size - p - 3, 1)
    try:
        cov = np.linalg.inv(a @ a.T) * max(chi2_a / dof, 1.0) / 2.0  # each complex residual: 2 real dof
    except np.linalg.LinAlgError:
        return {n: None for n in cand.names}
    out = {}
    phys0 = cand.physical(u)
    for name, v0 in phys0.items():
        if not isinstance(v0, float):
            continue
        grad = []
        for i in range(p):
            ui = np.array(u, float)
            ui[i] += h
            grad.append((cand.physical(ui)[name] - v0) / h)
        grad = np.array(grad)
        var = float(grad @ cov @ grad)
        out[name] = math.sqrt(var) if var >= 0 and math.isfinite(var) else None
    return out


def _assemble(prob, record, features, nu, g0, cb0, rows, chosen, timing, cb_nested,
              failure: str | None = None) -> Diagnosis:
    from ._discrepancies import conclusion, discrepancies

    sim, data = prob.sim, prob.data
    base_pred, _ = prob.predict(prob.none, np.zeros(0), nu)
    if chosen is not None:
        ext_pred, _ = prob.predict(chosen["candidate"], chosen["u"], chosen["nu"], chosen["tooth"] or 0)
        g_ext = chosen["sensor_gain"]
    else:
        ext_pred, g_ext = base_pred, g0
    spectra, tsa = {}, {}
    for j, s in enumerate(SHAFTS):
        o = features.orders[s]
        meas = 0.5 * (features.a[s] + features.b[s])
        spectra[s] = {"order": o, "measured": 2 * np.abs(meas), "baseline": 2 * g0 * np.abs(base_pred[j]),
                      "extended": 2 * g_ext * np.abs(ext_pred[j])}
        spr = features.spr[s]
        angle = np.arange(spr) / spr * 360.0

        def wave(c, o=o, spr=spr):
            full = np.zeros(spr // 2 + 1, complex)
            full[o] = c
            return np.fft.irfft(full * spr, n=spr)

        tsa[s] = {"angle_deg": angle, "measured": wave(meas), "baseline": wave(g0 * base_pred[j]),
                  "extended": wave(g_ext * ext_pred[j])}
    found = discrepancies(features, dict(zip(SHAFTS, base_pred)), g0, calibrated=failure is None)
    clean = lambda row: {k: row.get(k) for k in ("cause", "member", "tooth", "gain", "gain_nested", "parameters",
                                                 "uncertainty", "significant", "misfit", "rank_score")}
    report = {
        "cause": chosen["cause"] if chosen else "none",
        "member": chosen["member"] if chosen else None,
        "tooth": chosen["tooth"] if chosen else None,
        "parameters": chosen["parameters"] if chosen else {},
        "misfit_baseline": cb0,
        "misfit_extended": chosen["misfit"] if chosen else cb0,
        "gain": chosen["gain"] if chosen else 0.0,
        "candidates": [clean(r) for r in rows],
        "discrepancies": found,
        "nuisance": {**sim.nuisance_values(nu), "gain": g0},
        "calibration": {"ok": failure is None, "reason": failure},
        "timing": timing,
        "record": {"file": record.source, "channel": record.channel, "sample_rate": record.sample_rate,
                   "duration": float(record.values.size / record.sample_rate)},
        "misfit": {"definition": "chi-square of the held-out half's TSA order coefficients (both shafts), weights "
                                 "noise variance + (model_error x level)^2", "orders": data.size,
                   "threshold": threshold(len(chosen["candidate"].names), cb0) if chosen else threshold(1, cb0),
                   "nested_reference": cb_nested},
    }
    report["conclusion"] = conclusion(report)
    return Diagnosis(report, spectra, tsa, {"pinion": sim.teeth[0], "gear": sim.teeth[1]})
