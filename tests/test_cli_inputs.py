"""The command line tells the truth about its input: unknown keys, bad arguments, outputs that cannot be written and
absurd models are one line naming the key or option (exit 2, nothing written, no traceback); long work reports
its stages on stderr; ``--help`` is fast."""

import os
import subprocess
import sys
import time

import pytest
from cli_checks import bad_input

from jgear.case import example_case_path
from jgear.cli import main

GOOD = example_case_path().read_text()


def _case(tmp_path, text=GOOD, name="case.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


_bad = bad_input


def _nothing_written(folder, *keep):
    left = sorted(p.name for p in folder.rglob("*") if p.name not in keep)
    assert not left, left


def replace(old, new):
    assert old in GOOD
    return GOOD.replace(old, new)


@pytest.mark.parametrize(
    "text, expected",
    [
        # a misspelled optional key would silently keep its default (here the addendum of 1.0)
        (replace("addendum_coeff = 1.0", "addendum_coef = 1.25"), ["pair.addendum_coef", "unknown key",
                                                                   "did you mean 'addendum_coeff'"]),
        (replace("[operating]", "[operatin]"), ["operatin", "unknown table", "did you mean [operating]"]),
        (GOOD + "\n[housing]\nmass = 3.0\n", ["housing", "unknown table", "known: pair, support"]),
        (replace("[operating]", "[operating]\npinion_torq = 25.0"), ["operating.pinion_torq", "pinion_torque"]),
        (replace("[support]", "[support]\nstifness = 2e8"), ["support.stifness", "did you mean 'stiffness'"]),
        # a single [fault] table (not an array of tables) is not a fault list
        (GOOD + '\n[fault]\nkind = "crack"\nmember = "pinion"\ntooth = 0\ndepth = 1e-3\n',
         ["fault: expected an array of tables [[fault]]"]),
        ("fault = 3\n" + GOOD, ["fault: expected an array of tables"]),
        # below [operating], TOML puts the key into that table: named as such, with the hint
        (GOOD + "\nfault = 3\n", ["operating.fault: unknown key", "[[fault]]"]),
        (GOOD + '\n[record]\nfile = "r.csv"\nsample_rate = 51200.0\nchannel = "pinion_y_acceleration"\nsensor = 1\n',
         ["record.sensor", "unknown key"]),
    ],
    ids=["pair-key", "table", "top-table", "operating-key", "support-key", "fault-table", "fault-number",
         "fault-in-operating", "record-key"],
)
def test_unknown_or_misspelled_keys_are_errors(tmp_path, capsys, text, expected):
    case = _case(tmp_path, text)
    _bad(capsys, ["stiffness", case, "--out", tmp_path / "o.csv"], *expected)
    _nothing_written(tmp_path, "case.toml")


@pytest.mark.parametrize(
    "text, expected",
    [
        (replace("teeth = [23, 84]", "teeth = [23, 100000]"), ["pair.teeth", "<= 1000"]),
        (GOOD + '\n[[fault]]\nkind = "crack"\nmember = "pinion"\ntooth = 0\ndepth = 1e-3\nangle_deg = 90.0\n',
         ["fault[0].angle_deg", "(0, 75]"]),
    ],
    ids=["teeth", "crack-angle"],
)
def test_absurd_models_are_bounded(tmp_path, capsys, text, expected):
    case = _case(tmp_path, text)
    _bad(capsys, ["stiffness", case, "--out", tmp_path / "o.csv"], *expected)
    _nothing_written(tmp_path, "case.toml")


@pytest.mark.parametrize("per_pitch", ["0", "-3", "1", "100000"])
def test_per_pitch_out_of_range(tmp_path, capsys, per_pitch):
    case = _case(tmp_path)
    _bad(capsys, ["stiffness", case, "--out", tmp_path / "o.csv", "--per-pitch", per_pitch], "--per-pitch")
    _nothing_written(tmp_path, "case.toml")


def test_outputs_are_checked_before_the_work(tmp_path, capsys):
    case = _case(tmp_path)
    (tmp_path / "adir").mkdir()
    _bad(capsys, ["stiffness", case, "--out", tmp_path / "adir"], "--out", "is a folder")
    _bad(capsys, ["stiffness", case, "--out", case], "--out", "would overwrite the case file")
    _bad(capsys, ["stiffness", case, "--out", tmp_path / "o.csv", "--plot", tmp_path / "o.csv"], "--plot",
         "would overwrite --out")
    (tmp_path / "afile").write_text("x")
    _bad(capsys, ["stiffness", case, "--out", tmp_path / "afile" / "o.csv"], "--out", "is a file, not a folder")
    _nothing_written(tmp_path, "case.toml", "adir", "afile")


def test_every_output_may_go_into_a_new_folder(tmp_path):
    """--out and --plot alike: a missing folder is made (before, --plot into one was a traceback)."""
    case = _case(tmp_path)
    out, plot = tmp_path / "new" / "o.csv", tmp_path / "figures" / "deep" / "o.png"
    assert main(["stiffness", str(case), "--out", str(out), "--plot", str(plot), "--per-pitch", "8"]) == 0
    assert out.stat().st_size > 100 and plot.stat().st_size > 1000
    assert not list(tmp_path.rglob(".*.tmp")) and not list(tmp_path.rglob(".o.*"))


def test_failure_after_the_work_leaves_nothing(tmp_path, capsys, monkeypatch):
    """An error while writing the second output removes the first and the folders made for them."""
    import jgear.plotting

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(jgear.plotting, "plot_mesh_stiffness", broken)
    case = _case(tmp_path)
    with pytest.raises(OSError):
        main(["stiffness", str(case), "--out", str(tmp_path / "a" / "o.csv"), "--plot", str(tmp_path / "b" / "o.png"),
              "--per-pitch", "8"])
    _nothing_written(tmp_path, "case.toml")


def test_replaced_files_keep_their_permissions(tmp_path):
    case = _case(tmp_path)
    out = tmp_path / "o.csv"
    out.write_text("old")
    os.chmod(out, 0o644)
    assert main(["stiffness", str(case), "--out", str(out), "--per-pitch", "8"]) == 0
    assert out.read_text() != "old" and (out.stat().st_mode & 0o777) == 0o644
    new = tmp_path / "new.csv"
    old_umask = os.umask(0o022)
    try:
        assert main(["stiffness", str(case), "--out", str(new), "--per-pitch", "8"]) == 0
    finally:
        os.umask(old_umask)
    assert (new.stat().st_mode & 0o777) == 0o644  # what the umask gives a new file, not mkstemp's 0600


def test_record_errors_do_not_echo_the_file(tmp_path, capsys):
    """A record that is not a CSV (here a file holding a secret) is described, not quoted."""
    secret = "AKIAIOSFODNN7EXAMPLE password=hunter2"
    (tmp_path / "record.csv").write_text(secret + "\n1,2\n")
    text = GOOD + '\n[record]\nfile = "record.csv"\nsample_rate = 51200.0\nchannel = "pinion_y_acceleration"\n'
    case = _case(tmp_path, text)
    err = _bad(capsys, ["diagnose", case, "--out", tmp_path / "r.json", "--quiet"], "record.csv", "header")
    assert "hunter2" not in err and "AKIA" not in err
    (tmp_path / "record.csv").write_text("time,pinion_y_acceleration\n0,1\n1e-5,hunter2\n")
    err = _bad(capsys, ["diagnose", case, "--out", tmp_path / "r.json", "--quiet"], "not a number")
    assert "hunter2" not in err


def test_stages_are_reported_on_stderr_and_quiet_silences_them(tmp_path, capsys):
    from jgear.io import progress, stage

    with progress():
        stage("calibrating")
    assert "calibrating" in capsys.readouterr().err
    with progress(enabled=False):
        stage("calibrating")
    stage("outside any progress block: the library is silent")
    assert capsys.readouterr().err == ""


def test_help_is_fast_from_a_cold_process():
    """--help imports no JAX (measured 0.2 s; the bound leaves room for a loaded machine)."""
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "jgear.cli", "--help"], capture_output=True, text=True, timeout=60)
    elapsed = time.perf_counter() - t0
    assert r.returncode == 0 and "diagnose" in r.stdout
    code = "import sys, jgear.cli; sys.exit('jax' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0, "importing the CLI imported JAX"
    assert elapsed < 5.0


