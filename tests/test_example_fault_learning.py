"""The fault-database learning example (its own file: pytest-xdist schedules per file, and this is one of the
longest)."""

from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.mark.slow  # end-to-end, minutes: the second tier (pytest -m slow)
def test_fault_learning_names_the_kind_and_regresses_the_severity_on_held_out_severities(tmp_path):
    """The database example at reduced size (16 Latin-hypercube cases per kind, oversampling 4): the
    classifier names healthy / crack / pitting / tip profile error on held-out severity bands and the crack depth
    regression has R² ≥ 0.9. The full-size run (48 per kind, ``python examples/fault_learning.py``) is in the note."""
    import sys

    sys.path.insert(0, str(EXAMPLES))
    from fault_learning import build_database, learn

    ds, spec = build_database(tmp_path / "db.zarr", samples=16, oversampling=4, progress=False)
    assert ds.attrs["oversampling"] == 4 and ds.sizes["case"] == 64
    res = learn(ds, spec)
    assert res["n_test"] >= 12
    assert res["accuracy"] >= 0.95, res
    assert res["r2"]["crack"] >= 0.9, res
