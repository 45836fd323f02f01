"""`jgear diagnose` on a train case with a [baseline]: records as they come (headerless volts + tachometer) from
the independent generator of tests/train_truth.py, the report and its figures, and bad input named before the work
with nothing written."""

from __future__ import annotations

import json

import numpy as np
import pytest
import train_truth as tt
from cli_checks import bad_input
from train_cases import STAGE

from jgear.cli import main

SENS = 1.0197e-3
RIG = tt.make_rig(rig_seed=7, channels=2)
TRAIN = STAGE.format(z1=32, z2=96) + STAGE.format(z1=48, z2=80) + """
[operating]
input_speed_rpm = 2100.0
input_torque = 15.0
"""


def _table(name, file, channels=("a", "b")):
    cols = ", ".join(f'"{c}"' for c in (*channels, "tach"))
    chans = ", ".join(f'"{c}"' for c in channels)
    return (f'\n[{name}]\nfile = "{file}"\nsample_rate = {tt.FS}\ncolumns = [{cols}]\nchannel = [{chans}]\n'
            f'sensitivity = {SENS}\ntachometer = {{ column = "tach", pulses_per_rev = 10, shaft = "input" }}\n')


def _write(path, values, angle):
    """Headerless whitespace columns in volts; a tachometer whose rising mid-level crossings are at θ = 2πk/10."""
    tach = 2.5 + 2.5 * np.tanh(4 * np.sin(10 * angle))
    np.savetxt(path, np.column_stack([*(values * SENS), tach]), fmt="%.6e")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("train")
    base = tt.synthesise(RIG, 2.0, 34.6, seed=1, snr_db=20.0, start_angle=0.0)
    ecc = tt.Eccentricity(gear=2, e=60e-6, am=0.12, psi=0.8)
    rec = tt.synthesise(RIG, 2.0, 35.3, seed=2, faults=(ecc,), snr_db=20.0, start_angle=0.0)
    _write(folder / "base line.txt", base[0], base[2])
    _write(folder / "record.txt", rec[0], rec[2])
    return folder


def _case(folder, text, name="case.toml"):
    path = folder / name
    path.write_text(text)
    return path


def test_diagnose_train_names_the_eccentric_gear_and_writes_the_report(files, tmp_path, capsys):
    case = _case(files, TRAIN + _table("record", "record.txt") + _table("baseline", "base line.txt"))
    out = tmp_path / "report.json"
    assert main(["diagnose", str(case), "--out", str(out), "--report", str(tmp_path / "report.md"), "--quiet"]) == 0
    r = json.loads(out.read_text())
    assert (r["cause"], r["stage"], r["member"], r["teeth"], r["shaft"]) == (
        "gear_eccentricity", 2, "pinion", 48, "idler")
    assert r["gain"] > 0 and r["findings"][0]["significant"]
    # 60 µm injected at the generator's module (3 mm); the amplitude follows from the phase index through the case's
    # base radius / teeth = module·cos α / 2 (2 mm here), so 40 µm
    assert r["parameters"]["amplitude"] == pytest.approx(60e-6 * 2 / 3, rel=0.3)
    for name in ("report.md", "report_orders.png", "report_tsa.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert "gear_eccentricity" in capsys.readouterr().out


_bad = bad_input


def test_a_train_without_a_baseline_is_an_error(files, tmp_path, capsys):
    case = _case(files, TRAIN + _table("record", "record.txt"), "nobase.toml")
    _bad(capsys, ["diagnose", case, "--out", tmp_path / "r.json"], "baseline", "[baseline]")
    assert list(tmp_path.iterdir()) == []


def test_baseline_with_other_channels_is_an_error(files, tmp_path, capsys):
    other = files / "other.txt"
    if not other.exists():
        (files / "other.txt").write_text((files / "base line.txt").read_text())
    case = _case(files, TRAIN + _table("record", "record.txt") + _table("baseline", "other.txt", ("a", "c")),
                 "chans.toml")
    _bad(capsys, ["diagnose", case, "--out", tmp_path / "r.json"], "baseline.channel")
    assert list(tmp_path.iterdir()) == []


def test_report_into_a_folder_is_refused_before_the_work(files, tmp_path, capsys):
    case = _case(files, TRAIN + _table("record", "record.txt") + _table("baseline", "base line.txt"), "dir.toml")
    (tmp_path / "report.md").mkdir()
    _bad(capsys, ["diagnose", case, "--out", tmp_path / "r.json", "--report", tmp_path / "report.md"], "--report")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.md"]