def test_zero_support_damping_is_accepted_as_the_models_accept_it(tmp_path):
    """docs/dynamics.md: a zero damping is accepted (an undamped support); a negative one is an error."""
    from jgear.case import build_mesh, build_model, load_case

    case = load_case(_case(tmp_path, replace("damping = 1.0e3", "damping = 0.0")))
    model = build_model(case, *build_mesh(case))
    assert float(abs(model.support_damping).max()) == 0.0


@pytest.mark.parametrize("command", ["diagnose", "update"])
def test_outputs_of_long_commands_are_checked_before_the_work(tmp_path, capsys, command):
    """diagnose/update --report or --out naming a folder fail at once (before, diagnose ran 280 s and left its
    report.json and figures; update wrote updated.toml and the figures, then a traceback)."""
    text = GOOD + '\n[record]\nfile = "record.csv"\nsample_rate = 51200.0\nchannel = "pinion_y_acceleration"\n'
    case = _case(tmp_path, text)
    (tmp_path / "taken").mkdir()
    extra = ["--frf", tmp_path / "frf.uff"] if command == "update" else []
    t0 = time.perf_counter()
    _bad(capsys, [command, case, *extra, "--out", tmp_path / "o.out", "--report", tmp_path / "taken", "--quiet"],
         "--report", "is a folder")
    _bad(capsys, [command, case, *extra, "--out", tmp_path / "taken", "--quiet"], "--out", "is a folder")
    _bad(capsys, [command, case, *extra, "--out", tmp_path / "r.md", "--report", tmp_path / "r.md", "--quiet"],
         "would overwrite --out")
    assert time.perf_counter() - t0 < 30.0  # no model was built
    _nothing_written(tmp_path, "case.toml", "taken")


