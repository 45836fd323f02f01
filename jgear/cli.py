"""The ``jgear`` command line. Bad input: exit code 2 and one line naming the key or file; nothing written."""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

import numpy as np

from ._members import MEMBERS
from .errors import JGearError

MAX_PER_PITCH = 4096  # stiffness positions per mesh period (a revolution of z1 * 4096 points at most)


def _outputs(args, **options):
    """The command's outputs {option: path} (those given), checked before any work: see :class:`jgear.io.Outputs`."""
    from .io import Outputs

    inputs = {name: getattr(args, key) for name, key in (("the case file", "case"), ("the sweep file", "sweep"),
                                                          ("the FRF file", "frf")) if getattr(args, key, None)}
    return Outputs({o: p for o, p in options.items() if p is not None}, inputs)


def cmd_stiffness(args) -> int:
    import jax

    from .case import build_mesh, first_faulty_turn, load_case
    from .io import write_csv
    from .plotting import plot_mesh_stiffness

    if not 2 <= args.per_pitch <= MAX_PER_PITCH:
        raise JGearError(f"--per-pitch: must be an integer in [2, {MAX_PER_PITCH}], got {args.per_pitch}")
    outputs = _outputs(args, **{"--out": args.out, "--plot": args.plot})
    case = load_case(args.case)
    mesh, faults = build_mesh(case)
    turn = first_faulty_turn(case, faults)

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
    with outputs:
        write_csv(outputs.path("--out"), columns, {"pairs_in_contact": "%d"})
        if args.plot:
            plot_mesh_stiffness(theta, k, pairs, outputs.path("--plot"), title=Path(args.case).name, mean=mean)
    kinds = ", ".join(type(f).__name__ for f in faults) or "healthy"
    print(f"wrote {args.out}: {k.size} positions ({kinds}), mean {mean:.4e} N/m, min {k.min():.4e}, max {k.max():.4e}")
    if len(faults) > len(mesh.faults):
        print("note: gear errors (eccentricity, spacing, mesh harmonic) excite the transmission error, "
              "not the stiffness")
    return 0


def cmd_simulate(args) -> int:
    """The response of the case's 6-DOF model as an acquisition system records it: solved on the jump-aligned grid at
    an oversampled rate, anti-alias filtered (linear phase) and decimated (jgear.signals.AcquisitionPlan, the chain
    of the sweep and the demo); ``--raw``: the sampled channels, no filter; ``--solver adaptive``: the reference
    solver. The CSV's first line says what was applied."""
    import math

    for option, v in (("--duration", args.duration), ("--sample-rate", args.sample_rate)):
        if not (math.isfinite(v) and v > 0):
            raise JGearError(f"{option}: must be a finite number > 0, got {v:g}")
    if args.transient is not None and not (math.isfinite(args.transient) and args.transient >= 0):
        raise JGearError(f"--transient: must be a finite number >= 0, got {args.transient:g}")
    outputs = _outputs(args, **{"--out": args.out, "--plot": args.plot})
    with _cache_every_program():
        return _simulate(args, outputs)


@contextlib.contextmanager
def _cache_every_program():
    """With the persistent compilation cache on (:func:`_enable_compile_cache`), every program compiled inside is
    kept, the sub-second ones too (a record's programs and its case's small operations are many: together they are
    seconds of a warm run); the threshold is restored after."""
    import jax

    if not jax.config.jax_compilation_cache_dir:
        yield
        return
    before = jax.config.jax_persistent_cache_min_compile_time_secs
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    try:
        yield
    finally:
        jax.config.update("jax_persistent_cache_min_compile_time_secs", before)


