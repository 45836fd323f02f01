"""``jgear diagnose``: the bad-input rules of the record (exit 2, one line naming the key or the file,
nothing written), the record reader, and the report writers on a fake diagnosis. No simulation runs here: every
bad input fails before the core is called, and the write path uses a stand-in ``diagnose``."""

import gzip
import json
from types import SimpleNamespace

import numpy as np
import pytest

import jgear.discovery._files as diagnose_files_module
from jgear.case import example_case_path, load_case
from jgear.cli import main
from jgear.discovery._record import Record, read_record
from jgear.discovery._report import plot_diagnosis, report_json, report_markdown, summary_line
from jgear.errors import CaseError, JGearError

FS = 51200.0
CHANNEL = "pinion_y_acceleration"
KNOWN = ("dte", "dynamic_mesh_force", "pinion_y_acceleration", "gear_y_acceleration")
RECORD = f'\n[record]\nfile = "signal.csv"\nsample_rate = {FS}\nchannel = "{CHANNEL}"\n'


def write_signal(path, duration=0.5, fs=FS, header=f"time,{CHANNEL},dte", edit=None):
    """A sine at the mesh frequency (575 Hz at 1500 rpm) sampled at ``fs``; ``edit(lines)`` alters the text."""
    t = np.arange(int(round(duration * fs))) / fs
    x = np.sin(2 * np.pi * 575.0 * t)
    lines = [header] + [f"{a:.10g},{b:.10g},{0.5 * b:.10g}" for a, b in zip(t, x)]
    if edit is not None:
        edit(lines)
    text = "\n".join(lines) + "\n"
    if str(path).endswith(".gz"):
        path.write_bytes(gzip.compress(text.encode()))
    else:
        path.write_text(text)
    return path


def write_case(tmp_path, record=RECORD):
    case = tmp_path / "case.toml"
    case.write_text(example_case_path().read_text() + record)
    return case


def diagnose_cli(tmp_path, capsys, case, report=True):
    before = set(tmp_path.rglob("*"))
    out, md = tmp_path / "out" / "report.json", tmp_path / "out" / "report.md"
    code = main(["diagnose", str(case), "--out", str(out)] + (["--report", str(md)] if report else []))
    err = capsys.readouterr().err
    return code, err, before, set(tmp_path.rglob("*"))


def set_line(k, text):
    def edit(lines):
        lines[k] = text(lines[k]) if callable(text) else text
    return edit


def replace_cell(k, col, value):
    def edit(lines):
        cells = lines[k].split(",")
        cells[col] = value
        lines[k] = ",".join(cells)
    return edit


BAD = [
    # the five required rules
    ("no_record", "", None, "record: missing table [record]"),
    ("nan", RECORD, dict(edit=replace_cell(1234, 1, "nan")), ["signal.csv", CHANNEL, "row 1234"]),
    ("rate", RECORD, dict(fs=25600.0), ["record.sample_rate", "51200 Hz", "25600 Hz"]),
    ("channel", RECORD.replace(CHANNEL, "bearing_temperature"), dict(header="time,bearing_temperature,dte"),
     ["record.channel", "bearing_temperature", "known:", "pinion_y_acceleration"]),
    ("short", RECORD, dict(duration=0.2), ["signal.csv", "pinion revolutions", "at least 10"]),
    # and the rest of the reader's rules
    ("inf_time", RECORD, dict(edit=replace_cell(77, 0, "inf")), ["signal.csv", "'time'", "row 77"]),
    ("text_cell", RECORD, dict(edit=replace_cell(5, 1, "n/a")), ["signal.csv", CHANNEL, "row 5", "not a number"]),
    ("not_a_column", RECORD, dict(header="time,gear_y_acceleration,dte"), ["signal.csv", "no column", CHANNEL]),
    ("no_time", RECORD, dict(header=f"t,{CHANNEL},dte"), ["signal.csv", "header"]),
    ("decreasing", RECORD, dict(edit=set_line(300, lambda s: "0.001" + s[s.index(","):])),
     ["signal.csv", "strictly increasing", "row 300"]),
    ("gap", RECORD, dict(edit=lambda lines: lines.pop(400)), ["signal.csv", "evenly spaced", "row 400"]),
    ("no_file", RECORD.replace("signal.csv", "missing.csv"), None, ["missing.csv", "record.file"]),
    ("bad_gzip", RECORD.replace("signal.csv", "signal.csv.gz"), "garbage", ["signal.csv.gz", "gzip"]),
    ("suffix", RECORD.replace("signal.csv", "signal.wav"), None, ["record.file", ".csv"]),
    ("headerless", RECORD.replace("signal.csv", "signal.txt"), None, ["record.columns", "missing key"]),
    ("no_file_key", RECORD.replace('file = "signal.csv"\n', ""), None, ["record.file", "missing key"]),
    ("no_rate_key", RECORD.replace(f"sample_rate = {FS}\n", ""), None, ["record.sample_rate", "missing key"]),
    ("no_channel_key", RECORD.replace(f'channel = "{CHANNEL}"\n', ""), None, ["record.channel", "missing key"]),
    ("rate_zero", RECORD.replace(f"sample_rate = {FS}", "sample_rate = 0.0"), None, ["record.sample_rate", "> 0"]),
    ("rate_text", RECORD.replace(f"sample_rate = {FS}", 'sample_rate = "51.2 kHz"'), None,
     ["record.sample_rate", "number"]),
    ("rate_nan", RECORD.replace(f"sample_rate = {FS}", "sample_rate = nan"), None, ["record.sample_rate"]),
    ("channel_number", RECORD.replace(f'"{CHANNEL}"', "3"), None, ["record.channel", "string"]),
]


