"""Records as they come (design.md, "Gear trains, real records, baselines"): headerless text, CSV with a header, zip
archives, several channels in volts, a tachometer; the pulse detection and checks of jgear.signals._tachometer and
the shaft angle they give; one check on a real PHM 2009 record (skipped when ../shared/data/phm09 is absent).

Synthetic records: a two-stage train (32/96, 48/80) at 2400 rpm input, sampled at 20 kHz, a tachometer of 10 pulses
per input revolution (2.5 + 2.5 tanh(4 sin(10 θ)) V: its rising mid-level crossings are at θ = 2πk/10 exactly)."""

import gzip
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest
from train_cases import TWO_STAGES

from jgear.case import load_case
from jgear.discovery._record import MeasuredRecord, measured_settings, read_measured
from jgear.errors import CaseError, JGearError
from jgear.signals import check_pulses, check_speed, detect_pulses, measured_speed_hz, tachometer_angle

PHM09 = Path(__file__).resolve().parents[2] / "shared" / "data" / "phm09"
FS = 20000.0
PPR = 10
F_IN = 40.0  # Hz: 2400 rpm
SENS = 1.0197e-3  # V per m/s^2
PHI0 = 0.7  # rad: the input shaft's angle at t = 0 (the first pulse is not at sample 0)

TRAIN = TWO_STAGES + """
[operating]
input_speed_rpm = {rpm}
input_torque = 15.0
"""
COLUMNS = ("input_housing", "output_housing", "tachometer")


def record_table(file, name="record", columns=True, sensitivity=True, tachometer=True, **extra):
    lines = [f"[{name}]", f'file = "{file}"', f"sample_rate = {FS}",
             'channel = ["input_housing", "output_housing"]', 'locations = ["input", "output"]']
    if columns:
        lines.append("columns = [" + ", ".join(f'"{c}"' for c in COLUMNS) + "]")
    if sensitivity:
        lines.append(f"sensitivity = {SENS}")
    if tachometer:
        lines.append(f'tachometer = {{ column = "tachometer", pulses_per_rev = {PPR}, shaft = "input" }}')
    lines += [f"{k} = {v}" for k, v in extra.items()]
    return "\n" + "\n".join(lines) + "\n"


def write_case(tmp_path, *tables, rpm=2400.0):
    path = tmp_path / "case.toml"
    path.write_text(TRAIN.format(rpm=rpm) + "".join(tables))
    return load_case(path)


def synthetic(duration=0.5, fs=FS, theta=None):
    """(t, theta, columns (n, 3) in volts): housing accelerations of the two meshes (m/s^2 times SENS) and the
    tachometer."""
    t = np.arange(int(round(duration * fs))) / fs
    if theta is None:
        theta = 2 * np.pi * F_IN * t + PHI0
    a_in = 30.0 * np.sin(32 * theta) + 5.0 * np.sin(theta)  # stage-1 mesh (32 per input revolution)
    a_out = 20.0 * np.sin(16 * theta + 0.4)  # stage-2 mesh (48/3 = 16 per input revolution)
    tach = 2.5 + 2.5 * np.tanh(4 * np.sin(PPR * theta))
    return t, theta, np.column_stack([SENS * a_in, SENS * a_out, tach])


def true_pulses(theta, t):
    """The times of the rising crossings of sin(PPR θ) (θ increasing), by linear interpolation of θ (exact for a
    constant speed)."""
    k = np.arange(np.ceil(theta[0] * PPR / (2 * np.pi)), np.floor(theta[-1] * PPR / (2 * np.pi)) + 1)
    return np.interp(k * 2 * np.pi / PPR, theta, t)


def write_text(path, data, sep="  ", crlf=True, header=None):
    end = "\r\n" if crlf else "\n"
    rows = [sep.join(f"{v: .7e}" for v in row) for row in data]
    text = (header + end if header else "") + end.join(rows) + end
    if path.name.endswith(".gz"):
        path.write_bytes(gzip.compress(text.encode()))
    elif path.suffix == ".zip":
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(path.stem + ".txt", text)
    else:
        path.write_text(text, newline="")
    return path


