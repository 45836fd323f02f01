"""The command line: the CSV contract, bad input (exit 2, the key named, nothing written), the demo."""

import csv
import math
import subprocess
import sys

import numpy as np
import pytest

from jgear.case import example_case_path
from jgear.cli import main

GOOD = example_case_path().read_text()


def run(tmp_path, text, *extra):
    case = tmp_path / "case.toml"
    case.write_text(text)
    out = tmp_path / "tvms.csv"
    code = main(["stiffness", str(case), "--out", str(out), *extra])
    return code, out


def test_stiffness_csv_contract(tmp_path):
    code, out = run(tmp_path, GOOD, "--plot", str(tmp_path / "tvms.png"))
    assert code == 0
    rows = list(csv.DictReader(out.open()))
    assert list(rows[0]) == ["pinion_angle_deg", "mesh_stiffness", "pairs_in_contact"]
    assert len(rows) == 23 * 64
    angle = np.array([float(r["pinion_angle_deg"]) for r in rows])
    k = np.array([float(r["mesh_stiffness"]) for r in rows])
    assert angle[0] == 0.0 and angle[-1] < 360.0
    assert 2e8 < k.min() < k.max() < 6e8
    assert {r["pairs_in_contact"] for r in rows} == {"1", "2"}
    assert (tmp_path / "tvms.png").stat().st_size > 1000


def replace(key_line, new):
    assert key_line in GOOD
    return GOOD.replace(key_line, new)


@pytest.mark.parametrize(
    "text, message",
    [
        (replace("module = 0.002 ", "module = 0.0 "), "pair.module"),
        (replace("module = 0.002 ", "module = -0.002 "), "pair.module"),
        (replace("face_width = 0.020", "face_width = 0.0"), "pair.face_width"),
        (replace("teeth = [23, 84]", "teeth = [0, 84]"), "pair.teeth"),
        (replace("teeth = [23, 84]", "teeth = [23.5, 84]"), "pair.teeth"),
        (replace("pressure_angle_deg = 20.0", "pressure_angle_deg = 40.0"), "pair.pressure_angle_deg"),
        (replace("pressure_angle_deg = 20.0", "pressure_angle_deg = 8.0"), "pair.pressure_angle_deg"),
        (replace("teeth = [23, 84]", "teeth = [11, 84]").replace("[0.008, 0.030]", "[0.004, 0.030]"),
         "pair.profile_shift"),
        (replace("addendum_coeff = 1.0", "addendum_coeff = 0.4"), "contact ratio"),
        (replace("bore_radius = [0.008, 0.030]", "bore_radius = [0.021, 0.030]"), "pair.bore_radius"),
        (replace("module = 0.002 ", "# module = 0.002 "), "pair.module: missing key"),
        (replace("[pair]", "[pair"), "TOML syntax error"),
        (replace("[pair]", "[pairs]"), "missing table [pair]"),
        (replace("young = 2.06e11", "young = \"steel\""), "pair.young"),
    ],
)
def test_bad_input_exit_2_names_key_writes_nothing(tmp_path, capsys, text, message):
    code, out = run(tmp_path, text)
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and err.count("\n") == 1
    assert not out.exists()
    assert not list(tmp_path.glob(".tvms.csv.*"))


