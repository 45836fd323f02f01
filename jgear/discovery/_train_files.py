"""The diagnosis of a train (or of a pair) against a healthy ``[baseline]`` record, from files to files: the case,
its ``[record]`` and ``[baseline]`` in, the JSON report (and optionally ``report.md`` with its figures) out, all or
nothing. ``jgear diagnose`` takes this path when the case has a ``[baseline]``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..case import load_case
from ..errors import CaseError, JGearError
from ..io import Outputs, stage
from ._record import MeasuredRecord, measured_settings, read_measured
from ._train_lines import GearSpec
from ._train_search import TrainDiagnosis, TrainSettings, diagnose_train


def train_gears(case) -> list[GearSpec]:
    """Every gear of the case's train: stage s's pinion on shaft s, its gear on shaft s + 1."""
    shafts = case.shafts
    out = []
    for s, pair in enumerate(case.stages):
        rb = np.asarray(pair.base_radius, float)
        eps = float(pair.transverse_contact_ratio)
        for j, member in enumerate(("pinion", "gear")):
            out.append(GearSpec(s + 1, member, int(pair.teeth[j]), shafts[s + j], float(rb[j]), eps))
    return out


def _triplet(rec: MeasuredRecord, nominal_hz: float):
    if rec.pulse_times is not None:
        angle = rec.angle("input")
    else:  # no tachometer: the nominal constant speed
        angle = 2 * np.pi * nominal_hz * rec.time
    return rec.values, rec.sample_rate, angle


def diagnose_train_files(case_path: str | Path, out: str | Path, report: str | Path | None = None,
                         settings: TrainSettings = TrainSettings()) -> dict:
    """Diagnose ``[record]`` against ``[baseline]`` (same channels) and write ``out`` (JSON); with ``report``
    also a Markdown report and its figure ``<stem>_orders.png``. Returns the report (a dict)."""
    from ..case import nominal_input_speed_hz

    case = load_case(case_path)
    if case.baseline is None:
        raise CaseError("baseline: missing table [baseline] (a train diagnosis compares the record with a healthy "
                        "baseline record of the same machine)")
    rs, bs = measured_settings(case, "record"), measured_settings(case, "baseline")
    outputs = {"--out": Path(out)}
    figure = None
    if report is not None:
        report = Path(report)
        figure = f"{report.stem}_orders.png"
        tsa_figure = f"{report.stem}_tsa.png"
        outputs.update({"--report": report, "the order figure": report.parent / figure,
                        "the TSA figure": report.parent / tsa_figure})
    staged = Outputs(outputs, {"the case file": case_path, "the record file": rs.file, "the baseline file": bs.file})
    nominal = nominal_input_speed_hz(case)
    rec = read_measured(case, "record")
    base = read_measured(case, "baseline")
    if tuple(rec.channels) != tuple(base.channels):
        raise CaseError(f"baseline.channel: the baseline's channels {list(base.channels)} differ from the record's "
                        f"{list(rec.channels)}")
    stage(f"read {Path(rs.file).name} ({rec.duration:.3g} s) and the baseline {Path(bs.file).name} "
          f"({base.duration:.3g} s)")
    gears = train_gears(case)
    ratios = dict(zip(case.shafts, case.speed_ratios))
    result = diagnose_train(gears, ratios, _triplet(rec, nominal), _triplet(base, nominal), settings,
                            progress=stage)
    public = {**result.report, "channels": list(rec.channels)}
    stage("writing the report")
    try:
        with staged:
            staged.path("--out").write_text(json.dumps(public, indent=2, default=float))
            if report is not None:
                plot_train_diagnosis(result, gears, staged.path("the order figure"))
                plot_finding_tsa(result, gears, staged.path("the TSA figure"))
                staged.path("--report").write_text(train_markdown(public, figure, Path(case_path).name,
                                                                  tsa_figure))
    except OSError as e:
        raise JGearError(f"{e.filename or out}: cannot write the report ({e.strerror or e}); nothing written") from None
    return public


def summary(report: dict) -> str:
    """One line: the strongest finding (or none) and how many there are."""
    if report["cause"] == "none":
        return "no significant change against the baseline"
    n = len(report["findings"])
    tooth = f", tooth {report['tooth']}" if report["tooth"] is not None else ""
    return (f"{report['cause']} on stage {report['stage']} {report['member']} ({report['teeth']} T, "
            f"{report['shaft']} shaft{tooth}), held-out gain {report['gain']:.3f}"
            + (f"; {n} findings" if n > 1 else ""))


def train_markdown(report: dict, figure: str | None, title: str, tsa_figure: str | None = None) -> str:
    lines = [f"# Diagnosis of {title}", "", summary(report), "", "| finding | stage | member | teeth | shaft | tooth | "
             "held-out gain | parameters |", "|---|---|---|---|---|---|---|---|"]
    for f in report["findings"]:
        params = ", ".join(f"{k} = {v:.3g}" for k, v in f["parameters"].items())
        lines.append(f"| {f['cause']} | {f['stage']} | {f['member']} | {f['teeth']} | {f['shaft']} | "
                     f"{f['tooth'] if f['tooth'] is not None else '–'} | {f['gain']:.3f} | {params} |")
    if not report["findings"]:
        lines.append("| none | | | | | | | |")
    lines += ["", f"Threshold: held-out gain ≥ {report['threshold']['min_gain']:.2f}"
              + (" (the baseline is at another operating point)"
                 if report["threshold"]["baseline_at_other_operating_point"] else ""), ""]
    if report["unexplained"]:
        lines += ["Lines still ≥ 10 dB above the healthy prediction in both halves (not explained by any candidate):",
                  "", ", ".join(f"{u['shaft']} order {u['order']} (+{u['excess_db']:.0f} dB)"
                                for u in report["unexplained"][:10]), ""]
    if figure:
        lines += [f"![order lines per shaft]({figure})", "",
                  "Per shaft: the record's sideband lines (dB) over the healthy prediction (the baseline through the "
                  "calibrated transfer, plus noise); above zero is what the healthy model does not explain. Lines of "
                  "each finding's gear are marked; the bottom row is what is left after the findings.", ""]
    if tsa_figure:
        lines += [f"![TSA of the finding's shaft]({tsa_figure})", "",
                  "The strongest finding's gear over one revolution of its shaft: its sideband lines only (the mesh "
                  "carriers removed), in the record, in the baseline through the calibrated transfer, and as the "
                  "extended model predicts them; the x axis counts that gear's teeth, the named tooth is marked.", ""]
    return "\n".join(lines)


def plot_train_diagnosis(result: TrainDiagnosis, gears: list[GearSpec], path) -> None:
    """Per shaft: the record's line power over the healthy prediction (dB) before and after the findings, the
    finding's gear's lines marked — the change the baseline does not explain, at a glance."""
    from ..plotting import pyplot

    plt = pyplot()
    shafts = result.shafts
    fig, axes = plt.subplots(2, len(shafts), figsize=(5 * len(shafts), 6), squeeze=False)
    found = {(f["stage"], f["member"]) for f in result.report["findings"]}
    for col, (name, sl) in enumerate(shafts.items()):
        for row, data in enumerate((sl.halves, result.residual[name])):
            ax = axes[row, col]
            excess = 10 * np.log10(np.mean(np.abs(data) ** 2, axis=(0, 1)) / sl.variance.mean(0))
            ax.plot(sl.orders, excess, ".", ms=2, color="0.6", label="all lines")
            for i, fam in sl.families.items():
                g = gears[i]
                if (g.stage, g.member) in found:
                    ax.plot(fam.order, excess[fam.position], ".", ms=3,
                            label=f"stage {g.stage} {g.member} ({g.teeth} T)")
            ax.axhline(0, color="k", lw=0.6)
            ax.set_title(f"{name} shaft" + (" — after the findings" if row else ""))
            ax.set_xlabel(f"order of the {name} shaft")
            ax.set_ylabel("record / healthy prediction, dB")
            if row == 0:
                ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_finding_tsa(result: TrainDiagnosis, gears: list[GearSpec], path) -> None:
    """The strongest finding's gear over one revolution of its shaft (its sideband lines only, first channel):
    record, calibrated baseline and the extended model; without a finding, the first gear of the slowest shaft."""
    from ..plotting import pyplot

    plt = pyplot()
    shafts = result.shafts
    top = result.report["findings"][0] if result.report["findings"] else None
    if top is not None:
        index = next(i for i, g in enumerate(gears) if (g.stage, g.member) == (top["stage"], top["member"]))
    else:
        index = len(gears) - 1
    g = gears[index]
    sl = shafts[g.shaft]
    fam = sl.families[index]
    n = sl.record.samples_per_rev

    def wave(values_at_family):
        lines = np.zeros(sl.record.orders, complex)
        lines[fam.order] = values_at_family
        return np.fft.irfft(lines * n / 2, n=n)

    record = wave(sl.halves[:, 0][:, fam.position].mean(0))
    baseline = wave(np.sqrt(sl.gain[0]) * sl.baseline.lines[0, fam.order])
    residual = result.residual[g.shaft][:, 0][:, fam.position].mean(0)
    model = wave(sl.halves[:, 0][:, fam.position].mean(0) - residual)
    teeth = np.arange(n) / n * g.teeth
    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot(teeth, baseline, color="0.6", lw=0.8, label="baseline (calibrated)")
    ax.plot(teeth, record, color="C0", lw=0.9, label="record")
    ax.plot(teeth, model, color="C3", lw=1.0, label="extended model")
    if top is not None and top.get("tooth") is not None:
        ax.axvline(top["tooth"], color="C3", ls="--", lw=0.8)
        ax.annotate(f"tooth {top['tooth']}", (top["tooth"], ax.get_ylim()[1]), color="C3", fontsize=8,
                    ha="center", va="bottom")
    what = f"{top['cause']}: " if top is not None else "no finding: "
    ax.set_title(f"{what}stage {g.stage} {g.member} ({g.teeth} T), {g.shaft} shaft — sideband lines of its mesh")
    ax.set_xlabel(f"tooth of the {g.teeth}-tooth gear (one revolution of the {g.shaft} shaft)")
    ax.set_ylabel("acceleration, m/s² (first channel)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
