"""``jgear simulate`` records as an acquisition system gives them: oversampled on the
jump-aligned grid, anti-alias filtered (linear phase) and decimated — the chain of the sweep and the demo, one code
path (``jgear.signals.AcquisitionPlan``) — with the filter said in the CSV's ``#`` header line; ``--raw`` the sampled
channels as before; CSVs keep the permissions of the file they replace.

The acceptance numbers: the healthy example pair at 1500 rpm, 20 N m, 51.2 kHz, pinion y acceleration, two whole
pinion revolutions after 50 ms of start-up (4096 samples: every shaft order falls on a bin): every line outside the
mesh harmonics is at least 60 dB below the strongest mesh harmonic within the filter's flat band (the raw record:
mesh harmonics 88–90 folded onto 25 Hz and 600 Hz at +20 dB); a 1.5 mm pinion root crack raises the ±f_pinion
sidebands of the first three mesh harmonics by at least 20 dB (raw: 0 dB, under the folded lines)."""

from __future__ import annotations

import os
import tomllib

import numpy as np
import pytest
import tomli_w

from jgear.case import example_case_path
from jgear.cli import main

FS = 51200.0
RPM, TORQUE = 1500.0, 20.0
F_P = RPM / 60.0  # 25 Hz
F_M = 23 * F_P  # 575 Hz
TRANSIENT = 0.05  # s: the start-up (from the static equilibrium) decays by > 100 dB
DURATION = 2 / F_P  # two whole pinion revolutions: 4096 samples
CHANNEL = "pinion_y_acceleration"
CRACK = {"kind": "crack", "member": "pinion", "tooth": 0, "depth": 1.5e-3, "angle_deg": 45.0}


def write_case(folder, faults=()):
    doc = tomllib.loads(example_case_path().read_text())
    doc["operating"] = {**doc.get("operating", {}), "pinion_speed_rpm": RPM, "pinion_torque": TORQUE}
    if faults:
        doc["fault"] = [dict(f) for f in faults]
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "case.toml"
    path.write_text(tomli_w.dumps(doc))
    return path


def read_csv(path):
    """(comment lines, {column: values}) of a jgear CSV."""
    lines = path.read_text().splitlines()
    comments = [ln for ln in lines if ln.startswith("#")]
    body = [ln for ln in lines if not ln.startswith("#")]
    names = body[0].split(",")
    data = np.loadtxt(body[1:], delimiter=",", ndmin=2)
    return comments, {n: data[:, i] for i, n in enumerate(names)}


def simulate_cli(folder, *extra, faults=(), duration=DURATION, transient=TRANSIENT):
    case = write_case(folder, faults)
    out = folder / "record.csv"
    args = ["simulate", str(case), "--duration", repr(duration), "--out", str(out), "--quiet", *extra]
    if transient is not None:
        args += ["--transient", repr(transient)]
    assert main(args) == 0
    return read_csv(out)


def spectrum(x):
    x = np.asarray(x) - np.mean(x)
    return np.fft.rfftfreq(x.size, 1 / FS), np.abs(np.fft.rfft(x)) * 2 / x.size


def line(f, a, hz):
    i = int(round(hz / (f[1] - f[0])))
    assert abs(f[i] - hz) < 1e-6
    return a[i]


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    root = tmp_path_factory.mktemp("records")
    return {"healthy": simulate_cli(root / "healthy"), "crack": simulate_cli(root / "crack", faults=[CRACK])}


def test_header_line_says_what_filter_was_applied(records):
    comments, cols = records["healthy"]
    assert len(comments) == 1
    text = comments[0]
    for words in ("oversampling factor 3", "linear-phase FIR", "511 taps", "flat band to 21504 Hz",
                  "cut-off 25600 Hz", "pinion_y_acceleration <- pinion_y_displacement (d2/dt2)"):
        assert words in text, (words, text)
    assert cols["time"].size == round(DURATION * FS)
    np.testing.assert_allclose(cols["time"], TRANSIENT + np.arange(cols["time"].size) / FS, rtol=1e-9, atol=0)  # %.10g


def test_healthy_record_is_clean_60_db_outside_the_mesh_harmonics(records):
    f, a = spectrum(records["healthy"][1][CHANNEL])
    flat = (f > 0) & (f <= 0.42 * FS)
    mesh = np.isclose(f / F_M, np.round(f / F_M), rtol=0, atol=1e-9)
    top = a[flat & mesh].max()
    worst = a[flat & ~mesh].max()
    margin = 20 * np.log10(top / worst)
    print(f"healthy: strongest mesh harmonic {top:.4g} m/s^2, worst other line {worst:.3g} m/s^2 at "
          f"{f[flat & ~mesh][np.argmax(a[flat & ~mesh])]:g} Hz: {margin:.1f} dB below")
    assert margin >= 60.0, margin


def test_crack_raises_the_pinion_sidebands_of_the_first_three_mesh_harmonics_by_20_db(records):
    fh, ah = spectrum(records["healthy"][1][CHANNEL])
    fc, ac = spectrum(records["crack"][1][CHANNEL])
    gains = {}
    for n in (1, 2, 3):
        for s in (-1, 1):
            hz = n * F_M + s * F_P
            gains[(n, s)] = 20 * np.log10(line(fc, ac, hz) / line(fh, ah, hz))
    print("sideband gain (dB):", {k: round(v, 1) for k, v in gains.items()})
    assert min(gains.values()) >= 20.0, gains