def _simulate(args, outputs) -> int:
    """:func:`cmd_simulate` after its option checks."""
    import equinox as eqx

    from .case import build_mesh, build_model, load_case
    from .io import stage, write_csv
    from .signals import PASSBAND, AcquisitionPlan, oversampling_factor
    from .signals._acquisition import tabulate_and_prepare

    case = load_case(args.case)
    mesh, faults = build_mesh(case)  # every input is checked before the first progress line

    def build(table):
        # the operating speed static (a Python float): the record's checks are done here, so the compiled programs
        # hold no error callback and JAX's persistent compilation cache can keep them for the next run
        model = build_model(case, mesh, faults, table=table)
        return eqx.tree_at(lambda m: m.speed, model, float(model.speed))

    # two small programs compiled at once: the stiffness table, then the mean stiffness, the static equilibrium and
    # the highest natural frequency of the model built on it
    model, y0, f_max = tabulate_and_prepare(mesh, build)
    fm = float(model.mesh_frequency)
    rpm = float(case.operating["pinion_speed_rpm"])
    at = f"f_m = {fm:.6g} Hz at operating.pinion_speed_rpm = {rpm:g}"
    if args.duration < 1.0 / fm:
        raise JGearError(f"--duration: must be at least one mesh period ({1.0 / fm:.4g} s; {at}), got "
                         f"{args.duration:g}")
    # the filtered record keeps the mesh frequency inside the filter's flat band (0.42 fs)
    least = 2.0 * fm if args.raw else fm / PASSBAND
    if args.sample_rate < least:
        band = "" if args.raw else " and inside the anti-alias filter's flat band (f_m / 0.42)"
        raise JGearError(f"--sample-rate: must be at least twice the mesh frequency{band}: {least:.6g} Hz ({at}), "
                         f"got {args.sample_rate:g}")
    transient = args.transient if args.transient is not None or not args.raw else 0.0
    stage("choosing the oversampling from the model's highest natural frequency" if not args.raw else
          "choosing the solver steps from the model's highest natural frequency")
    factor = oversampling_factor(model, args.sample_rate, f_max=f_max)
    plan = AcquisitionPlan(model, args.duration, args.sample_rate, transient, raw=args.raw, factor=factor, where="--")
    stage(f"solving {plan.n_int} samples at {plan.rate:g} Hz ({args.solver} solver; compiling first)")
    try:  # the solve and the acquisition chain: two programs compiled at once
        if args.solver == "adaptive":
            run = plan.compile(model, jump_ts=plan.jump_times(model), throw=False, y0=y0)
        else:
            run = plan.compile(model, plan.grid(model), throw=False, y0=y0)
        record = run()
        result = int(record.result)
    except JGearError:
        raise
    except Exception as e:  # e.g. a step budget or memory failure
        raise JGearError(f"{args.case}: the solver failed ({str(e).splitlines()[0]}); nothing written") from None
    if result != 0:  # 0: diffrax's RESULTS.successful
        raise JGearError(f"{args.case}: the solver failed (diffrax result code {result}: a step too large or a "
                         f"non-finite state); nothing written")
    stage("writing")
    columns = {"time": np.asarray(record.time)}
    columns.update({k: np.asarray(v) for k, v in record.channels.items()})
    if not all(np.all(np.isfinite(v)) for v in columns.values()):
        raise JGearError(f"{args.case}: the response has non-finite values; nothing written")
    with outputs:
        write_csv(outputs.path("--out"), columns, comment=plan.describe(adaptive=args.solver == "adaptive"))
        if args.plot:
            from .plotting import plot_response

            f_p = fm / case.pair.teeth[0]
            plot_response({Path(args.case).name: (columns["time"], columns["dte"])}, args.sample_rate, fm, f_p,
                          outputs.path("--plot"))
    rms = float(np.sqrt(np.mean(columns["pinion_y_acceleration"] ** 2)))
    kind = "raw sampled channels" if args.raw else f"oversampled x{plan.factor}, anti-alias filtered"
    print(f"wrote {args.out}: {columns['time'].size} samples at {args.sample_rate:g} Hz ({kind}), f_m = {fm:.2f} Hz, "
          f"RMS pinion y acceleration {rms:.4g} m/s^2, {int(record.steps)} solver steps")
    return 0


