"""The case file of a gear train: ``[[stage]]`` tables instead of ``[pair]``, shaft names, speed ratios, the two
spellings of the operating point, and the checked keys of ``[record]`` / ``[baseline]`` (design.md, "Gear trains,
real records, baselines"). No file of a record is opened here (tests/test_records.py reads them)."""

import math

import pytest
from train_cases import STAGE, TWO_STAGES

from jgear.case import (
    check_record_table,
    example_case_path,
    load_case,
    nominal_input_speed_hz,
    nominal_shaft_speeds_hz,
    shaft_names,
)
from jgear.errors import CaseError

TRAIN = TWO_STAGES + """
[operating]
input_speed_rpm = 2400.0
input_torque = 15.0
"""
RECORD = """
[{name}]
file = "spur 3_40hz_High_1.zip"
sample_rate = 66666.67
columns = ["input_housing", "output_housing", "tachometer"]
channel = ["input_housing", "output_housing"]
locations = ["input", "output"]
sensitivity = 1.0197e-3
tachometer = {{ column = "tachometer", pulses_per_rev = 10, shaft = "input" }}
"""


def write(tmp_path, text):
    path = tmp_path / "case.toml"
    path.write_text(text)
    return path


def error(tmp_path, text) -> str:
    with pytest.raises(CaseError) as e:
        load_case(write(tmp_path, text))
    return str(e.value)


def test_two_stage_train_parses(tmp_path):
    case = load_case(write(tmp_path, TRAIN + RECORD.format(name="record") + RECORD.format(name="baseline")))
    assert case.is_train and len(case.stages) == 2 and len(case.stage_tables) == 2
    assert [s.teeth for s in case.stages] == [(32, 96), (48, 80)]
    assert case.pair is case.stages[0] and case.pair_table is case.stage_tables[0]  # single-pair code reads stage 1
    assert case.shafts == ("input", "idler", "output")
    assert case.speed_ratios == pytest.approx((1.0, 1.0 / 3.0, 1.0 / 5.0), rel=1e-15)
    assert case.speed_ratio("idler") == pytest.approx(1 / 3, rel=1e-15)
    assert case.speed_ratio("output") == pytest.approx(1 / 5, rel=1e-15)
    assert nominal_input_speed_hz(case) == 40.0
    speeds = nominal_shaft_speeds_hz(case)
    assert list(speeds) == ["input", "idler", "output"]
    assert speeds["idler"] == pytest.approx(40 / 3) and speeds["output"] == pytest.approx(8.0)
    # the input_* spelling is the pinion_* quantity (the pinion of stage 1 is on the input shaft)
    assert case.operating == {"pinion_speed_rpm": 2400.0, "pinion_torque": 15.0}
    assert case.record["file"] == "spur 3_40hz_High_1.zip" and case.baseline["sensitivity"] == 1.0197e-3
    assert case.stage_key(1) == "stage[2]" and case.speed_key == "operating.input_speed_rpm"


def test_a_pair_case_is_a_one_stage_train(tmp_path):
    case = load_case(example_case_path())
    assert not case.is_train and case.stages == (case.pair,) and case.stage_tables == (case.pair_table,)
    assert case.shafts == ("input", "output") and case.baseline is None
    assert case.speed_ratios == pytest.approx((1.0, 23 / 84))
    assert nominal_input_speed_hz(case) == 25.0 and case.stage_key(0) == "pair"
    one = load_case(write(tmp_path, STAGE.format(z1=23, z2=84)))
    assert one.is_train and one.shafts == ("input", "output")


def test_shaft_names():
    assert shaft_names(1) == ("input", "output")
    assert shaft_names(2) == ("input", "idler", "output")
    assert shaft_names(3) == ("input", "shaft2", "shaft3", "output")
    assert shaft_names(4) == ("input", "shaft2", "shaft3", "shaft4", "output")
    with pytest.raises(CaseError, match="at least one stage"):
        shaft_names(0)


def test_three_stage_ratios(tmp_path):
    case = load_case(write(tmp_path, STAGE.format(z1=20, z2=40) + STAGE.format(z1=30, z2=90)
                           + STAGE.format(z1=25, z2=50)))
    assert case.shafts == ("input", "shaft2", "shaft3", "output")
    assert case.speed_ratios == pytest.approx((1.0, 0.5, 0.5 / 3, 0.5 / 6), rel=1e-15)