# --- formats -----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name, sep", [("rec.txt", "  "), ("rec.dat", ","), ("rec.dat", "\t"),
                                       ("spur 3_40hz_High_1.zip", "  ")])
def test_headerless_formats(tmp_path, name, sep):
    t, theta, data = synthetic()
    write_text(tmp_path / name, data, sep=sep)
    r = read_measured(write_case(tmp_path, record_table(name)))
    assert isinstance(r, MeasuredRecord)
    assert r.channels == ("input_housing", "output_housing") and r.locations == ("input", "output")
    assert r.sample_rate == FS and r.values.shape == (2, r.n) and r.time.shape == (r.n,)
    assert r.pulses_per_rev == PPR and r.tachometer_shaft == "input" and r.table == "record"
    # cropped to the pulses: the first kept sample is the first at or after the first pulse
    p = true_pulses(theta, t)
    assert r.first_sample == int(np.ceil(p[0] * FS))
    assert r.n == int(np.floor(p[-1] * FS)) - r.first_sample + 1
    assert r.pulse_times.size == p.size and -1 / FS < r.pulse_times[0] <= 1e-12
    assert r.time[0] == 0.0 and np.allclose(np.diff(r.time), 1 / FS)
    # volts / sensitivity: m/s^2, exactly the division of the parsed volts
    volts = np.loadtxt(tmp_path / name if not name.endswith(".zip") else
                       zipfile.ZipFile(tmp_path / name).open("spur 3_40hz_High_1.txt"),
                       delimiter="," if sep == "," else None)
    kept = slice(r.first_sample, r.first_sample + r.n)
    np.testing.assert_array_equal(r.values, volts[kept, :2].T / SENS)
    assert np.allclose(r.channel("output_housing"), 20.0 * np.sin(16 * theta[kept] + 0.4), atol=1e-4)
    assert r.shaft_speed_hz("input") == pytest.approx(F_IN, rel=1e-6)
    assert r.shaft_speed_hz("idler") == pytest.approx(F_IN / 3, rel=1e-6)
    assert r.shaft_speed_hz("output") == pytest.approx(F_IN / 5, rel=1e-6)
    # the shaft angles: 0 at the first pulse; every shaft from the tachometer's by the tooth ratios
    true = theta[kept] - 2 * np.pi * np.ceil(PHI0 * PPR / (2 * np.pi)) / PPR
    assert np.max(np.abs(r.angle("input") - true)) < 1e-3
    np.testing.assert_allclose(r.angle("idler"), r.angle("input") / 3, rtol=1e-15)
    np.testing.assert_allclose(r.angle("output"), r.angle("input") / 5, rtol=1e-15)
    assert not r.values.flags.writeable and not r.time.flags.writeable and not r.pulse_times.flags.writeable


def test_csv_with_header_and_gzip(tmp_path):
    t, theta, data = synthetic()
    header = "time," + ",".join(COLUMNS)
    rows = np.column_stack([t, data])
    write_text(tmp_path / "rec.csv", rows, sep=",", crlf=False, header=header)
    write_text(tmp_path / "rec.csv.gz", rows, sep=",", crlf=False, header=header)
    a = read_measured(write_case(tmp_path, record_table("rec.csv", columns=False)))
    b = read_measured(write_case(tmp_path, record_table("rec.csv.gz", columns=False)))
    np.testing.assert_array_equal(a.values, b.values)
    with zipfile.ZipFile(tmp_path / "rec csv.zip", "w") as z:  # a .csv in a zip is read with its header
        z.write(tmp_path / "rec.csv", "rec.csv")
    c = read_measured(write_case(tmp_path, record_table("rec csv.zip", columns=False)))
    np.testing.assert_array_equal(a.values, c.values)
    assert c.source.endswith("rec csv.zip (rec.csv)")
    assert a.first_sample == b.first_sample and a.pulse_times.size == true_pulses(theta, t).size
    # a header whose columns disagree with record.columns
    bad = write_case(tmp_path, record_table("rec.csv", columns=True).replace('"tachometer"]', '"tach"]')
                     .replace('column = "tachometer"', 'column = "tach"'))
    with pytest.raises(CaseError, match=r"record\.columns: .* differ from the header"):
        read_measured(bad)


