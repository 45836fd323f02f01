"""``jgear demo``: the main job on the built-in example (the 23/84 spur pair of the cylindrical-gear fault study)."""

from __future__ import annotations

from pathlib import Path

import jax
import numpy as np

from .case import example_case_path, load_case
from .faults import RootCrack
from .geometry import tooth_profile
from .io import stage, write_csv
from .stiffness import MeshStiffness, iso6336_stiffness

EXAMPLE_RECORD = {"pinion_speed_rpm": 3000.0, "pinion_torque": 20.0, "crack_tooth": 7, "crack_depth": 1.2e-3,
                  "damping_ratio": 0.065, "gain": 1.15, "snr_db": 28.0, "seed": 7}


def example_record(out: Path, duration: float = 1.0, sample_rate: float = 51200.0) -> Path:
    """Write the built-in example record and its case file into ``out``; returns the case path.

    The "measurement": the example pair at 3000 rpm and 20 N m with a 1.2 mm root crack on pinion tooth 7, a mesh
    damping ratio of 0.065 (the case says 0.05), a sensor gain of 1.15 and white noise at 28 dB SNR, simulated by
    jgear's 6-DOF model at 4 × the sample rate (Dopri8 on a jump-aligned grid) and passed through the acquisition
    filter. The case file knows none of this: it holds the healthy design and the ``[record]`` table."""
    import dataclasses
    import tomllib

    import tomli_w

    from . import signals
    from .case import build_mesh, build_model

    e = EXAMPLE_RECORD
    case = load_case(example_case_path())
    truth = dataclasses.replace(
        case, operating={**case.operating, "pinion_speed_rpm": e["pinion_speed_rpm"],
                         "pinion_torque": e["pinion_torque"], "mesh_damping_ratio": e["damping_ratio"]},
        faults=[{"kind": "crack", "member": "pinion", "tooth": e["crack_tooth"], "depth": e["crack_depth"]}])
    mesh, faults = build_mesh(truth)
    model = build_model(truth, mesh, faults)
    factor = 4  # 204.8 kHz: above 4 x the highest natural frequency (13.1 kHz)
    start = 0.05  # s of start-up discarded before the filter's history
    channel = ("pinion_y_acceleration",)
    plan = signals.AcquisitionPlan(model, duration, sample_rate, channels=channel, factor=factor)
    r, plan = signals.acquire(model, duration, sample_rate, start + plan.min_transient, channel, factor)
    x = np.asarray(r.channels["pinion_y_acceleration"]) * e["gain"]
    rng = np.random.default_rng(e["seed"])
    x = x + rng.normal(size=x.size) * np.sqrt(np.mean(x**2)) * 10 ** (-e["snr_db"] / 20)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "record.csv", {"time": np.asarray(r.time), "pinion_y_acceleration": x},
              comment=plan.describe() + "; then the sensor's gain and noise")
    doc = tomllib.loads(example_case_path().read_text())
    doc["operating"] = {"pinion_speed_rpm": e["pinion_speed_rpm"], "pinion_torque": e["pinion_torque"]}
    doc["record"] = {"file": "record.csv", "sample_rate": sample_rate, "channel": "pinion_y_acceleration"}
    path = out / "diagnose_case.toml"
    path.write_text("# jgear demo: the example pair with a measured record (its cause hidden)\n" + tomli_w.dumps(doc))
    return path