def test_missing_case_file(tmp_path, capsys):
    assert main(["stiffness", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o.csv")]) == 2
    assert "nope.toml" in capsys.readouterr().err


def test_console_script_exit_code(tmp_path):
    case = tmp_path / "bad.toml"
    case.write_text(GOOD.replace("module = 0.002 ", "module = 0.0 "))
    r = subprocess.run([sys.executable, "-m", "jgear.cli", "stiffness", str(case), "--out", str(tmp_path / "o.csv")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "pair.module" in r.stderr


@pytest.mark.slow  # end-to-end, minutes: the second tier (pytest -m slow)
def test_demo_runs(tmp_path, capsys):
    import json

    from jgear.demo import EXAMPLE_RECORD

    assert main(["demo", "--out", str(tmp_path / "demo"), "--record-duration", "0.5"]) == 0
    text = capsys.readouterr().out
    # the demo ends with the diagnosis of its example record: the hidden crack found, located and sized
    report = json.loads((tmp_path / "demo" / "report.json").read_text())
    assert (report["cause"], report["member"], report["tooth"]) == ("tooth_crack", "pinion",
                                                                    EXAMPLE_RECORD["crack_tooth"])
    assert abs(report["parameters"]["depth"] / EXAMPLE_RECORD["crack_depth"] - 1) < 0.2 and report["gain"] > 0
    assert (tmp_path / "demo" / "report.md").exists() and (tmp_path / "demo" / "report_spectrum.png").exists()
    assert "most likely cause" in text
    assert "ISO 6336-1" in text and "mesh frequency" in text
    assert (tmp_path / "demo" / "mesh_stiffness.png").exists()
    assert (tmp_path / "demo" / "response.png").stat().st_size > 1000
    assert "RMS pinion y acceleration" in text
    rows = (tmp_path / "demo" / "tvms.csv").read_text().splitlines()
    assert len(rows) == 1 + 23 * 64 and not math.isnan(float(rows[1].split(",")[1]))


CRACK = GOOD + """
[[fault]]
kind = "crack"
member = "pinion"
tooth = 3
depth = 1.5e-3
angle_deg = 45.0

[[fault]]
kind = "pitting"
member = "gear"
tooth = 10
position = 3.0e-3
length = 1.0e-3
width = 5e-3
depth = 2e-4
"""


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_stiffness_with_faults_matches_the_api(tmp_path):
    import jax

    from jgear.faults import RectangularPit, RootCrack
    from jgear.stiffness import MeshStiffness

    code, out = run(tmp_path, CRACK)
    assert code == 0
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    pair = __import__("jgear.case").case.load_case(example_case_path()).pair
    mesh = MeshStiffness(pair, faults=(RootCrack("pinion", 3, 1.5e-3, math.radians(45)),
                                       RectangularPit("gear", 10, 3e-3, 1e-3, 5e-3, 2e-4, 0.01)))
    k = np.asarray(jax.jit(lambda m: m.revolution(64))(mesh)[1])
    np.testing.assert_allclose(data[:, 1], k, rtol=1e-9)


def test_profile_errors_write_the_transmission_error(tmp_path):
    text = GOOD + '\n[[fault]]\nkind = "tip_relief"\nmember = "pinion"\namount = 10e-6\nlength = 1e-3\n'
    code, out = run(tmp_path, text)
    assert code == 0
    rows = list(csv.DictReader(out.open()))
    assert list(rows[0])[-1] == "static_transmission_error"
    assert 1e-6 < float(rows[0]["static_transmission_error"]) < 1e-5


def fault_case(old, new):
    assert old in CRACK
    return CRACK.replace(old, new)


@pytest.mark.parametrize(
    "text, message",
    [
        (fault_case("depth = 1.5e-3", "depth = 6e-3"), "fault[0].depth: a crack of 0.006 m"),
        (fault_case("depth = 1.5e-3", "depth = -1e-3"), "fault[0].depth: must be >= 0"),
        (fault_case("depth = 1.5e-3", "# depth"), "fault[0].depth: missing key"),
        (fault_case("angle_deg = 45.0", "angle_deg = 120.0"), "fault[0].angle_deg"),
        (fault_case("tooth = 3", "tooth = 23"), "fault[0].tooth: must lie in [0, 22]"),
        (fault_case('kind = "crack"', 'kind = "crak"'), "fault[0].kind: must be one of"),
        (fault_case('member = "pinion"', 'member = "wheel"'), "fault[0].member: must be 'pinion' or 'gear'"),
        (fault_case("angle_deg = 45.0", "angle = 45.0"), "fault[0].angle: unknown key"),
        (fault_case("width = 5e-3", "width = 25e-3"), "fault[1].width: the pit spans"),
        (fault_case("position = 3.0e-3", "position = 0.5e-3"), "fault[1].position: the pit spans heights"),
        (fault_case("depth = 2e-4", "depth = 3e-3"), "fault[1].depth: the pit depth"),
        (GOOD.replace("pinion_torque = 20.0", "# no torque") + '[[fault]]\nkind = "profile_error"\nmember = "gear"\n'
         'amplitude = 5e-6\n', "operating.pinion_torque"),
    ],
)
def test_bad_faults_exit_2_name_the_key(tmp_path, capsys, text, message):
    code, out = run(tmp_path, text)
    err = capsys.readouterr().err
    assert code == 2, err
    assert message in err and err.count("\n") == 1
    assert not out.exists()


def simulate_run(tmp_path, text, *extra):
    case = tmp_path / "case.toml"
    case.write_text(text)
    out = tmp_path / "response.csv"
    return main(["simulate", str(case), "--out", str(out), *extra]), out


def test_simulate_csv_contract(tmp_path):
    code, out = simulate_run(tmp_path, CRACK, "--duration", "0.01", "--plot", str(tmp_path / "response.png"))
    assert code == 0
    assert (tmp_path / "response.png").stat().st_size > 1000
    lines = out.read_text().splitlines()
    assert lines[0].startswith("# jgear acquisition") and "decimated" in lines[0]  # the filter applied is stated
    rows = list(csv.DictReader(line for line in lines if not line.startswith("#")))
    assert len(rows) == 512
    for key in ("time", "pinion_y_acceleration", "dynamic_mesh_force", "dte"):
        assert key in rows[0]
    assert float(rows[1]["time"]) - float(rows[0]["time"]) == pytest.approx(1 / 51200)
    force = np.array([float(r["dynamic_mesh_force"]) for r in rows])
    assert 0.3 * 925 < force.mean() < 1.7 * 925  # the mean mesh force is the load T/r_b1


@pytest.mark.slow  # ~15-25 s: the default tier's 10 minutes (README, "Tests")
def test_simulate_from_the_compilation_cache_writes_the_compiled_record(tmp_path):
    """A second ``jgear simulate`` of a case reads every program of the record (the small ones too) from the
    persistent compilation cache the first filled, and writes the first's bytes."""
    import os

    case = tmp_path / "case.toml"
    case.write_text(GOOD)
    cache = tmp_path / "cache"
    records = []
    for i in range(2):
        out = tmp_path / f"r{i}.csv"
        r = subprocess.run([sys.executable, "-m", "jgear.cli", "simulate", str(case), "--duration", "0.01", "--out",
                            str(out), "--quiet"], capture_output=True, text=True,
                           env=dict(os.environ, JGEAR_CACHE_DIR=str(cache)))
        assert r.returncode == 0, r.stderr
        records.append(out.read_bytes())
        if i == 0:
            entries = sorted(cache.iterdir())
    assert records[0] == records[1]
    assert len(entries) > 10 and sorted(cache.iterdir()) == entries  # all kept by the first run, none added after


@pytest.mark.parametrize(
    "text, extra, message",
    [
        (GOOD, ("--duration", "0.001"), "--duration: must be at least one mesh period"),
        (GOOD, ("--duration", "0.01", "--sample-rate", "1000"), "--sample-rate: must be at least twice"),
        (GOOD.replace("mass = [0.22, 1.9]", "mass = [0.0, 1.9]"), ("--duration", "0.01"), "pair.mass"),
        (GOOD.replace("stiffness = 1.0e8", "stiffness = -1.0e8"), ("--duration", "0.01"), "support.stiffness"),
        (GOOD.replace("damping = 1.0e3", "damping = -1.0e3"), ("--duration", "0.01"), "support.damping: must be >= 0"),
        (GOOD.replace("pinion_speed_rpm = 1500.0", "pinion_speed_rpm = 1e9"), ("--duration", "0.01"),
         "operating.pinion_speed_rpm: 1e+09 rpm is a pitch-line speed"),
    ],
)
def test_simulate_bad_input(tmp_path, capsys, text, extra, message):
    code, out = simulate_run(tmp_path, text, *extra)
    err = capsys.readouterr().err
    assert code == 2 and message in err, err
    assert not out.exists()


def test_helical_case_runs_every_command_with_slices_and_bad_slices_exit_2(tmp_path, capsys):
    """``helix_angle_deg`` in the case file. The stiffness equals the API's sliced MeshStiffness
    (``[pair] slices``, default 20 for helical pairs); ``slices = 0`` exits 2 naming ``pair.slices``."""
    import jax

    from jgear.case import load_case
    from jgear.stiffness import MeshStiffness

    text = replace("helix_angle_deg = 0.0 ", "helix_angle_deg = 15.0\nslices = 6\n#")
    code, out = run(tmp_path, text)
    assert code == 0
    k = np.array([float(r["mesh_stiffness"]) for r in csv.DictReader(out.open())])
    case = load_case(tmp_path / "case.toml")
    theta, ref, _ = jax.jit(lambda m: m.revolution(64))(MeshStiffness(case.pair, n_slices=6))
    np.testing.assert_allclose(k, np.asarray(ref), rtol=1e-9)
    assert k.max() / k.min() < 1.2  # the helical overlap smooths the spur pair's 1 ↔ 2 pair jumps (ratio ~1.6)
    response = tmp_path / "r.csv"
    assert main(["simulate", str(tmp_path / "case.toml"), "--duration", "0.01", "--out", str(response)]) == 0
    assert response.exists()
    code, out = run(tmp_path, text.replace("slices = 6", "slices = 0"))
    assert code == 2 and "pair.slices" in capsys.readouterr().err