def test_a_csv_without_the_channel_names_it(tmp_path):
    t, _, data = synthetic()
    write_text(tmp_path / "rec.csv", np.column_stack([t, data]), sep=",", crlf=False,
               header="time,input_housing,gearbox,tachometer")
    with pytest.raises(CaseError, match=r"no column 'output_housing' \(record\.channel\)"):
        read_measured(write_case(tmp_path, record_table("rec.csv", columns=False)))


def test_relative_file_with_spaces_is_relative_to_the_case(tmp_path, monkeypatch):
    _, _, data = synthetic()
    (tmp_path / "data dir").mkdir()
    write_text(tmp_path / "data dir" / "my record 1.txt", data)
    case = write_case(tmp_path, record_table("data dir/my record 1.txt"))
    monkeypatch.chdir("/")
    assert read_measured(case).source == str(tmp_path / "data dir" / "my record 1.txt")


def test_baseline_table_is_read_alike(tmp_path):
    _, _, data = synthetic()
    write_text(tmp_path / "a.txt", data)
    write_text(tmp_path / "b.txt", 2 * data)
    case = write_case(tmp_path, record_table("a.txt"), record_table("b.txt", name="baseline"))
    r, b = read_measured(case), read_measured(case, "baseline")
    assert b.table == "baseline" and b.source.endswith("b.txt")
    np.testing.assert_allclose(b.values, 2 * r.values, rtol=1e-6)
    with pytest.raises(CaseError, match=r"baseline: missing table \[baseline\]"):
        read_measured(write_case(tmp_path, record_table("a.txt")), "baseline")


def test_tachometer_on_another_shaft(tmp_path):
    """The synthetic tachometer read as 30 pulses per idler revolution: the same angles, by the tooth ratio 32/96."""
    t, theta, data = synthetic()
    write_text(tmp_path / "a.txt", data)
    on_input = read_measured(write_case(tmp_path, record_table("a.txt")))
    on_idler = read_measured(write_case(tmp_path, record_table("a.txt").replace(
        f'pulses_per_rev = {PPR}, shaft = "input"', f'pulses_per_rev = {3 * PPR}, shaft = "idler"')))
    assert on_idler.tachometer_shaft == "idler" and on_idler.shaft_speed_hz("input") == pytest.approx(F_IN)
    np.testing.assert_allclose(on_idler.angle("input"), on_input.angle("input"), rtol=1e-12, atol=1e-12)
    with pytest.raises(CaseError, match=r"operating\.input_speed_rpm: nominal 2000 rpm, but the tachometer .*on the "
                                        r"idler shaft\) measures 2400 rpm .*turns at 0.333333x"):
        read_measured(write_case(tmp_path, record_table("a.txt").replace(
            f'pulses_per_rev = {PPR}, shaft = "input"', f'pulses_per_rev = {3 * PPR}, shaft = "idler"'), rpm=2000.0))


def test_without_sensitivity_and_tachometer(tmp_path):
    t, _, data = synthetic()
    write_text(tmp_path / "a.txt", data)
    r = read_measured(write_case(tmp_path, record_table("a.txt", sensitivity=False, tachometer=False)))
    assert r.n == t.size and r.first_sample == 0 and r.pulse_times is None
    np.testing.assert_allclose(r.values[0], data[:, 0], rtol=1e-7)  # the file's unit
    with pytest.raises(CaseError, match=r"record\.tachometer: missing key"):
        r.angle("input")


def test_min_revolutions(tmp_path):
    _, _, data = synthetic(duration=0.3)
    write_text(tmp_path / "a.txt", data)
    case = write_case(tmp_path, record_table("a.txt"))
    assert read_measured(case, min_revolutions=10).n > 0
    with pytest.raises(CaseError, match="input-shaft revolutions"):
        read_measured(case, min_revolutions=20)