def run_demo(out: Path, per_pitch: int = 64, record_duration: float = 0.5) -> dict:
    """Compute, plot and summarise the healthy mesh stiffness of the example pair, its response, and a diagnosis of
    the built-in example record; returns the numbers."""
    from .plotting import plot_demo

    stage("mesh stiffness of the example pair by the potential-energy method, healthy and cracked")
    case = load_case(example_case_path())
    pair = case.pair
    # healthy is the zero-depth crack (one code path, and one compiled program for both curves and both responses)
    crack = lambda depth: RootCrack("pinion", 0, depth, np.radians(45.0))
    mesh = MeshStiffness(pair, faults=(crack(0.0),))
    revolution = jax.jit(lambda m: (m.revolution(per_pitch), m.mean()))
    (theta, k, pairs), mean = revolution(mesh)
    theta_deg, k, pairs = np.degrees(np.asarray(theta)), np.asarray(k), np.asarray(pairs)
    start, end = (float(v) for v in pair.contact_window)
    local = np.linspace(start, end, 200, endpoint=False)
    c = jax.jit(lambda m, x: m.components(x))(mesh, local)  # compiled: eagerly it dispatches op by op
    comps = {}
    for name in ("bending", "shear", "axial", "foundation"):
        v = np.asarray(getattr(c.teeth, name))
        comps[f"{name} (pinion)"] = v[:, 0]
        comps[f"{name} (gear)"] = v[:, 1]
    comps["Hertz"] = np.asarray(c.hertz)
    iso = iso6336_stiffness(pair)
    mean = float(mean)
    # the same pair with a 1.5 mm root crack (45°, the cylindrical-gear fault study's model) on pinion tooth 0
    cracked = MeshStiffness(pair, faults=(crack(1.5e-3),))
    (_, k_crack, _), mean_crack = revolution(cracked)
    k_crack, mean_crack = np.asarray(k_crack), float(mean_crack)
    result = {
        "theta_deg": theta_deg,
        "k": k,
        "k_crack": k_crack,
        "pairs": pairs,
        "mean": mean,
        "iso": float(iso.mesh_stiffness),
        "period_samples": per_pitch,
        "local_deg": np.degrees(local),
        "components": comps,
        "profiles": [tuple(np.asarray(a) for a in jax.jit(tooth_profile, static_argnums=1)(pair, m)) for m in (0, 1)],
    }
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "tvms.csv", {"pinion_angle_deg": theta_deg, "mesh_stiffness": k, "pairs_in_contact": pairs},
              {"pairs_in_contact": "%d"})
    write_csv(out / "tvms_crack.csv",
              {"pinion_angle_deg": theta_deg, "mesh_stiffness": k_crack, "pairs_in_contact": pairs},
              {"pairs_in_contact": "%d"})
    plot_demo(result, out / "mesh_stiffness.png")
    z1, z2 = pair.teeth
    # the dynamic response of the cylindrical-gear fault study's 6-DOF model, healthy and cracked, over four pinion
    # revolutions
    from .case import CaseFaults, build_model
    from .plotting import plot_response
    from .signals import acquire

    stage("6-DOF response of the healthy and the cracked pair over four pinion revolutions")
    fs = 51200.0
    f_p = float(case.operating.get("pinion_speed_rpm", 1500.0)) / 60.0
    responses, rms = {}, {}
    for name, m in (("healthy", mesh), ("1.5 mm crack", cracked)):  # records as an acquisition chain gives them
        r, _ = acquire(build_model(case, m, CaseFaults()), 4.0 / f_p, fs, transient=0.02,
                       channels=("dte", "pinion_y_acceleration"))
        responses[name] = (r.time, r.channels["dte"])
        rms[name] = float(np.sqrt(np.mean(np.asarray(r.channels["pinion_y_acceleration"]) ** 2)))
    plot_response(responses, fs, z1 * f_p, f_p, out / "response.png")
    result["rms_acceleration"] = rms
    rpm = float(case.operating.get("pinion_speed_rpm", 1500.0))
    fm = float(pair.mesh_frequency(rpm * 2 * np.pi / 60))
    lines = [
        f"jgear demo: healthy spur pair {z1}/{z2}, m = {float(pair.module) * 1e3:g} mm, "
        f"b = {float(pair.face_width) * 1e3:g} mm",
        f"  contact ratio eps_alpha      {float(pair.transverse_contact_ratio):.4f}",
        f"  mesh frequency at {rpm:g} rpm  {fm:.2f} Hz",
        f"  energy method k min/mean/max {k.min():.4e} / {mean:.4e} / {k.max():.4e} N/m",
        f"  ISO 6336-1 method B c_ga*b    {float(iso.mesh_stiffness):.4e} N/m (c' = {float(iso.single):.3f}, "
        f"c_ga = {float(iso.mesh_alpha):.3f} N/(mm um))",
        f"  energy / ISO                  {mean / float(iso.mesh_stiffness):.3f}",
        f"  1.5 mm root crack (45 deg) on pinion tooth 0: min {k_crack.min() / k.min() - 1:+.1%}, "
        f"mean over the revolution {mean_crack / mean - 1:+.2%}",
        f"  6-DOF response at {rpm:g} rpm: RMS pinion y acceleration {rms['healthy']:.4g} m/s^2 healthy, "
        f"{rms['1.5 mm crack']:.4g} m/s^2 cracked",
        f"  wrote {out / 'tvms.csv'}, {out / 'tvms_crack.csv'}, {out / 'mesh_stiffness.png'} "
        f"and {out / 'response.png'}",
    ]
    print("\n".join(lines))
    # the discovery: diagnose the built-in example record (a hidden cause) against the healthy design
    from .discovery import diagnose_files

    stage(f"writing the built-in example record ({record_duration:g} s at 51.2 kHz, its cause hidden)")
    case_path = example_record(out, record_duration)
    print(f"  diagnosing the built-in example record {out / 'record.csv'} ({record_duration:g} s at 51.2 kHz, its "
          "cause hidden from the case file) ...", flush=True)
    diagnose_files(case_path, out / "report.json", out / "report.md")
    import json

    result["diagnosis"] = json.loads((out / "report.json").read_text())
    print("  " + result["diagnosis"]["conclusion"])
    return result
