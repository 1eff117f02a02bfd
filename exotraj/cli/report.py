"""The ``exotraj report`` command, and report.html for ``plan``, ``simulate`` and ``check``.

``exotraj report DIR [DIR ...] --out FILE_OR_DIR``: one page of existing output folders of
``plan`` or ``simulate`` (several: one page comparing them). ``--out`` ending in ``.html`` is a
file (replaced only if it is an exotraj page), anything else a folder that receives report.html
under the output-folder rule of every command. Exit 0, or 2 for a folder that is no output.

``write_folder_report`` is what ``plan`` and ``simulate`` call inside their ``writing`` block;
``GateReport`` collects ``check --report DIR``'s runs and writes the gate's page.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from exotraj.cli.common import EXIT_OK, ExotrajUsageError, claim_output, holding_outputs, writing

__all__ = ["GateReport", "add_report_parser", "run_report", "write_folder_report"]

_GENERATOR = '<meta name="generator" content="exotraj'


def write_folder_report(folder: Path, protocol: Any = None, seat: Any = None,
                        reference_rad: Any = None) -> Path:
    """report.html of the output folder being written (its files already in ``folder``);
    ``reference_rad``: a simulation's planned angles where its files do not hold them."""
    from exotraj.export.report_file import REPORT_FILE, write_report_html
    from exotraj.plots.report import render_page, view_from_folder

    view = view_from_folder(folder, protocol=protocol, seat=seat, reference_rad=reference_rad)
    return write_report_html(folder / REPORT_FILE, render_page([view]))


def _write_file(path: Path, html: str) -> None:
    """``html`` to ``path`` atomically; an existing file only if exotraj wrote it."""
    from exotraj.export.report_file import network_references

    if path.exists() and (path.is_dir() or _GENERATOR not in path.read_text(errors="replace")):
        raise ExotrajUsageError(f"--out {path}: exists and is not an exotraj report; give a new "
                                "file or a folder")
    if not path.parent.is_dir():
        raise ExotrajUsageError(f"--out {path}: the folder {path.parent} does not exist")
    if network_references(html):
        raise ExotrajUsageError(f"{path}: the page would reach the network")
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(html)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def run_report(args: argparse.Namespace) -> int:
    """``exotraj report`` (module docstring)."""
    from exotraj.export.report_file import REPORT_FILE, write_report_html
    from exotraj.plots.report import render_page, view_from_folder

    out = Path(args.out)
    target = None if out.suffix == ".html" else claim_output(args, out)
    views = [view_from_folder(folder) for folder in args.dir]
    html = render_page(views)
    if target is None:
        _write_file(out, html)
        written = out
    else:
        with writing(target) as folder:
            write_report_html(folder / REPORT_FILE, html)
        written = out / REPORT_FILE
    print(f"wrote {written} ({len(views)} view{'s' if len(views) > 1 else ''}, "
          f"{len(html.encode()) / 1024:.0f} kB); open it in a browser (no network needed)")
    return EXIT_OK


def add_report_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``report`` to ``subparsers`` (from ``ArgumentParser.add_subparsers``)."""
    parser = subparsers.add_parser(
        "report", help="one self-contained report.html of existing plan/simulate folders")
    parser.add_argument("dir", type=Path, nargs="+", help="output folders of plan or simulate")
    parser.add_argument("--out", type=Path, required=True,
                        help="FILE.html, or a folder that receives report.html")
    parser.set_defaults(run=holding_outputs(run_report))
    return parser


@dataclass
class GateReport:
    """The runs of ``check --report DIR`` and their page: ``add`` each outcome as it comes,
    ``write`` at the end (the folder claimed before anything runs, as every ``--out``)."""

    target: Any
    path: Path
    views: list[Any] = field(default_factory=list)
    rows: list[Any] = field(default_factory=list)
    exo: Any = None

    @classmethod
    def claim(cls, args: argparse.Namespace, exo: Any = None) -> GateReport | None:
        """The page of ``--report`` (None without it); ``exo``: the device the runs are on."""
        if getattr(args, "report", None) is None:
            return None
        return cls(claim_output(args, args.report), Path(args.report), exo=exo)

    def add(self, outcome: Any, run: Any = None) -> None:
        """One outcome (``ExerciseReport`` or ``RunProblem``); ``run``: (protocol, patient,
        result) of a run that has one."""
        from exotraj.plots.report import GateRow

        if run is None:
            self.rows.append(GateRow(outcome.label, False, getattr(outcome, "message", ""),
                                     None))
            return
        view = _run_view(self.exo, outcome, *run)
        self.views.append(view)
        detail = "\n".join(f"{c.name} {'ok' if c.passed else 'FAIL'}: {c.detail}"
                            for c in outcome.checks)  # one line each on the page
        self.rows.append(GateRow(outcome.label, outcome.passed, detail, view.view_id))

    def write(self) -> Path:
        from exotraj.export.report_file import REPORT_FILE, write_report_html
        from exotraj.plots.report import render_page

        html = render_page(self.views, title="exotraj check: the gate", gate=self.rows)
        with writing(self.target) as folder:
            write_report_html(folder / REPORT_FILE, html)
        return self.path / REPORT_FILE


def _run_view(exo: Any, outcome: Any, protocol: Any, patient: Any, result: Any) -> Any:
    """The view of one checked run held in memory (sagittal or frontal result) on the device
    ``exo`` (None: the default)."""
    from exotraj.export.simulation_files import simulation_columns
    from exotraj.plots.report.sources import view_from_record

    frontal = protocol.plane == "frontal"
    columns = result.columns() if frontal else simulation_columns(result)
    metadata = {"exercise": protocol.name, "scenario": outcome.scenario,
                "patient": {"height_m": patient.height_m, "mass_kg": patient.mass_kg,
                            "sex": patient.sex, "table": patient.table},
                "checks": outcome.to_json()["checks"]}
    return view_from_record(kind="simulation", columns=columns, metadata=metadata,
                            protocol=protocol, title=outcome.label, exo=exo,
                            reference_rad=result.reference_rad if frontal
                            else result.reference_angle_rad)