# --- bad files ---------------------------------------------------------------------------------------------------


def _read_error(tmp_path, data=None, name="rec.txt", table=None, rpm=2400.0, edit=None) -> str:
    if data is None:
        data = synthetic()[2]
    if name is not None:
        write_text(tmp_path / name, data)
    if edit is not None:
        edit(tmp_path / name)
    with pytest.raises(CaseError) as e:
        read_measured(write_case(tmp_path, table or record_table(name), rpm=rpm))
    return str(e.value)


def test_zip_with_two_files(tmp_path):
    with zipfile.ZipFile(tmp_path / "two.zip", "w") as z:
        z.writestr("a.txt", "1 2 3\n")
        z.writestr("b.txt", "1 2 3\n")
    message = _read_error(tmp_path, name=None, table=record_table("two.zip"))
    assert "two.zip" in message and "holds 2 files" in message and "record.file" in message


def test_zip_that_is_not_a_zip(tmp_path):
    (tmp_path / "bad.zip").write_bytes(b"not a zip")
    assert "not a valid zip file" in _read_error(tmp_path, name=None, table=record_table("bad.zip"))


def test_nan_cell_names_the_first_bad_row(tmp_path):
    def edit(path):
        lines = path.read_text().splitlines()
        for row in (1234, 2000):
            cells = lines[row - 1].split()
            cells[1] = "nan"
            lines[row - 1] = "  ".join(cells)
        path.write_text("\n".join(lines) + "\n")
    message = _read_error(tmp_path, edit=edit)
    assert "rec.txt" in message and "'output_housing'" in message and "data row 1234 (line 1234)" in message
    assert "NaN and inf" in message


def test_text_and_inf_cells(tmp_path):
    def edit(path, value, row=77, col=2):
        lines = path.read_text().splitlines()
        cells = lines[row - 1].split()
        cells[col] = value
        lines[row - 1] = "  ".join(cells)
        path.write_text("\n".join(lines) + "\n")
    message = _read_error(tmp_path, edit=lambda p: edit(p, "inf"))
    assert "'tachometer'" in message and "data row 77" in message
    message = _read_error(tmp_path, edit=lambda p: edit(p, "n/a", row=5, col=0))
    assert "'input_housing'" in message and "data row 5" in message and "not a number" in message


def test_too_few_and_ragged_columns(tmp_path):
    data = synthetic()[2]
    message = _read_error(tmp_path, data=data[:, :2])
    assert "too few columns" in message and "has 2" in message and "record.columns names 3" in message

    def ragged(path):
        lines = path.read_text().splitlines()
        lines[99] = " ".join(lines[99].split()[:2])
        path.write_text("\n".join(lines) + "\n")
    message = _read_error(tmp_path, edit=ragged)
    assert "data row 100" in message and "2 cells" in message


def test_empty_file_and_missing_file(tmp_path):
    (tmp_path / "empty.txt").write_text("")
    assert "no data rows" in _read_error(tmp_path, name=None, table=record_table("empty.txt"))
    message = _read_error(tmp_path, name=None, table=record_table("missing.txt"))
    assert "missing.txt" in message and "no such file" in message


def test_headerless_file_needs_columns_and_a_known_suffix(tmp_path):
    message = _read_error(tmp_path, table=record_table("rec.txt", columns=False, tachometer=False))
    assert "record.columns: missing key" in message
    message = _read_error(tmp_path, name="rec.mat", table=record_table("rec.mat"))
    assert "record.file" in message and ".zip" in message
    message = _read_error(tmp_path, table=record_table("rec.txt").replace(f"sample_rate = {FS}\n", ""))
    assert "record.sample_rate: missing key" in message
    case = write_case(tmp_path, record_table("x.txt"))
    assert measured_settings(case).file == tmp_path / "x.txt"


