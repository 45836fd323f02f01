"""The ``jgear`` command line. Bad input: exit code 2 and one line naming the key or file; nothing written."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from .errors import JGearError


HELICAL_SLICES = 20  # default transverse slices of a helical face (docs/helical.md: the curve converges to first order)


def build_mesh(case, n_slices: int | None = None):
    """The case's :class:`~jgear.stiffness.MeshStiffness` with its faults; the load F = T₁/r_b1 when needed.
    ``n_slices``: transverse slices across the face; default ``[pair] slices`` of the case, else 1 for a spur pair
    and ``HELICAL_SLICES`` for a helical one (a spur pair is the one-slice case of the same code)."""
    from .errors import CaseError

    if n_slices is None:
        n_slices = case.pair_table.get("slices")
        if n_slices is None:
            n_slices = 1 if float(case.pair.helix_angle) == 0.0 else HELICAL_SLICES
        if isinstance(n_slices, bool) or not isinstance(n_slices, int) or n_slices < 1:
            raise CaseError(f"pair.slices: must be an integer >= 1, got {n_slices!r}")
    from .faults import AbstractProfileDeviation, AbstractToothFault
    from .io import faults_from_case
    from .stiffness import MeshStiffness

    faults = faults_from_case(case.faults, case.pair)
    stiff = [f for f in faults if isinstance(f, (AbstractToothFault, AbstractProfileDeviation))]
    load = None
    if any(isinstance(f, AbstractProfileDeviation) for f in stiff):
        torque = case.operating.get("pinion_torque")
        if torque is None:
            raise CaseError("operating.pinion_torque: missing key (profile errors need the load)")
        if isinstance(torque, bool) or not isinstance(torque, (int, float)) or torque <= 0:
            raise CaseError(f"operating.pinion_torque: must be a number > 0, got {torque!r}")
        load = float(torque) / float(case.pair.base_radius[0])
    return MeshStiffness(case.pair, faults=stiff, load=load, n_slices=n_slices), faults


def _turn(case, faults) -> int:
    """The first pinion revolution in which a faulty gear tooth meshes (gear tooth k meets at pinion angle 2πk/z₁)."""
    gear_teeth = [f.tooth for f in faults if f.member == "gear" and getattr(f, "tooth", None) is not None]
    return min(gear_teeth) // case.pair.teeth[0] if gear_teeth else 0


def cmd_stiffness(args) -> int:
    import jax

    from .io import load_case, write_csv
    from .plotting import plot_mesh_stiffness

    case = load_case(args.case)
    mesh, faults = build_mesh(case)
    turn = _turn(case, faults)

    def run(m):
        theta, k, pairs = m.revolution(args.per_pitch, turn)
        te = m.loaded_contact(theta).approach if m.deviations else None
        return theta, k, pairs, te, m.mean()

    theta, k, pairs, te, mean = jax.jit(run)(mesh)
    theta, k, pairs, mean = np.degrees(np.asarray(theta)), np.asarray(k), np.asarray(pairs), float(mean)
    columns = {"pinion_angle_deg": theta, "mesh_stiffness": k, "pairs_in_contact": pairs}
    if te is not None:
        columns["static_transmission_error"] = np.asarray(te)
    if not all(np.all(np.isfinite(v)) for v in columns.values()):
        raise JGearError(f"{args.case}: the stiffness computation gave non-finite values; nothing written")
    write_csv(args.out, columns, {"pairs_in_contact": "%d"})
    if args.plot:
        plot_mesh_stiffness(theta, k, pairs, args.plot, title=Path(args.case).name, mean=mean)
    kinds = ", ".join(type(f).__name__ for f in faults) or "healthy"
    print(f"wrote {args.out}: {k.size} positions ({kinds}), mean {mean:.4e} N/m, min {k.min():.4e}, max {k.max():.4e}")
    if len(faults) > len(mesh.faults):
        print("note: gear errors (eccentricity, spacing, mesh harmonic) excite the transmission error, not the stiffness")
    return 0


def support_matrices(table, key: str) -> np.ndarray:
    """``support.stiffness`` / ``support.damping`` of a case as (member, 2, 2) arrays: a number (both members, both
    axes), [pinion, gear], a 2×2 matrix [[xx, xy], [yx, yy]] (both members) or [[2×2 pinion], [2×2 gear]].
    The direct (diagonal) terms must be > 0, the cross-coupled ones may have any sign."""
    from .errors import CaseError

    where = f"support.{key}"
    v = table.get(key)
    if v is None:
        raise CaseError(f"{where}: missing key (needed by the dynamics)")

    def shape(x):
        if isinstance(x, bool) or isinstance(x, str):
            return None
        if isinstance(x, (int, float)):
            return ()
        if isinstance(x, list) and len(x) == 2:
            inner = {shape(y) for y in x}
            return (2,) + inner.pop() if len(inner) == 1 and None not in inner else None
        return None

    s = shape(v)
    if s not in ((), (2,), (2, 2), (2, 2, 2)):
        raise CaseError(f"{where}: expected a number, [pinion, gear], a 2x2 matrix [[xx, xy], [yx, yy]] or "
                        f"[[2x2 pinion], [2x2 gear]], got {v!r}")
    a = np.asarray(v, dtype=float)
    if not np.all(np.isfinite(a)):
        raise CaseError(f"{where}: must be finite, got {v!r}")
    if a.ndim == 0:
        a = np.full(2, float(a))
    if a.ndim == 1:
        a = a[:, None, None] * np.eye(2)
    if a.ndim == 2:
        a = np.stack([a, a])
    if not np.all(np.diagonal(a, axis1=-2, axis2=-1) > 0):
        raise CaseError(f"{where}: must be > 0 (the direct terms, the diagonal of a matrix), got {v!r}")
    return a


def build_model(case, mesh, faults, damping_ratio: float | None = None):
    """The 6-DOF bending–torsion model of a case (seed 000): masses, inertias, supports (:func:`support_matrices`),
    operating point."""
    import equinox as eqx

    from .dynamics import BendingTorsionPair, MeshInterface
    from .errors import CaseError
    from .faults import FourierGearError
    from .stiffness import tabulate

    pair_t, sup, op = case.pair_table, case.support, case.operating

    def positive(table, key, where, default=None):
        v = table.get(key, default)
        if v is None:
            raise CaseError(f"{where}.{key}: missing key (needed by the dynamics)")
        vals = v if isinstance(v, list) else [v]
        if any(isinstance(x, bool) or not isinstance(x, (int, float)) or not x > 0 for x in vals):
            raise CaseError(f"{where}.{key}: must be > 0, got {v!r}")
        return v

    mass = positive(pair_t, "mass", "pair")
    inertia = positive(pair_t, "inertia", "pair")
    stiffness = support_matrices(sup, "stiffness")
    damping = support_matrices(sup, "damping")
    rpm = positive(op, "pinion_speed_rpm", "operating")
    torque = positive(op, "pinion_torque", "operating")
    ratio = op.get("mesh_damping_ratio", 0.05) if damping_ratio is None else damping_ratio
    friction = op.get("friction_coefficient", 0.0)
    half_backlash = op.get("half_backlash", 0.0)
    for key, v in (("mesh_damping_ratio", ratio), ("friction_coefficient", friction), ("half_backlash", half_backlash)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v < 0:
            raise CaseError(f"operating.{key}: must be a number >= 0, got {v!r}")
    pair = case.pair
    errors = [f for f in faults if isinstance(f, FourierGearError)]
    interface = MeshInterface(eqx.filter_jit(tabulate)(mesh), pair.teeth[1] / pair.teeth[0], half_backlash, errors)
    return BendingTorsionPair(
        interface, mass, inertia, pair.base_radius, stiffness, damping, torque / float(pair.base_radius[0]),
        rpm * 2 * np.pi / 60, ratio, friction, pair.teeth[0],
    )


def cmd_simulate(args) -> int:
    import equinox as eqx

    from .dynamics import simulate
    from .io import load_case, write_csv

    case = load_case(args.case)
    if not args.sample_rate > 0:
        raise JGearError(f"--sample-rate: must be > 0, got {args.sample_rate}")
    mesh, faults = build_mesh(case)
    model = build_model(case, mesh, faults)
    fm = float(model.mesh_frequency)
    if args.duration < 1.0 / fm:
        raise JGearError(f"--duration: must be at least one mesh period ({1.0 / fm:.4g} s), got {args.duration:g}")
    if args.sample_rate < 2.0 * fm:
        raise JGearError(f"--sample-rate: must be at least twice the mesh frequency ({2 * fm:.4g} Hz), got {args.sample_rate:g}")
    try:
        response = eqx.filter_jit(lambda m: simulate(m, args.duration, args.sample_rate, args.transient))(model)
    except Exception as e:  # diffrax raises on solver failure (throw=True) with its result code
        raise JGearError(f"{args.case}: the solver failed ({str(e).splitlines()[0]}); nothing written") from None
    columns = {"time": np.asarray(response.time)}
    columns.update({k: np.asarray(v) for k, v in response.channels.items()})
    if not all(np.all(np.isfinite(v)) for v in columns.values()):
        raise JGearError(f"{args.case}: the response has non-finite values; nothing written")
    write_csv(args.out, columns)
    if args.plot:
        from .plotting import plot_response

        f_p = fm / case.pair.teeth[0]
        plot_response({Path(args.case).name: (columns["time"], columns["dte"])}, args.sample_rate, fm, f_p, args.plot)
    rms = float(np.sqrt(np.mean(columns["pinion_y_acceleration"] ** 2)))
    print(f"wrote {args.out}: {columns['time'].size} samples at {args.sample_rate:g} Hz, f_m = {fm:.2f} Hz, "
          f"RMS pinion y acceleration {rms:.4g} m/s^2, {int(response.steps)} solver steps")
    return 0


def cmd_update(args) -> int:
    """Fit the support of one member to measured FRFs and write the updated case (issue #6)."""
    import tomllib

    import equinox as eqx
    import jax.numpy as jnp

    from .io import load_case
    from .updating import MeasuredFRF, SupportParams, fit_support_jit, read_frf
    from .updating._case_update import updated_case_text
    from .updating._report import (Staged, natural_frequencies, plot_frfs, plot_spectra, report_markdown,
                                   response_spectra)

    case = load_case(args.case)
    m = ("pinion", "gear").index(args.member)
    if args.bearings < 1:
        raise JGearError(f"--bearings: must be >= 1, got {args.bearings}")
    if args.mass is not None and not args.mass > 0:
        raise JGearError(f"--mass: must be > 0, got {args.mass}")
    measured = read_frf(args.frf)
    mesh, faults = build_mesh(case)
    model = build_model(case, mesh, faults)
    if args.report:
        fm = float(model.mesh_frequency)
        if not args.duration >= 1.0 / fm:
            raise JGearError(f"--duration: must be at least one mesh period ({1.0 / fm:.4g} s), got {args.duration:g}")
        if not args.sample_rate >= 2.0 * fm:
            raise JGearError(f"--sample-rate: must be at least twice the mesh frequency ({2 * fm:.4g} Hz), "
                             f"got {args.sample_rate:g}")
        if not args.transient >= 0:
            raise JGearError(f"--transient: must be >= 0, got {args.transient:g}")
    n = args.bearings
    mass = float(model.mass[m]) if args.mass is None else args.mass
    guess = SupportParams(model.support_stiffness[m] / n, model.support_damping[m] / n, mass, n)
    unnamed = MeasuredFRF(measured.frequency, measured.frf, measured.weight, measured.coherence)  # one compilation
    fit = fit_support_jit(unnamed, guess, method=args.method)
    values = np.asarray(fit.values)
    if not np.all(np.isfinite(values)) or not bool(fit.converged):
        raise JGearError(f"{args.frf}: the {args.method} fit did not converge ({int(fit.steps)} steps); nothing written")
    stiffness, damping = np.array(model.support_stiffness), np.array(model.support_damping)
    stiffness[m], damping[m] = np.asarray(fit.params.total_stiffness()), np.asarray(fit.params.total_damping())
    note = (f"support of the {args.member} identified by jgear update from {Path(args.frf).name} "
            f"({n} bearings x per-bearing values)")
    text = updated_case_text(Path(args.case).read_text(), {"stiffness": stiffness, "damping": damping}, note)
    table = tomllib.loads(text).get("support", {})
    support_matrices(table, "stiffness"), support_matrices(table, "damping")  # the new case must build
    staged = Staged()
    try:
        out = staged.path(args.out)
        out.write_text(text)
        if args.report:
            report = Path(args.report)
            after = eqx.tree_at(lambda mm: (mm.support_stiffness, mm.support_damping), model,
                                (jnp.asarray(stiffness), jnp.asarray(damping)))
            channel = f"{args.member}_y_acceleration"
            spectra = response_spectra({"before": model, "after": after}, args.duration, args.sample_rate,
                                       args.transient, channel)
            modes = natural_frequencies({"before": model, "after": after})
            figures = {"frf": f"{report.stem}_frf.png", "spectrum": f"{report.stem}_spectrum.png"}
            plot_frfs(staged.path(report.parent / figures["frf"]), measured, guess, fit.params)
            plot_spectra(staged.path(report.parent / figures["spectrum"]), spectra, float(model.mesh_frequency), channel)
            title = f"Support update of the {args.member}: {Path(args.case).name}"
            staged.path(report).write_text(report_markdown(title, measured, fit, args.method,
                                                           {"stiffness": stiffness, "damping": damping}, figures,
                                                           modes, spectra, channel))
        staged.commit()
    except BaseException:
        staged.discard()
        raise
    rows = {r["name"]: r for r in fit.table()}
    summary = ", ".join(f"{k} {rows[k]['value']:.4g} [{rows[k]['lower']:.4g}, {rows[k]['upper']:.4g}]"
                        for k in ("k_xx", "k_yy", "c_xx", "c_yy"))
    print(f"wrote {args.out}: {args.member} support per bearing (95 % intervals) {summary}; FRF error "
          f"{float(fit.initial_error):.3g} -> {float(fit.error):.3g}" + (f"; report {args.report}" if args.report else ""))
    return 0


def cmd_diagnose(args) -> int:
    """Find the cause behind a measured record (issue #7): write the discovery report (JSON) and, with --report, a
    Markdown report with its two PNG figures next to it; all or nothing."""
    import jax
    import jax.numpy as jnp

    from .discovery._record import read_record, record_settings
    from .discovery._report import plot_diagnosis, report_json, report_markdown, summary_line
    from .io import load_case
    from .updating._report import Staged

    case = load_case(args.case)
    settings = record_settings(case)  # the [record] keys first: cheap, before the model is built
    out = Path(args.out)
    outputs = {"--out": out}
    if args.report:
        report = Path(args.report)
        figures = {"spectrum": f"{report.stem}_spectrum.png", "tsa": f"{report.stem}_tsa.png"}
        outputs.update({"--report": report, "the spectrum figure": report.parent / figures["spectrum"],
                        "the TSA figure": report.parent / figures["tsa"]})
    taken = {Path(args.case).resolve(): "the case file", settings.file.resolve(): "the record file"}
    for what, path in outputs.items():
        if path.resolve() in taken:
            raise JGearError(f"{what}: {path} would overwrite {taken[path.resolve()]}")
        taken[path.resolve()] = what
    mesh, faults = build_mesh(case)
    model = build_model(case, mesh, faults)
    known = jax.eval_shape(model.channels, jnp.zeros(1), jnp.zeros((1, model.initial_state().size)))
    record = read_record(case, known)

    from .discovery import diagnose

    diagnosis = diagnose(case, record)
    text = report_json(diagnosis)
    new_dirs = sorted({p for path in outputs.values() for p in [path.parent.resolve(), *path.parent.resolve().parents]
                       if not p.exists()}, key=lambda p: -len(p.parts))  # made by the staging; removed on failure
    staged = Staged()
    try:
        try:
            staged.path(out).write_text(text)
            if args.report:
                plot_diagnosis(diagnosis, staged.path(outputs["the spectrum figure"]),
                               staged.path(outputs["the TSA figure"]))
                title = f"Diagnosis of {Path(settings.file).name}: {Path(args.case).name}"
                staged.path(report).write_text(report_markdown(diagnosis, figures, title))
            staged.commit()
        except OSError as e:
            raise JGearError(f"{e.filename or args.out}: cannot write the report ({e.strerror or e}); nothing "
                             f"written") from None
    except BaseException:
        staged.discard()
        for folder in new_dirs:
            if folder.is_dir() and not any(folder.iterdir()):
                folder.rmdir()
        raise
    print(f"wrote {args.out}: {summary_line(diagnosis)}" + (f"; report {args.report}" if args.report else ""))
    return 0


def cmd_demo(args) -> int:
    from .demo import run_demo

    if not args.record_duration > 0:
        raise JGearError(f"--record-duration: must be > 0, got {args.record_duration:g}")
    run_demo(Path(args.out), record_duration=args.record_duration)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="jgear", description="Differentiable gear mesh stiffness and dynamics.")
    sub = parser.add_subparsers(dest="command", required=True)
    s = sub.add_parser("stiffness", help="mesh stiffness over one pinion revolution to CSV")
    s.add_argument("case", help="case file (TOML)")
    s.add_argument("--out", required=True, help="output CSV: pinion_angle_deg,mesh_stiffness,pairs_in_contact")
    s.add_argument("--plot", help="optional figure (PNG)")
    s.add_argument("--per-pitch", type=int, default=64, help="positions per mesh period (default 64)")
    s.set_defaults(func=cmd_stiffness)
    m = sub.add_parser("simulate", help="dynamic response of the 6-DOF pair to CSV at the acquisition rate")
    m.add_argument("case", help="case file (TOML)")
    m.add_argument("--duration", type=float, required=True, help="recorded duration, s")
    m.add_argument("--out", required=True, help="output CSV: time plus the channels")
    m.add_argument("--sample-rate", type=float, default=51200.0, help="Hz (default 51200)")
    m.add_argument("--transient", type=float, default=0.0, help="start-up time simulated and discarded, s")
    m.add_argument("--plot", help="optional figure (PNG): DTE and its spectrum with the mesh harmonics and sidebands")
    m.set_defaults(func=cmd_simulate)
    w = sub.add_parser("sweep", help="fault-severity sweep into a resumable Zarr fault database")
    w.add_argument("sweep", help="sweep file (TOML)")
    w.add_argument("--out", required=True, help="Zarr store (rerun the same command to resume)")
    w.add_argument("--scheduler", default=None, help="Dask distributed scheduler address (default: this machine)")
    w.add_argument("--netcdf", default=None, help="also export the finished database to this NetCDF file")
    w.add_argument("--no-progress", action="store_true", help="no progress bar")
    w.set_defaults(func=cmd_sweep)
    u = sub.add_parser("update", help="fit a member's support to measured FRFs and write the updated case")
    u.add_argument("case", help="case file (TOML)")
    u.add_argument("--frf", required=True, help="measured 2x2 support accelerances: UFF type 58 (.uff/.unv) or CSV")
    u.add_argument("--out", required=True, help="updated case file (TOML; the original content kept)")
    u.add_argument("--member", choices=("pinion", "gear"), default="pinion", help="whose support (default pinion)")
    u.add_argument("--report", help="optional Markdown report; its PNG figures are written next to it")
    u.add_argument("--method", choices=("lm", "adam_lbfgs", "lbfgs", "adam"), default="lm",
                   help="optimiser (default lm: Levenberg-Marquardt)")
    u.add_argument("--bearings", type=int, default=2, help="bearings per member, each with the fitted k, c (default 2)")
    u.add_argument("--mass", type=float, default=None, help="supported mass, kg (default: the member's pair.mass)")
    u.add_argument("--duration", type=float, default=0.1, help="simulated duration of the report's spectra, s")
    u.add_argument("--sample-rate", type=float, default=51200.0, help="Hz (default 51200)")
    u.add_argument("--transient", type=float, default=0.01, help="discarded start of the report's simulation, s")
    u.set_defaults(func=cmd_update)
    g = sub.add_parser("diagnose", help="find the cause behind the case's measured [record]: the discovery report")
    g.add_argument("case", help="case file (TOML) with a [record] table naming the measured CSV")
    g.add_argument("--out", required=True, help="discovery report (JSON): cause, member, tooth, parameters, gain, "
                   "candidates")
    g.add_argument("--report", help="optional Markdown report; its PNG figures <stem>_spectrum.png and <stem>_tsa.png "
                   "are written next to it")
    g.set_defaults(func=cmd_diagnose)
    d = sub.add_parser("demo", help="the main job on the built-in example, with figures")
    d.add_argument("--out", default="jgear-demo", help="folder for the figures and tables (default ./jgear-demo)")
    d.add_argument("--record-duration", type=float, default=1.0,
                   help="seconds of the built-in example record the demo diagnoses (default 1)")
    d.set_defaults(func=cmd_demo)
    return parser


def cmd_sweep(args) -> int:
    from .sweep import export_netcdf, load_sweep, run_sweep

    spec = load_sweep(args.sweep)
    summary = run_sweep(spec, args.out, scheduler=args.scheduler, progress=not args.no_progress)
    t = summary["time"]
    print(f"{args.out}: {summary['cases']} cases, {summary['batches_run']} batches run in {t['total']:.1f} s "
          f"(prepare {t['prepare']:.1f} s, solve {t['solve']:.1f} s, write {t['write']:.1f} s)")
    if summary["failed"]:
        print(f"solver failed for cases {summary['failed']} (their values are NaN, solver_result != 0)")
    if args.netcdf:
        export_netcdf(args.out, args.netcdf)
        print(f"wrote {args.netcdf}")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except JGearError as e:
        print(f"jgear: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
