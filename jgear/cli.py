"""The ``jgear`` command line. Bad input: exit code 2 and one line naming the key or file; nothing written."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from .errors import JGearError


def _stiffness_curve(pair, per_pitch: int):
    import jax

    from .stiffness import MeshStiffness

    mesh = MeshStiffness(pair)
    theta, k, pairs = jax.jit(lambda m: m.revolution(per_pitch))(mesh)
    return mesh, np.degrees(np.asarray(theta)), np.asarray(k), np.asarray(pairs)


def cmd_stiffness(args) -> int:
    from .io import load_case, write_csv
    from .plotting import plot_mesh_stiffness

    case = load_case(args.case)
    if case.faults:
        kinds = sorted({str(f.get("kind")) for f in case.faults})
        raise JGearError(f"fault: kinds {kinds} are not supported by this jgear version (healthy stiffness only)")
    mesh, theta, k, pairs = _stiffness_curve(case.pair, args.per_pitch)
    if not np.all(np.isfinite(k)):
        raise JGearError(f"{args.case}: the stiffness computation gave non-finite values; nothing written")
    write_csv(
        args.out,
        {"pinion_angle_deg": theta, "mesh_stiffness": k, "pairs_in_contact": pairs},
        {"pairs_in_contact": "%d"},
    )
    if args.plot:
        plot_mesh_stiffness(theta, k, pairs, args.plot, title=Path(args.case).name, mean=float(mesh.mean()))
    print(f"wrote {args.out}: {k.size} positions, mean {float(mesh.mean()):.4e} N/m, min {k.min():.4e}, max {k.max():.4e}")
    return 0


def cmd_demo(args) -> int:
    from .demo import run_demo

    run_demo(Path(args.out))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="jgear", description="Differentiable gear mesh stiffness and dynamics.")
    sub = parser.add_subparsers(dest="command", required=True)
    s = sub.add_parser("stiffness", help="mesh stiffness over one pinion revolution to CSV")
    s.add_argument("case", help="case file (TOML)")
    s.add_argument("--out", required=True, help="output CSV: pinion_angle_deg,mesh_stiffness,pairs_in_contact")
    s.add_argument("--plot", help="optional figure (PNG)")
    s.add_argument("--per-pitch", type=int, default=64, help="positions per mesh period (default 64)")
    s.set_defaults(func=cmd_stiffness)
    d = sub.add_parser("demo", help="the main job on the built-in example, with figures")
    d.add_argument("--out", default="jgear-demo", help="folder for the figures and tables (default ./jgear-demo)")
    d.set_defaults(func=cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except JGearError as e:
        print(f"jgear: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