@pytest.mark.parametrize("text, words", [
    (example_case_path().read_text() + STAGE.format(z1=32, z2=96), ["[pair]", "[[stage]]", "not both"]),
    ("[operating]\ninput_speed_rpm = 2400.0\n", ["missing table [pair]", "[[stage]]"]),
    (TRAIN.replace("teeth = [48, 80]", "teeth = [48, 80.5]"), ["stage[2].teeth", "integers"]),
    (TRAIN.replace("teeth = [48, 80]", "teth = [48, 80]"), ["stage[2].teeth", "missing key"]),
    (TRAIN.replace("teeth = [32, 96]", "teeth = [32, 96]\nmodul = 0.002"),
     ["stage[1].modul", "unknown key", "did you mean 'module'"]),
    (TRAIN.replace("face_width = 0.020", "face_width = 0.0", 1), ["stage[1].face_width", "> 0"]),
    (TRAIN.replace("[[stage]]", "[stage]", 1).replace("[[stage]]", "[stages]"),
     ["stage: expected an array of tables [[stage]]"]),
    (TRAIN + "\n[baselin]\nfile = 'x.zip'\n", ["baselin", "unknown table", "did you mean [baseline]"]),
], ids=["both", "neither", "stage2-teeth", "stage2-missing", "stage1-unknown", "stage1-bound", "single-table",
        "baseline-typo"])
def test_train_errors_name_the_stage_and_key(tmp_path, text, words):
    message = error(tmp_path, text)
    for w in words:
        assert w in message, message


@pytest.mark.parametrize("speed, torque", [("input_speed_rpm", "input_torque"), ("pinion_speed_rpm", "pinion_torque")])
def test_either_spelling_of_the_operating_point_for_either_kind(tmp_path, speed, torque):
    op = f"\n[operating]\n{speed} = 1800.0\n{torque} = 12.0\n"
    train = load_case(write(tmp_path, TRAIN.split("[operating]")[0] + op))
    assert train.operating == {"pinion_speed_rpm": 1800.0, "pinion_torque": 12.0}
    assert nominal_input_speed_hz(train) == 30.0
    pair = load_case(write(tmp_path, example_case_path().read_text().split("[operating]")[0] + op))
    assert pair.operating["pinion_speed_rpm"] == 1800.0 and nominal_input_speed_hz(pair) == 30.0


def test_both_spellings_at_once_are_an_error(tmp_path):
    message = error(tmp_path, TRAIN.replace("input_torque = 15.0", "input_torque = 15.0\npinion_torque = 15.0"))
    assert "operating.input_torque" in message and "operating.pinion_torque" in message
    message = error(tmp_path, TRAIN + "pinion_speed_rpm = 2400.0\n")
    assert "operating.input_speed_rpm" in message and "pinion_speed_rpm" in message


def test_nominal_speed_is_checked_where_it_is_read(tmp_path):
    case = load_case(write(tmp_path, TRAIN.replace("input_speed_rpm = 2400.0", "input_speed_rpm = -1.0")))
    with pytest.raises(CaseError, match=r"operating\.input_speed_rpm: must be a number > 0"):
        nominal_input_speed_hz(case)
    case = load_case(write(tmp_path, TRAIN.replace("input_speed_rpm = 2400.0\n", "")))
    with pytest.raises(CaseError, match=r"operating\.input_speed_rpm: missing key"):
        nominal_input_speed_hz(case)
    case = load_case(write(tmp_path, example_case_path().read_text().replace("pinion_speed_rpm = 1500.0", "")))
    with pytest.raises(CaseError, match=r"operating\.pinion_speed_rpm: missing key"):
        nominal_input_speed_hz(case)


def _record_error(tmp_path, old, new, name="record") -> str:
    text = RECORD.format(name=name)
    assert old in text
    return error(tmp_path, TRAIN + text.replace(old, new))