def cmd_update(args) -> int:
    """Fit the support of one member to measured FRFs and write the updated case."""
    import tomllib

    import equinox as eqx
    import jax.numpy as jnp

    from .case import build_mesh, build_model, load_case, support_matrices
    from .io import stage
    from .updating import MeasuredFRF, SupportParams, fit_support_jit, read_frf
    from .updating._case_update import updated_case_text
    from .updating._report import natural_frequencies, plot_frfs, plot_spectra, report_markdown, response_spectra

    m = MEMBERS.index(args.member)
    if args.bearings < 1:
        raise JGearError(f"--bearings: must be >= 1, got {args.bearings}")
    if args.mass is not None and not args.mass > 0:
        raise JGearError(f"--mass: must be > 0, got {args.mass}")
    names = {"--out": args.out}
    if args.report:
        report = Path(args.report)
        figures = {"frf": f"{report.stem}_frf.png", "spectrum": f"{report.stem}_spectrum.png"}
        names.update({"--report": report, "the FRF figure": report.parent / figures["frf"],
                      "the spectrum figure": report.parent / figures["spectrum"]})
    outputs = _outputs(args, **names)
    case = load_case(args.case)
    measured = read_frf(args.frf)
    mesh, faults = build_mesh(case)
    model = build_model(case, mesh, faults)
    if args.report:
        fm = float(model.mesh_frequency)
        _check_record_options(args, fm)
    n = args.bearings
    mass = float(model.mass[m]) if args.mass is None else args.mass
    guess = SupportParams(model.support_stiffness[m] / n, model.support_damping[m] / n, mass, n)
    unnamed = MeasuredFRF(measured.frequency, measured.frf, measured.weight, measured.coherence)  # one compilation
    stage(f"fitting the {args.member} support to {Path(args.frf).name} ({args.method})")
    fit = fit_support_jit(unnamed, guess, method=args.method)
    values = np.asarray(fit.values)
    if not np.all(np.isfinite(values)) or not bool(fit.converged):
        raise JGearError(f"{args.frf}: the {args.method} fit did not converge ({int(fit.steps)} steps); "
                         "nothing written")
    stiffness, damping = np.array(model.support_stiffness), np.array(model.support_damping)
    stiffness[m], damping[m] = np.asarray(fit.params.total_stiffness()), np.asarray(fit.params.total_damping())
    note = (f"support of the {args.member} identified by jgear update from {Path(args.frf).name} "
            f"({n} bearings x per-bearing values)")
    text = updated_case_text(Path(args.case).read_text(), {"stiffness": stiffness, "damping": damping}, note)
    table = tomllib.loads(text).get("support", {})
    support_matrices(table, "stiffness"), support_matrices(table, "damping")  # the new case must build
    spectra = modes = None
    if args.report:
        stage("simulating the model before and after the update for the report")
        after = eqx.tree_at(lambda mm: (mm.support_stiffness, mm.support_damping), model,
                            (jnp.asarray(stiffness), jnp.asarray(damping)))
        channel = f"{args.member}_y_acceleration"
        spectra = response_spectra({"before": model, "after": after}, args.duration, args.sample_rate,
                                   args.transient, channel)
        modes = natural_frequencies({"before": model, "after": after})
    with outputs:
        outputs.path("--out").write_text(text)
        if args.report:
            plot_frfs(outputs.path("the FRF figure"), measured, guess, fit.params)
            plot_spectra(outputs.path("the spectrum figure"), spectra, float(model.mesh_frequency), channel)
            title = f"Support update of the {args.member}: {Path(args.case).name}"
            outputs.path("--report").write_text(report_markdown(title, measured, fit, args.method,
                                                                {"stiffness": stiffness, "damping": damping}, figures,
                                                                modes, spectra, channel))
    rows = {r["name"]: r for r in fit.table()}
    summary = ", ".join(f"{k} {rows[k]['value']:.4g} [{rows[k]['lower']:.4g}, {rows[k]['upper']:.4g}]"
                        for k in ("k_xx", "k_yy", "c_xx", "c_yy"))
    print(f"wrote {args.out}: {args.member} support per bearing (95 % intervals) {summary}; FRF error "
          f"{float(fit.initial_error):.3g} -> {float(fit.error):.3g}"
          + (f"; report {args.report}" if args.report else ""))
    return 0