def test_missing_pulse_names_the_sample(tmp_path):
    t, theta, data = synthetic()
    p, period = true_pulses(theta, t), 1 / (F_IN * PPR)
    k = 57  # the pulse to remove: held low from the low half before it to the low half after it
    data[(t > p[k] - 0.25 * period) & (t < p[k] + 0.6 * period), 2] = 0.0
    message = _read_error(tmp_path, data=data)
    assert "record.tachometer" in message and "missing pulse" in message, message
    a, b = (int(x) for x in re.search(r"between samples (\d+) and (\d+)", message).groups())
    assert abs(a - p[k - 1] * FS) <= 1 and abs(b - p[k + 1] * FS) <= 1
    assert "rec.txt" in message and "2.00x" in message


def test_extra_pulse_names_the_sample(tmp_path):
    t, theta, data = synthetic()
    phase = np.mod(theta * PPR, 2 * np.pi)
    cycle = np.floor(theta * PPR / (2 * np.pi))
    target = cycle[0] + 80
    blip = (cycle == target) & (phase > 1.3 * np.pi) & (phase < 1.5 * np.pi)  # a short pulse in the low half
    data[blip, 2] = 5.0
    message = _read_error(tmp_path, data=data)
    assert "extra pulse" in message, message
    sample = int(re.search(r"extra pulse at sample (\d+)", message).group(1))
    assert abs(sample - np.flatnonzero(blip)[0]) <= 1  # where the blip rises (its edge lies between two samples)


def test_speed_more_than_ten_percent_off(tmp_path):
    message = _read_error(tmp_path, rpm=2000.0)
    assert message.startswith("operating.input_speed_rpm: nominal 2000 rpm")
    assert "measures 2400 rpm" in message and "+20.0 %" in message and "rec.txt" in message
    synthetic_data = synthetic()[2]
    write_text(tmp_path / "ok.txt", synthetic_data)
    assert read_measured(write_case(tmp_path, record_table("ok.txt"), rpm=2200.0)).n > 0  # 9 % off: accepted


def test_speed_key_of_a_pair_case(tmp_path):
    from jgear.case import example_case_path

    write_text(tmp_path / "rec.txt", synthetic()[2])
    case = tmp_path / "pair.toml"
    case.write_text(example_case_path().read_text().replace("1500.0", "3000.0") + record_table("rec.txt")
                    .replace('locations = ["input", "output"]\n', ""))
    with pytest.raises(CaseError, match=r"operating\.pinion_speed_rpm: nominal 3000 rpm"):
        read_measured(load_case(case))


def test_too_few_pulses_and_a_flat_tachometer(tmp_path):
    t, theta, data = synthetic(duration=0.02)  # 0.8 revolutions: 8 pulses
    message = _read_error(tmp_path, data=data)
    assert "pulse(s) found" in message and "at least 11" in message
    _, _, data = synthetic()
    data[:, 2] = 0.04
    message = _read_error(tmp_path, data=data)
    assert "record.tachometer (column 'tachometer')" in message and "no pulses" in message


# --- the tachometer as functions of arrays -------------------------------------------------------------------------


def test_sub_sample_pulse_times():
    t, theta, data = synthetic(duration=0.5)
    p = detect_pulses(data[:, 2], FS)
    np.testing.assert_allclose(p, true_pulses(theta, t), atol=0.02 / FS)  # 2 % of a sample (the tanh's curvature)
    assert measured_speed_hz(p, PPR) == pytest.approx(F_IN, rel=1e-6)
    assert check_speed(p, PPR, 1.05 * F_IN) == pytest.approx(F_IN, rel=1e-6)
    with pytest.raises(JGearError, match=r"operating\.input_speed_rpm: nominal 2157.84 rpm, but the tachometer "
                                         r"measures 2400 rpm \(\+11.2 %, more than 10 %\)"):
        check_speed(p, PPR, 0.9 * F_IN * 0.999)


def test_hysteresis_counts_a_noisy_slow_edge_once():
    rng = np.random.default_rng(3)
    edge = np.concatenate([np.zeros(200), np.linspace(0, 5, 400), 5 * np.ones(200)] * 3)
    noisy = edge + 0.2 * rng.standard_normal(edge.size)
    assert detect_pulses(noisy, 1000.0).size == 3
    assert detect_pulses(noisy, 1000.0, hysteresis=0.0).size > 3  # without it the noise at the threshold counts


