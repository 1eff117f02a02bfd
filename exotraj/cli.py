"""The ``exotraj`` command line: thin; every command is a few calls into the stages.

Exit codes: 0 success, 1 the job ran but its result failed (infeasible, a check failed),
2 invalid input (the message names the file or option, the value and what is allowed).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from exotraj import __version__
from exotraj.errors import ExotrajError, InfeasiblePlan

__all__ = ["main"]

EXIT_OK, EXIT_FAILED, EXIT_INVALID = 0, 1, 2


def _add_patient_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--height-m", type=float, default=1.75, help="patient height [m]")
    parser.add_argument("--mass-kg", type=float, default=75.0, help="patient mass [kg]")
    parser.add_argument("--sex", default="male", choices=("male", "female"),
                        help="selects the de Leva rows (Winter's table is for both)")
    parser.add_argument("--table", default="winter", choices=("winter", "deleva"),
                        help="anthropometric table (never mixed within one model)")


def _cmd_urdf(args: argparse.Namespace) -> int:
    from exotraj.model import (
        Exoskeleton,
        Patient,
        compare_with_table,
        read_urdf_patient,
        write_urdfs,
    )
    from exotraj.model.from_urdf import standing_com_height_m

    exo = Exoskeleton()
    comparison = None
    if args.from_urdf:
        source = read_urdf_patient(args.from_urdf)
        body = source.body
        comparison = compare_with_table(source, table=args.table)
        who = (f"{source.source.name}: {source.mass_kg:.2f} kg, stature estimated "
               f"{source.estimated_height_m:.3f} m")
    else:
        patient = Patient(args.height_m, args.mass_kg, sex=args.sex, table=args.table)
        body = patient.segments()
        who = f"patient {patient.height_m} m, {patient.mass_kg} kg ({patient.table}, {patient.sex})"
    paths = write_urdfs(body, exo, args.out)
    summary = {
        "patient": who,
        "patient_mass_kg": body.total_mass_kg,
        "exoskeleton_mass_kg": exo.total_mass_kg,
        "standing_com_height_m": standing_com_height_m(body),
        "urdf": {name: str(path) for name, path in paths.items()},
    }
    if comparison is not None:
        summary["comparison_with_" + comparison.table] = {
            name: {"urdf": a, "table": b, "difference": a - b} for name, a, b in comparison.rows
        }
    if args.json:
        print(json.dumps(summary, indent=2))
        return EXIT_OK
    print(who)
    print(f"patient {body.total_mass_kg:.2f} kg + exoskeleton {exo.total_mass_kg:.2f} kg; "
          f"standing COG height of the patient {summary['standing_com_height_m']:.3f} m")
    print(f"{'segment':<8}{'length m':>10}{'mass kg':>10}{'COM z m':>10}{'I_yy kg m2':>12}")
    for seg in (body.foot, body.shank, body.thigh, body.hat):
        print(f"{seg.name:<8}{seg.length_m:>10.3f}{seg.mass_kg:>10.2f}{seg.com_m[2]:>10.3f}"
              f"{seg.inertia_kg_m2[1, 1]:>12.4f}")
    if comparison is not None:
        print(f"\ncross-check against {comparison.table} at {comparison.height_m:.3f} m, "
              f"{comparison.mass_kg:.2f} kg:")
        print(comparison.format())
    for name, path in paths.items():
        print(f"wrote {path}  ({name})")
    return EXIT_OK


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="exotraj", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"exotraj {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    urdf = sub.add_parser("urdf", help="write the patient + exoskeleton URDFs")
    _add_patient_options(urdf)
    urdf.add_argument("--from-urdf", type=Path, default=None,
                      help="read the segments from a full-body URDF instead of a table")
    urdf.add_argument("--out", type=Path, default=Path("out/urdf"), help="output folder")
    urdf.add_argument("--json", action="store_true", help="print one JSON object")
    urdf.set_defaults(run=_cmd_urdf)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except InfeasiblePlan as err:
        print(f"exotraj {args.command}: infeasible: {err}", file=sys.stderr)
        return EXIT_FAILED
    except ExotrajError as err:
        print(f"exotraj {args.command}: error: {err}", file=sys.stderr)
        return EXIT_INVALID


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