def _check_record_options(args, fm: float) -> None:
    """--duration, --sample-rate and --transient of a simulated record, checked where they enter."""
    for option, v in (("--duration", args.duration), ("--sample-rate", args.sample_rate),
                      ("--transient", args.transient)):
        if not np.isfinite(v):
            raise JGearError(f"{option}: must be a finite number, got {v:g}")
    if not args.transient >= 0:
        raise JGearError(f"--transient: must be >= 0 s, got {args.transient:g}")
    if not args.duration >= 1.0 / fm:
        raise JGearError(f"--duration: must be at least one mesh period ({1.0 / fm:.4g} s), got {args.duration:g}")
    if not args.sample_rate >= 2.0 * fm:
        raise JGearError(f"--sample-rate: must be at least twice the mesh frequency ({2 * fm:.4g} Hz at this "
                         f"speed), got {args.sample_rate:g}")


def cmd_diagnose(args) -> int:
    """Find the cause behind a measured record: write the discovery report (JSON) and, with --report, a Markdown
    report with its two PNG figures next to it; all or nothing."""
    from .case import load_case
    from .discovery import diagnose_files
    from .discovery._report import summary_line

    case = load_case(args.case)
    if case.is_train or case.baseline is not None:  # against a healthy baseline record: the train diagnosis
        from .discovery._train_files import diagnose_train_files, summary

        report = diagnose_train_files(args.case, args.out, args.report)
        print(f"wrote {args.out}: {summary(report)}" + (f"; report {args.report}" if args.report else ""))
        return 0
    diagnosis = diagnose_files(args.case, args.out, args.report)
    print(f"wrote {args.out}: {summary_line(diagnosis)}" + (f"; report {args.report}" if args.report else ""))
    return 0


