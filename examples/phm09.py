"""Diagnose the PHM Society 2009 gearbox records in ../shared/data/phm09 (or the folder given as the first
argument): every faulty case against the healthy case of the same configuration and operating point, and each
healthy case against the healthy case of the other operating point. Writes <out>/<case>.json and report.md files.

    python examples/phm09.py [DATA_FOLDER] [OUT_FOLDER]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from jgear.discovery._train_files import diagnose_train_files, summary

ROOT = Path(__file__).resolve().parents[2]
CONFIG = {"spur": dict(z1=32, z2=96, z3=48, z4=80, module=0.0015, helix=0.0),
          "helical": dict(z1=16, z2=48, z3=24, z4=40, module=0.003, helix=20.0)}


def case_text(config: str, record: Path, baseline: Path, rpm: float) -> str:
    template = (Path(__file__).resolve().parents[1] / "jgear" / "data" / "phm09_template.toml").read_text()
    return template.format(record=record.as_posix(), baseline=baseline.as_posix(), rpm=rpm, **CONFIG[config])


def pairs(data: Path):
    """(label, configuration, record, baseline, nominal rpm) of every comparison the shared files allow."""
    ops = {"30hz_Low_1": 1800.0, "40hz_High_1": 2400.0}
    for config, faulty in (("spur", "spur 3"), ("helical", "helical 2")):
        for op, rpm in ops.items():
            record, baseline = data / f"{faulty}_{op}.zip", data / f"{config} 1_{op}.zip"
            yield f"{faulty} {op} vs {config} 1", config, record, baseline, rpm
        a, b = list(ops)
        yield f"{config} 1 {a} vs {b}", config, data / f"{config} 1_{a}.zip", data / f"{config} 1_{b}.zip", ops[a]
        yield f"{config} 1 {b} vs {a}", config, data / f"{config} 1_{b}.zip", data / f"{config} 1_{a}.zip", ops[b]


def main(data: Path, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for label, config, record, baseline, rpm in pairs(data):
        stem = label.replace(" ", "_")
        case = out / f"{stem}.toml"
        case.write_text(case_text(config, record, baseline, rpm))
        t = time.perf_counter()
        report = diagnose_train_files(case, out / f"{stem}.json", out / f"{stem}.md")
        print(f"{label:40s} {time.perf_counter() - t:6.1f} s  {summary(report)}")


if __name__ == "__main__":
    data = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "shared" / "data" / "phm09"
    main(data, Path(sys.argv[2]) if len(sys.argv) > 2 else Path("phm09_out"))
