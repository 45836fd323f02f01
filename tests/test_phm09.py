"""The train diagnosis on real records of the PHM Society 2009 gearbox (../shared/data/phm09; skipped where the
folder is absent). Each comparison takes ~30 s (order tracking of two 4-s records on three shafts): slow tier."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "phm09"
pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not DATA.is_dir(), reason=f"the PHM09 records are not at {DATA}")]
LOCAL = ("tooth_crack", "tooth_pitting", "tooth_chip", "tooth_breakage")


def _example():
    path = Path(__file__).resolve().parents[1] / "examples" / "phm09.py"
    spec = importlib.util.spec_from_file_location("phm09_example", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _diagnose(tmp_path, config, record, baseline, rpm):
    from jgear.discovery._train_files import diagnose_train_files

    case = tmp_path / "case.toml"
    case.write_text(_example().case_text(config, DATA / f"{record}.zip", DATA / f"{baseline}.zip", rpm))
    return diagnose_train_files(case, tmp_path / "report.json", tmp_path / "report.md")


def test_spur3_eccentric_48t_against_spur1(tmp_path):
    r = _diagnose(tmp_path, "spur", "spur 3_40hz_High_1", "spur 1_40hz_High_1", 2400.0)
    assert (r["cause"], r["stage"], r["member"], r["teeth"], r["shaft"]) == (
        "gear_eccentricity", 2, "pinion", 48, "idler")
    assert r["gain"] > 0 and min(r["findings"][0]["fold_gains"]) > 0
    assert (tmp_path / "report_orders.png").stat().st_size > 0


def test_helical2_chipped_24t_against_helical1(tmp_path):
    r = _diagnose(tmp_path, "helical", "helical 2_40hz_High_1", "helical 1_40hz_High_1", 2400.0)
    assert r["cause"] in LOCAL
    assert (r["stage"], r["member"], r["teeth"], r["shaft"]) == (2, "pinion", 24, "idler")
    assert r["gain"] > 0 and min(r["findings"][0]["fold_gains"]) > 0


@pytest.mark.parametrize("config", ["spur", "helical"])
def test_healthy_against_healthy_at_the_other_operating_point_names_nothing(tmp_path, config):
    r = _diagnose(tmp_path, config, f"{config} 1_30hz_Low_1", f"{config} 1_40hz_High_1", 1800.0)
    assert r["cause"] == "none" and r["findings"] == []
    assert r["threshold"]["baseline_at_other_operating_point"]