@pytest.mark.parametrize("name, record, signal, words", BAD, ids=[b[0] for b in BAD])
def test_bad_input_exit_2_one_line_nothing_written(tmp_path, capsys, name, record, signal, words):
    case = write_case(tmp_path, record)
    if signal == "garbage":
        (tmp_path / "signal.csv.gz").write_bytes(b"not gzip at all")
    elif signal is not None:
        write_signal(tmp_path / "signal.csv", **signal)
    code, err, before, after = diagnose_cli(tmp_path, capsys, case)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for w in [words] if isinstance(words, str) else words:
        assert w in lines[0], lines[0]
    assert after == before  # no report, no figures, no temporaries, no output folder


def test_output_may_not_overwrite_the_record(tmp_path, capsys):
    case = write_case(tmp_path)
    write_signal(tmp_path / "signal.csv")
    code = main(["diagnose", str(case), "--out", str(tmp_path / "signal.csv")])
    assert code == 2 and "--out" in capsys.readouterr().err


def test_read_record_csv_and_gzip(tmp_path):
    write_signal(tmp_path / "signal.csv")
    write_signal(tmp_path / "signal.csv.gz")
    a = read_record(load_case(write_case(tmp_path)), KNOWN)
    b = read_record(load_case(write_case(tmp_path, RECORD.replace("signal.csv", "signal.csv.gz"))), KNOWN)
    for r in (a, b):
        assert isinstance(r, Record) and r.channel == CHANNEL and r.sample_rate == FS
        assert r.time.shape == r.values.shape == (25600,) and r.duration == pytest.approx(0.5)
        assert r.time[1] == pytest.approx(1 / FS) and np.max(np.abs(r.values)) == pytest.approx(1.0, abs=1e-6)
    assert b.source.endswith("signal.csv.gz")
    np.testing.assert_array_equal(a.values, b.values)



def test_read_record_headerless_columns_in_volts(tmp_path):
    """The pair's record goes through the one reader of every record: headerless columns named by
    ``record.columns`` (time from 0), volts divided by ``record.sensitivity``; the same samples as the CSV."""
    write_signal(tmp_path / "signal.csv")
    csv = read_record(load_case(write_case(tmp_path, RECORD)), KNOWN)
    volts = 0.1 * csv.values
    np.savetxt(tmp_path / "signal.txt", np.column_stack([volts, 0.5 * volts]), fmt="%.12g")
    table = RECORD.replace("signal.csv", "signal.txt") + f'columns = ["{CHANNEL}", "dte"]\nsensitivity = 0.1\n'
    txt = read_record(load_case(write_case(tmp_path, table)), KNOWN)
    assert txt.time[0] == 0.0 and txt.time[1] == pytest.approx(1 / FS) and txt.source.endswith("signal.txt")
    np.testing.assert_allclose(txt.values, csv.values, rtol=1e-10, atol=1e-12)
    with pytest.raises(CaseError, match="record.channel: the diagnosis of a pair reads one channel"):
        read_record(load_case(write_case(tmp_path, table.replace(f'channel = "{CHANNEL}"',
                                                                 f'channel = ["{CHANNEL}", "dte"]'))), KNOWN)

def test_read_record_path_relative_to_the_case(tmp_path, monkeypatch):
    (tmp_path / "data").mkdir()
    write_signal(tmp_path / "data" / "signal.csv")
    case = load_case(write_case(tmp_path, RECORD.replace("signal.csv", "data/signal.csv")))
    monkeypatch.chdir(tmp_path / "data")  # the working folder does not matter
    assert read_record(case, KNOWN).values.size == 25600


def test_unknown_channel_lists_the_known_ones(tmp_path):
    write_signal(tmp_path / "signal.csv", header="time,shaft_torque,dte")
    case = load_case(write_case(tmp_path, RECORD.replace(CHANNEL, "shaft_torque")))
    with pytest.raises(CaseError, match="record.channel") as e:
        read_record(case, KNOWN)
    assert all(k in str(e.value) for k in KNOWN)