def cmd_demo(args) -> int:
    from .demo import run_demo

    if not args.record_duration > 0:
        raise JGearError(f"--record-duration: must be > 0, got {args.record_duration:g}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise JGearError(f"--out: {out} is a file; the demo writes its figures and tables into a folder")
    run_demo(out, record_duration=args.record_duration)
    return 0


def cmd_compliance(args) -> int:
    from .case import load_case
    from .case._compliance import compliance_table
    from .io import write_csv

    outputs = _outputs(args, **{"--out": args.out})
    case = load_case(args.case)
    cols = compliance_table(case, args.member, args.tooth, args.positions)
    if not all(np.all(np.isfinite(v)) for v in cols.values()):
        raise JGearError(f"{args.case}: the compliance computation gave non-finite values; nothing written")
    with outputs:
        write_csv(outputs.path("--out"), cols,
                  comment=f"single-tooth compliance, {args.member}, m/N along the line of action")
    c = cols["tooth_compliance"]
    print(f"wrote {args.out}: {c.size} positions ({args.member}), tooth compliance {c.min():.4e} .. {c.max():.4e} m/N")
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
    m.add_argument("--out", required=True, help="output CSV: a '#' line saying what filter was applied, then time "
                                                "(s from the start of the simulation) plus the channels")
    m.add_argument("--sample-rate", type=float, default=51200.0, help="Hz (default 51200)")
    m.add_argument("--transient", type=float, default=None,
                   help="start-up time simulated and discarded, s: the time of the first sample (default: the "
                        "anti-alias filter's half length, 0 with --raw)")
    m.add_argument("--raw", action="store_true",
                   help="the model's channels sampled at the sample rate, no anti-alias filter (aliased: the "
                        "stiffness jumps give the accelerations content far above Nyquist)")
    m.add_argument("--solver", choices=("grid", "adaptive"), default="grid",
                   help="grid (default): fixed Dopri8 steps on a grid aligned to the samples and the stiffness "
                        "jumps; adaptive: Dopri8 with error control (rtol 1e-8, told the jumps), the reference, slower")
    m.add_argument("--plot", help="optional figure (PNG): DTE and its spectrum (the largest whole number of pinion "
                                  "revolutions) with the mesh harmonics and sidebands")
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
    u.add_argument("--member", choices=MEMBERS, default="pinion", help="whose support (default pinion)")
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
    d.add_argument("--record-duration", type=float, default=0.5,
                   help="seconds of the built-in example record the demo diagnoses (default 0.5; the full example: 1)")
    d.set_defaults(func=cmd_demo)
    c = sub.add_parser("compliance", help="single-tooth compliance components along the active profile to CSV")
    c.add_argument("case", help="case file (TOML); its [[fault]] tables on the tooth apply")
    c.add_argument("--member", choices=MEMBERS, required=True, help="pinion or gear")
    c.add_argument("--tooth", type=int, default=None,
                   help="tooth index (default: the member's first faulty tooth, else 0)")
    c.add_argument("--out", required=True, help="output CSV: load_radius,roll_angle_deg,load_angle_deg,bending,shear,"
                   "axial,foundation,hertz,tooth_compliance (m, deg, m/N)")
    c.add_argument("--positions", type=int, default=64, help="load positions, SAP to tip (default 64, at least 50)")
    c.set_defaults(func=cmd_compliance)
    for command in sub.choices.values():  # options every command takes
        command.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
        command.add_argument("--no-compile-cache", action="store_true",
                             help="do not use the persistent compilation cache (default: under ~/.cache/jgear/jax)")
    return parser


def _require_extra(extra: str, *modules: str) -> None:
    """One line naming the extra to install when an optional dependency of a command is missing."""
    import importlib.util

    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        raise JGearError(f"this command needs {', '.join(missing)}: pip install 'jgear[{extra}]'")


def cmd_sweep(args) -> int:
    _require_extra("sweep", "xarray", "zarr", "dask", "tqdm", *(("h5netcdf", "h5py") if args.netcdf else ()))
    from .sweep import export_netcdf, load_sweep, run_sweep

    outputs = _outputs(args, **{"--netcdf": args.netcdf})
    if args.netcdf and Path(args.netcdf).resolve() == Path(args.out).resolve():
        raise JGearError(f"--netcdf: {args.netcdf} is the Zarr store given by --out")
    spec = load_sweep(args.sweep)
    summary = run_sweep(spec, args.out, scheduler=args.scheduler, progress=not (args.no_progress or args.quiet))
    t = summary["time"]
    print(f"{args.out}: {summary['cases']} cases, {summary['batches_run']} batches run in {t['total']:.1f} s "
          f"(prepare {t['prepare']:.1f} s, solve {t['solve']:.1f} s, write {t['write']:.1f} s)")
    if summary["failed"]:
        print(f"solver failed for cases {summary['failed']} (their values are NaN, solver_result != 0)")
    if args.netcdf:
        with outputs:
            export_netcdf(args.out, outputs.path("--netcdf"))
        print(f"wrote {args.netcdf}")
    return 0


def compile_cache_dir() -> Path:
    """Where the command line keeps JAX's persistent compilation cache: ``$JGEAR_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/jgear/jax`` (``~/.cache/jgear/jax``)."""
    import os

    if os.environ.get("JGEAR_CACHE_DIR"):
        return Path(os.environ["JGEAR_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "jgear" / "jax"


def _enable_compile_cache() -> None:
    """JAX's persistent compilation cache for programs that took more than a second to compile (a second run of a
    command reuses them). A cache folder that cannot be made is skipped, not an error."""
    import jax

    folder = compile_cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return
    jax.config.update("jax_compilation_cache_dir", str(folder))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns the exit code (2 with one line on stderr for bad input)."""
    args = build_parser().parse_args(argv)
    from .io import progress

    try:
        if not args.no_compile_cache:
            _enable_compile_cache()
        with progress(enabled=not args.quiet):
            return args.func(args)
    except JGearError as e:
        print(f"jgear: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
