"""Examples run as plain scripts (small sizes)."""

import runpy
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_stiffness_sweep_example(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(EXAMPLES / "stiffness_sweep.py"), run_name="__main__")
    assert "mean stiffness" in capsys.readouterr().out
    assert (tmp_path / "stiffness_sweep.png").exists()


def test_layers_import_downward():
    # geometry must not import stiffness/io/cli; stiffness must not import io/cli
    root = Path(__file__).resolve().parent.parent / "jgear"
    for layer, forbidden in [("geometry", ("stiffness", "io", "cli", "demo")), ("stiffness", ("io", "cli", "demo"))]:
        for f in (root / layer).glob("*.py"):
            text = f.read_text()
            for name in forbidden:
                assert f"from ..{name}" not in text and f"jgear.{name}" not in text, (f, name)


@pytest.mark.slow  # 16-20 s: in the slow tier to keep the default pytest under 10 minutes
def test_docs_crack_table_is_current():
    import sys

    sys.path.insert(0, str(EXAMPLES))
    from crack_table import crack_table

    docs = (EXAMPLES.parent / "docs" / "faults.md").read_text()
    assert crack_table() in docs


@pytest.mark.slow  # end-to-end, minutes: the second tier (pytest -m slow)
def test_dynamics_findings_of_the_seeds_hold():
    """The papers' findings (docs/references.md): crack → sidebands and impulses, pitting milder, profile errors →
    larger mesh harmonics (every tooth) and sidebands (one tooth), on one revolution of the 6-DOF pair (the example runs
    four)."""
    import sys

    sys.path.insert(0, str(EXAMPLES))
    from dynamics_findings import fault_cases, fault_findings

    rows, checks = fault_findings(fault_cases(revolutions=1, transient=0.01))
    failed = [name for name, ok in checks.items() if not ok]
    assert not failed, (failed, rows)