def test_check_pulses_errors():
    p = np.arange(50) / 100.0
    check_pulses(p, 1000.0, 10)
    with pytest.raises(JGearError, match="missing pulse between samples 190 and 210"):
        check_pulses(np.delete(p, 20), 1000.0, 10)
    with pytest.raises(JGearError, match="extra pulse at sample 203"):
        check_pulses(np.sort(np.append(p, 0.203)), 1000.0, 10)
    with pytest.raises(JGearError, match="extra pulse at sample 8"):  # the very first pulse spurious
        check_pulses(np.sort(np.append(p[1:], 0.008)), 1000.0, 10)
    with pytest.raises(JGearError, match="at least 11"):
        check_pulses(p[:8], 1000.0, 10)


def test_tachometer_angle_on_a_chirp():
    """30 -> 45 Hz in 4 s: the monotone cubic through exact pulse times is within 1e-7 rad of the true angle
    (O(Δt³): the linear interpolant is 3e-5 rad off); from detected pulses within 3e-4 rad (the pulse times are
    off by ~0.01 sample, 1.4e-4 rad at 45 Hz)."""
    fs, duration, f0, f1 = FS, 4.0, 30.0, 45.0
    t = np.arange(int(duration * fs)) / fs
    rate = (f1 - f0) / duration
    theta = 2 * np.pi * (f0 * t + 0.5 * rate * t * t) + PHI0
    _, _, data = synthetic(theta=theta)
    k = np.arange(np.ceil(PHI0 * PPR / (2 * np.pi)), np.floor(theta[-1] * PPR / (2 * np.pi)) + 1)
    exact = (-f0 + np.sqrt(f0 ** 2 + 2 * rate * (k / PPR - PHI0 / (2 * np.pi)))) / rate  # θ(t_k) = 2πk/PPR
    inside = (t >= exact[0]) & (t <= exact[-1])
    true = theta[inside] - 2 * np.pi * k[0] / PPR
    assert np.max(np.abs(tachometer_angle(exact, t[inside], PPR) - true)) < 1e-7
    p = detect_pulses(data[:, 2], fs)
    check_pulses(p, fs, PPR)
    np.testing.assert_allclose(p, exact, atol=0.02 / fs)
    assert np.max(np.abs(tachometer_angle(p, t[inside], PPR) - true)) < 3e-4
    assert np.all(np.diff(tachometer_angle(p, t, PPR)) > 0)  # monotone, also where extrapolated


# --- a real record -----------------------------------------------------------------------------------------------


@pytest.mark.skipif(not PHM09.is_dir(), reason=f"the PHM 2009 records are not here ({PHM09})")
@pytest.mark.parametrize("name", ["spur 1_40hz_High_1.zip", "spur 3_40hz_High_1.zip", "helical 1_40hz_High_1.zip",
                                  "helical 2_40hz_High_1.zip"])
def test_phm09_40hz_records(tmp_path, name):
    if not (PHM09 / name).is_file():
        pytest.skip(f"{PHM09 / name} is absent")
    table = (record_table(str(PHM09 / name)).replace(f"sample_rate = {FS}", "sample_rate = 66666.67"))
    r = read_measured(write_case(tmp_path, table))
    assert r.shaft_speed_hz("input") == pytest.approx(39.9, abs=0.2)
    assert 1590 <= r.pulse_times.size <= 1600
    assert r.values.shape == (2, r.n) and r.n > 266_000 and r.duration == pytest.approx(4.0, abs=0.01)
    assert 1.0 < float(np.std(r.values[0])) < 100.0  # m/s^2, from volts at 1.0197e-3 V per m/s^2
    assert r.angle("output")[-1] == pytest.approx(2 * np.pi * (r.pulse_times.size - 1) / PPR / 5, rel=1e-3)