def test_a_missing_optional_extra_is_named(tmp_path, capsys, monkeypatch):
    """Without the `sweep` extra, `jgear sweep` says which extra to install (one line, exit 2), not a traceback."""
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "xarray" else real(name, *a))
    _bad(capsys, ["sweep", tmp_path / "s.toml", "--out", tmp_path / "db.zarr"], "xarray", "pip install 'jgear[sweep]'")
    _nothing_written(tmp_path)


def test_compliance_and_demo_outputs_are_checked_first(tmp_path, capsys):
    case = _case(tmp_path)
    (tmp_path / "adir").mkdir()
    _bad(capsys, ["compliance", case, "--member", "pinion", "--out", tmp_path / "adir"], "--out", "is a folder")
    (tmp_path / "afile").write_text("x")
    _bad(capsys, ["demo", "--out", tmp_path / "afile"], "--out", "is a file")
    _nothing_written(tmp_path, "case.toml", "adir", "afile")


def test_the_library_functions_behind_the_commands_name_their_parameters(tmp_path):
    """The commands are thin shells over library functions (``stiffness_files``, ``simulate_files``,
    ``update_files``): called from Python, their errors name the parameters; the command line names its options."""
    from jgear.case import simulate_files, stiffness_files
    from jgear.errors import JGearError
    from jgear.updating import update_files

    case = _case(tmp_path)
    out = tmp_path / "out.csv"
    for call, words in ((lambda: stiffness_files(case, out, per_pitch=1), "per_pitch: must be an integer"),
                        (lambda: simulate_files(case, out, duration=-1.0), "duration: must be a finite number > 0"),
                        (lambda: simulate_files(case, out, 0.01, sample_rate=0.0), "sample_rate: must be"),
                        (lambda: update_files(case, case, out, bearings=0), "bearings: must be >= 1"),
                        (lambda: update_files(case, case, out, member="idler"), "member: one of pinion, gear")):
        with pytest.raises(JGearError, match=words):
            call()
    assert main(["simulate", str(case), "--out", str(out), "--duration", "0.01", "--sample-rate", "0"]) == 2
    _nothing_written(tmp_path, "case.toml")