def test_raw_gives_the_old_sampled_states_record(tmp_path):
    """``--raw``: the model's channels sampled at 51.2 kHz from t = 0 with no filter — the record of the old
    ``simulate`` (adaptive Dopri8, rtol 1e-8) to its accuracy — now on the fast grid. It is aliased: that is why the
    default filters."""
    import equinox as eqx

    from jgear.case import build_mesh, build_model, load_case
    from jgear.dynamics import simulate

    duration = 0.01
    comments, cols = simulate_cli(tmp_path, "--raw", duration=duration, transient=None)
    assert len(comments) == 1 and "raw (no anti-alias filter)" in comments[0]
    assert "3 step(s) per sample" in comments[0]  # the filtered record's steps: factor 3 x 1
    np.testing.assert_allclose(cols["time"], np.arange(512) / FS, rtol=0, atol=1e-15)
    case = load_case(tmp_path / "case.toml")
    model = build_model(case, *build_mesh(case))
    old = eqx.filter_jit(lambda m: simulate(m, duration, FS, 0.0))(model)  # the old command's call
    assert set(cols) == {"time", *old.channels}
    for name, ref in old.channels.items():
        ref = np.asarray(ref)
        scale = np.sqrt(np.mean(ref**2))
        if scale == 0:
            assert np.all(cols[name] == 0), name
            continue
        err = np.sqrt(np.mean((cols[name] - ref) ** 2)) / scale
        assert err < 2e-6, (name, err)


def test_adaptive_solver_is_the_reference_of_the_filtered_record(tmp_path):
    comments, grid = simulate_cli(tmp_path / "grid", duration=0.01, transient=0.005)
    comments_a, adaptive = simulate_cli(tmp_path / "adaptive", "--solver", "adaptive", duration=0.01, transient=0.005)
    assert "adaptive Dopri8" in comments_a[0] and "jump-aligned grid" in comments[0]
    x, ref = grid[CHANNEL], adaptive[CHANNEL]
    assert np.sqrt(np.mean((x - ref) ** 2)) / np.sqrt(np.mean(ref**2)) < 1e-5


def test_transient_below_the_filter_half_length_exits_2_naming_it(tmp_path, capsys):
    case = write_case(tmp_path)
    out = tmp_path / "r.csv"
    code = main(["simulate", str(case), "--duration", "0.01", "--out", str(out), "--transient", "0.001", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "--transient: must be >= 0.00166 s" in err and err.count("\n") == 1, err
    assert not out.exists()


def test_record_reader_skips_the_header_comment(tmp_path):
    """``jgear diagnose`` reads a ``jgear simulate`` record (its ``#`` line skipped; the time column is the
    simulation's own, the phase reference of the diagnosis)."""
    import jax
    import jax.numpy as jnp

    from jgear.case import build_mesh, build_model, load_case
    from jgear.discovery._record import read_record

    comments, cols = simulate_cli(tmp_path, "--raw", duration=0.01, transient=None)
    doc = tomllib.loads((tmp_path / "case.toml").read_text())
    doc["record"] = {"file": "record.csv", "sample_rate": FS, "channel": CHANNEL}
    (tmp_path / "case.toml").write_text(tomli_w.dumps(doc))
    case = load_case(tmp_path / "case.toml")
    model = build_model(case, *build_mesh(case))
    known = jax.eval_shape(model.channels, jnp.zeros(1), jnp.zeros((1, model.initial_state().size)))
    record = read_record(case, known, min_revolutions=0.1)
    np.testing.assert_array_equal(record.values, cols[CHANNEL])
    np.testing.assert_array_equal(record.time, cols["time"])


def test_write_csv_comment_and_permissions(tmp_path):
    from jgear.io import write_csv

    path = tmp_path / "t.csv"
    old = os.umask(0o027)
    try:
        write_csv(path, {"time": np.arange(3.0), "x": np.ones(3)}, comment="what was done\nand how")
        assert path.stat().st_mode & 0o777 == 0o640  # the umask's, not mkstemp's 0600
        os.chmod(path, 0o644)
        write_csv(path, {"time": np.arange(2.0)})
        assert path.stat().st_mode & 0o777 == 0o644  # replacing a file keeps its mode
    finally:
        os.umask(old)
    write_csv(path, {"time": np.arange(2.0), "x": np.zeros(2)}, comment="one line")
    assert path.read_text().splitlines() == ["# one line", "time,x", "0,0", "1,0"]


def test_plot_transforms_the_largest_whole_number_of_pinion_revolutions(tmp_path):
    from jgear.plotting import plot_response, whole_revolutions

    assert whole_revolutions(5120, FS, F_P) == (2, 4096)  # 0.1 s at 1500 rpm: 2.5 revolutions -> 2
    assert whole_revolutions(2048, FS, F_P) == (1, 2048)
    assert whole_revolutions(512, FS, F_P) == (0, 512)  # shorter than a revolution: the whole record
    assert whole_revolutions(5000, 12800.0, 30.0) == (11, 4693)  # 426.67 samples per revolution
    t = np.arange(5120) / FS
    dte = 1e-6 * np.sin(2 * np.pi * F_M * t) * (1 + 0.1 * np.sin(2 * np.pi * F_P * t))
    plot_response({"test": (t, dte)}, FS, F_M, F_P, tmp_path / "r.png")
    assert (tmp_path / "r.png").stat().st_size > 1000