def test_short_record_bound_follows_the_speed(tmp_path):
    write_signal(tmp_path / "signal.csv", duration=0.2)  # 0.2 s = 5 revolutions at 1500 rpm
    case = load_case(write_case(tmp_path))
    with pytest.raises(CaseError, match="pinion revolutions"):
        read_record(case, KNOWN)
    assert read_record(case, KNOWN, min_revolutions=4.0).values.size == 10240


def test_csv_text_rounding_is_not_irregular(tmp_path):
    """Time written with 10 significant digits (jgear's own CSV writer) over a long record still reads as regular,
    and its rate agrees with the case to 1e-6."""
    fs, n = FS, 20480 * 3
    t = 100.0 + np.arange(n) / fs  # a record that starts late: the rounding is largest
    lines = ["time,pinion_y_acceleration"] + [f"{a:.10g},0.0" for a in t]
    (tmp_path / "signal.csv").write_text("\n".join(lines) + "\n")
    r = read_record(load_case(write_case(tmp_path)), KNOWN)
    assert r.time[0] == pytest.approx(100.0)


# ----------------------------------------------------------------------------------------------- the report writers

def fake_diagnosis(n_disc=20):
    order_p, order_g = np.arange(0, 120.5, 0.5), np.arange(0, 420, 1.0)
    angle = np.linspace(0, 360, 256, endpoint=False)

    def spectrum(order, z):
        base = 1e-3 + np.exp(-((order % z) ** 2))
        return {"order": order, "measured": base * 1.1, "baseline": base, "extended": base * 1.05}

    def tsa(scale):
        x = np.sin(np.radians(angle) * 23)
        return {"angle_deg": angle, "measured": scale * x, "baseline": 0.9 * scale * x, "extended": scale * x}

    discrepancies = [{"kind": "sideband", "shaft": "pinion", "order": 23.0 + k, "frequency_hz": 25.0 * (23 + k),
                      "angle_deg": None, "size": float(100 - k), "level_db": 3.0 - 0.1 * k,
                      "description": f"pinion sideband {k} | of the mesh"} for k in range(n_disc)]
    report = {
        "cause": "tooth_crack", "member": "pinion", "tooth": np.int64(7),
        "parameters": {"depth": np.float64(1.5e-3), "angle_deg": 45.0},
        "misfit_baseline": 10.0, "misfit_extended": np.float64(2.5), "gain": 0.75,
        "candidates": [
            {"cause": "tooth_crack", "member": "pinion", "tooth": 7, "gain": 0.75,
             "parameters": {"depth": 1.5e-3, "angle_deg": 45.0}, "uncertainty": {"depth": 2e-4, "angle_deg": None},
             "significant": True, "misfit": 2.5, "rank_score": 40.0},
            {"cause": "tooth_pitting", "member": "pinion", "tooth": 7, "gain": float("nan"),
             "parameters": {"area": np.array(2e-6)}, "uncertainty": {"area": float("nan")},
             "significant": np.bool_(False), "misfit": float("inf"), "rank_score": 12.0},
        ],
        "discrepancies": discrepancies,
        "nuisance": {"damping_ratio": 0.06, "stiffness_scale": 0.98, "gain": 1.1},
        "timing": {"calibration": 1.25, "ranking": 0.5, "fitting": 3.0, "total": np.float32(4.75)},
        "conclusion": "",
        "record": {"file": "signal.csv", "channel": CHANNEL, "sample_rate": FS, "duration": 1.0},
        "spectrum_values": np.array([1.0, np.nan]),
    }
    return SimpleNamespace(report=report, spectra={"pinion": spectrum(order_p, 23), "gear": spectrum(order_g, 84)},
                           tsa={"pinion": tsa(1.0), "gear": tsa(0.5)}, mesh_orders={"pinion": 23, "gear": 84})


def test_report_json_converts_numpy_and_nan_to_null():
    d = fake_diagnosis()
    text = report_json(d)
    out = json.loads(text)  # strict JSON: no NaN / Infinity tokens
    assert "NaN" not in text and "Infinity" not in text
    assert out["cause"] == "tooth_crack" and out["tooth"] == 7 and out["parameters"]["depth"] == 1.5e-3
    assert out["misfit_extended"] == 2.5 and out["timing"]["total"] == pytest.approx(4.75)
    c = out["candidates"][1]
    assert c["gain"] is None and c["misfit"] is None and c["uncertainty"]["area"] is None
    assert c["significant"] is False and c["parameters"]["area"] == 2e-6
    assert out["spectrum_values"] == [1.0, None]
    for key in ("cause", "member", "tooth", "parameters", "misfit_baseline", "misfit_extended", "gain", "candidates"):
        assert key in out