@pytest.mark.parametrize("old, new, words", [
    ("sensitivity = 1.0197e-3", "sensitivity = 0.0", ["record.sensitivity", "> 0"]),
    ("sensitivity = 1.0197e-3", "sensitivity = -1e-3", ["record.sensitivity", "> 0"]),
    ("sensitivity = 1.0197e-3", "sensitivity = inf", ["record.sensitivity", "finite"]),
    ("sensitivity = 1.0197e-3", 'sensitivity = "10 mV/g"', ["record.sensitivity", "number"]),
    ("pulses_per_rev = 10", "pulses_per_rev = 0", ["record.tachometer.pulses_per_rev", ">= 1"]),
    ("pulses_per_rev = 10", "pulses_per_rev = 10.0", ["record.tachometer.pulses_per_rev", "integer"]),
    ("pulses_per_rev = 10", "pulses_per_rev = true", ["record.tachometer.pulses_per_rev", "integer"]),
    ("pulses_per_rev = 10, ", "", ["record.tachometer.pulses_per_rev", "missing key"]),
    ('shaft = "input"', 'shaft = "motor"', ["record.tachometer.shaft", "'motor'", "input, idler, output"]),
    ('shaft = "input"', 'shat = "input"', ["record.tachometer.shat", "did you mean 'shaft'"]),
    ('column = "tachometer"', 'column = "tacho"', ["record.tachometer.column", "'tacho'", "record.columns"]),
    ('column = "tachometer"', 'column = "input_housing"', ["record.tachometer.column", "vibration channel"]),
    ('tachometer = {', 'tachometer = 3 #', ["record.tachometer", "inline table"]),
    ('locations = ["input", "output"]', 'locations = ["input"]', ["record.locations", "1 location(s)",
                                                                  "2 channel(s)"]),
    ('locations = ["input", "output"]', 'locations = ["input", "gearbox"]', ["record.locations", "'gearbox'",
                                                                            "input, idler, output"]),
    ('channel = ["input_housing", "output_housing"]', 'channel = ["input_housing", "motor_housing"]',
     ["record.channel", "'motor_housing'", "not one of record.columns"]),
    ('channel = ["input_housing", "output_housing"]', 'channel = 3', ["record.channel", "string"]),
    ('channel = ["input_housing", "output_housing"]', 'channel = ["input_housing", "input_housing"]',
     ["record.channel", "twice"]),
    ('columns = ["input_housing", "output_housing", "tachometer"]', 'columns = "input_housing"',
     ["record.columns", "list"]),
    ("sample_rate = 66666.67", "sample_rate = 0.0", ["record.sample_rate", "> 0"]),
    ("sample_rate = 66666.67", "sample_rate = 66666.67\nsensitivty = 1.0", ["record.sensitivty",
                                                                          "did you mean 'sensitivity'"]),
    ('file = "spur 3_40hz_High_1.zip"', "file = 3", ["record.file", "string"]),
], ids=lambda v: v if isinstance(v, str) and len(v) < 30 else None)
def test_record_keys_are_checked_where_they_enter(tmp_path, old, new, words):
    message = _record_error(tmp_path, old, new)
    for w in words:
        assert w in message, message


def test_baseline_keys_are_those_of_record(tmp_path):
    message = _record_error(tmp_path, "pulses_per_rev = 10", "pulses_per_rev = -2", name="baseline")
    assert "baseline.tachometer.pulses_per_rev" in message
    message = _record_error(tmp_path, "sample_rate = 66666.67", "sample_rate = 66666.67\nsensor = 1", name="baseline")
    assert "baseline.sensor" in message and "unknown key" in message


def test_check_record_table_normalises():
    keys = check_record_table({"file": " a b.txt ", "sample_rate": 1000, "channel": "x", "locations": "output",
                               "columns": ["x", "tach"], "tachometer": {"column": "tach", "pulses_per_rev": 2}},
                              "record", ("input", "output"))
    assert keys.file == "a b.txt" and keys.sample_rate == 1000.0 and keys.channels == ("x",)
    assert keys.locations == ("output",) and keys.columns == ("x", "tach") and keys.sensitivity is None
    assert keys.tachometer.shaft == "input" and keys.tachometer.pulses_per_rev == 2  # the input shaft by default
    empty = check_record_table({}, "baseline")
    assert empty.file is None and empty.channels is None and empty.tachometer is None
    assert math.isclose(check_record_table({"sensitivity": 1.0197e-3}).sensitivity, 1.0197e-3)
