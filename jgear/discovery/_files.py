"""A diagnosis from files to files: the case and its ``[record]`` in, the JSON report (and optionally the Markdown
report with its two figures) out, all or nothing. The command line's ``jgear diagnose`` and the demo call this."""

from __future__ import annotations

from pathlib import Path

import jax
import jax.numpy as jnp

from ..case import build_mesh, build_model, load_case
from ..errors import JGearError
from ..io import Outputs, stage
from ._record import read_record, record_settings
from ._report import plot_diagnosis, report_json, report_markdown
from ._result import Diagnosis
from ._search import diagnose


def diagnose_files(case_path: str | Path, out: str | Path, report: str | Path | None = None) -> Diagnosis:
    """Diagnose the record named by the case file's ``[record]`` and write ``out`` (JSON); with ``report`` also the
    Markdown report and its figures ``<stem>_spectrum.png`` and ``<stem>_tsa.png`` beside it.

    Every output path is checked before the work (not a folder, not the case or record file); an error leaves no
    output behind. Raises :class:`~jgear.errors.JGearError` naming the key, file or option (``--out``,
    ``--report``)."""
    case = load_case(case_path)
    settings = record_settings(case)  # the [record] keys first: cheap, before the model is built
    outputs = {"--out": Path(out)}
    figures = {}
    if report is not None:
        report = Path(report)
        figures = {"spectrum": f"{report.stem}_spectrum.png", "tsa": f"{report.stem}_tsa.png"}
        outputs.update({"--report": report, "the spectrum figure": report.parent / figures["spectrum"],
                        "the TSA figure": report.parent / figures["tsa"]})
    staged = Outputs(outputs, {"the case file": case_path, "the record file": settings.file})
    mesh, faults = build_mesh(case)
    model = build_model(case, mesh, faults)
    known = jax.eval_shape(model.channels, jnp.zeros(1), jnp.zeros((1, model.initial_state().size)))
    record = read_record(case, known)  # every input checked: from here on, progress lines
    stage(f"read {settings.file.name} ({record.duration:.3g} s) and built the model of {Path(case_path).name}")
    diagnosis = diagnose(case, record)
    stage("writing the report")
    try:
        with staged:
            staged.path("--out").write_text(report_json(diagnosis))
            if report is not None:
                plot_diagnosis(diagnosis, staged.path("the spectrum figure"), staged.path("the TSA figure"))
                title = f"Diagnosis of {settings.file.name}: {Path(case_path).name}"
                staged.path("--report").write_text(report_markdown(diagnosis, figures, title))
    except OSError as e:
        raise JGearError(f"{e.filename or out}: cannot write the report ({e.strerror or e}); nothing written") from None
    return diagnosis