def test_report_markdown_sections():
    d = fake_diagnosis()
    md = report_markdown(d, {"spectrum": "r_spectrum.png", "tsa": "r_tsa.png"}, "Diagnosis of signal.csv")
    for section in ("# Diagnosis of signal.csv", "## Conclusion", "## Result", "## Nuisance calibration",
                    "## Discrepancies", "## Candidate causes", "## Figures", "## Timing"):
        assert section in md
    conclusion = md.split("## Conclusion")[1].split("##")[0]
    assert "tooth crack" in conclusion and "pinion tooth 7" in conclusion and "75.0 %" in conclusion
    disc = md.split("## Discrepancies")[1].split("## Candidate")[0]
    assert "15 largest of 20" in disc
    assert sum(line.startswith("| ") and "sideband" in line for line in disc.splitlines()) == 15
    assert "\\|" in disc  # a '|' inside a description does not break the table
    cand = md.split("## Candidate causes")[1].split("## Figures")[0]
    assert "depth = 0.0015 ± 0.0002" in cand and "angle_deg = 45 (± n/a)" in cand
    assert "| yes |" in cand and "| no |" in cand
    assert "![order spectra](r_spectrum.png)" in md and "![time-synchronous averages](r_tsa.png)" in md
    assert "| total | 4.75 |" in md and "| damping_ratio | 0.06 |" in md
    d.report["conclusion"] = "The core's own words."
    assert "The core's own words." in report_markdown(d, {}, "t")


def test_report_markdown_no_fault():
    d = fake_diagnosis(n_disc=0)
    d.report.update(cause="none", member=None, tooth=None, parameters={}, gain=0.0)
    md = report_markdown(d, {}, "t")
    assert "healthy model" in md.split("## Conclusion")[1].split("##")[0]
    assert "None: the calibrated healthy model" in md
    assert summary_line(d).startswith("cause none, gain 0.000")


def test_plot_diagnosis_writes_two_pngs(tmp_path):
    d = fake_diagnosis()
    d.spectra["gear"]["extended"] = None  # a curve may be missing
    plot_diagnosis(d, tmp_path / "s.png", tmp_path / "t.png")
    for name in ("s.png", "t.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_cli_writes_report_with_a_stand_in_diagnose(tmp_path, capsys, monkeypatch):
    """The write path, all or nothing, with the core replaced by a stand-in (the real one is tested with it)."""
    seen = {}

    def fake(case, record):
        seen["record"] = record
        return fake_diagnosis()

    monkeypatch.setattr(diagnose_files_module, "diagnose", fake, raising=False)
    case = write_case(tmp_path)
    write_signal(tmp_path / "signal.csv")
    code = main(["diagnose", str(case), "--out", str(tmp_path / "o" / "r.json"), "--report",
                 str(tmp_path / "o" / "r.md")])
    printed = capsys.readouterr().out
    assert code == 0
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["r.json", "r.md", "r_spectrum.png", "r_tsa.png"]
    assert json.loads((tmp_path / "o" / "r.json").read_text())["cause"] == "tooth_crack"
    assert "![order spectra](r_spectrum.png)" in (tmp_path / "o" / "r.md").read_text()
    assert printed.count("\n") == 1 and "tooth_crack" in printed and "pinion tooth 7" in printed
    assert "0.750" in printed and "4.8 s" in printed
    assert seen["record"].channel == CHANNEL and seen["record"].values.size == 25600

    def broken(case, record):
        raise JGearError("diagnose: the baseline solve failed")

    monkeypatch.setattr(diagnose_files_module, "diagnose", broken, raising=False)
    before = set(tmp_path.rglob("*"))
    code = main(["diagnose", str(case), "--out", str(tmp_path / "p.json"), "--report", str(tmp_path / "p.md")])
    assert code == 2 and "baseline solve failed" in capsys.readouterr().err
    assert set(tmp_path.rglob("*")) == before

    bad = fake_diagnosis()
    # the figures fail after the JSON was staged: nothing stays behind
    bad.spectra = {"pinion": {"order": "not numbers", "measured": [1.0]}}
    monkeypatch.setattr(diagnose_files_module, "diagnose", lambda case, record: bad, raising=False)
    with pytest.raises(ValueError):
        main(["diagnose", str(case), "--out", str(tmp_path / "q" / "q.json"), "--report",
              str(tmp_path / "q" / "md" / "q.md")])
    assert set(tmp_path.rglob("*")) == before  # nor the folders made for them


def test_nan_check_is_exact_about_the_row(tmp_path):
    write_signal(tmp_path / "signal.csv", edit=replace_cell(1, 1, "NaN"))
    with pytest.raises(CaseError, match=r"data row 1 \(line 2\)"):
        read_record(load_case(write_case(tmp_path)), KNOWN)
