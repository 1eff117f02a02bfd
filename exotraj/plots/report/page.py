"""report.html as text: one page of one or several ``ReportView``s, self-contained.

Everything is inline (style, script, SVG, the data as JSON in a ``<script
type="application/json">``); the page names no URL, so it opens offline from any folder. The
data of each view carries the CSV's own columns at the animated samples (``rows``), nine
significant digits as in the CSV, so a reader can check the page against the files.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from html import escape

import numpy as np

from exotraj._version import __version__
from exotraj.plots.report.script import SCRIPT, STYLE
from exotraj.plots.report.svg import (
    COG_COLOUR,
    OKABE_ITO,
    ZMP_COLOUR,
    Series,
    Stage,
    chart_svg,
    posture_svg,
    stage_for,
    stage_svg,
)
from exotraj.plots.report.view import SIGN_CONVENTION, GateRow, ReportView, peak_ratio

__all__ = ["render_page", "view_data"]


def _csv_number(value: float) -> float | None:
    return None if not math.isfinite(value) else float(f"{value:.9g}")


def view_data(view: ReportView, stage: Stage) -> dict[str, object]:
    """The JSON the script animates (pixels of the stage, degrees, N m) and the CSV rows."""
    from exotraj.plots.report.svg import _feet  # the same feet as the static drawing

    def flat(chain: tuple[str, ...]) -> list[list[float]]:
        xs = np.column_stack([stage.x(view.points[p][:, 0]) for p in chain])
        ys = np.column_stack([stage.y(view.points[p][:, 1]) for p in chain])
        return np.stack([xs, ys], axis=2).reshape(len(xs), -1).tolist()

    lo, hi = stage.x(view.support_lo_m), stage.x(view.support_hi_m)
    return {
        "t": np.round(view.time_s, 4).tolist(),
        "fig": [flat(c) for c in view.chains], "feet": [flat(c) for c in _feet(view)],
        "head": np.column_stack([stage.x(view.points["head"][:, 0]),
                                 stage.y(view.points["head"][:, 1])]).tolist(),
        "com": stage.x(view.com_m).tolist(), "zmp": stage.x(view.zmp_m).tolist(),
        "sup": np.column_stack([lo, np.round(hi - lo, 1)]).tolist(),
        "deg": np.round(np.degrees(view.angle_rad), 1).tolist(),
        "nm": np.round(view.torque_nm, 1).tolist(),
        "perkg": np.round(view.torque_nm / view.mass_kg, 3).tolist(),
        "phases": [list(p) for p in view.phases],
        "rows": view.rows.tolist(),
        "columns": {k: [_csv_number(float(v)) for v in vals] for k, vals in view.columns.items()},
    }


def _json_script(data: dict[str, object]) -> str:
    text = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    return f'<script type="application/json" class="view-data">{text}</script>'


def _verdict(view: ReportView) -> str:
    failed = [(name, detail) for name, ok, detail in view.checks if not ok]
    if not view.checks:
        return '<p class="verdict">no checks recorded</p>'
    if failed:
        name, detail = failed[0]
        return (f'<p class="verdict fail">FAIL: {escape(name)}: {escape(detail)}</p>')
    j, ratio = peak_ratio(view)
    return (f'<p class="verdict pass">PASS: all {len(view.checks)} checks. Limiting: ZMP '
            f'margin {view.margin_m * 1000:.1f} mm; {escape(view.joint_labels[j])} at '
            f"{ratio * 100:.0f} % of its motor limit</p>")


def _facts(view: ReportView) -> str:
    rows = "".join(f"<dt>{escape(k)}</dt><dd>{escape(v)}</dd>" for k, v in view.facts)
    return f'<dl class="facts">{rows}</dl>'


def _readout(view: ReportView) -> str:
    head = ("<tr><th>joint</th><th class=num>angle [deg]</th><th class=num>torque [N m]</th>"
            "<th class=num>[N m/kg]</th><th class=num>motor limit [N m]</th></tr>")
    rows = "".join(
        f"<tr><td>{escape(label)}</td><td class=num data-cell='deg:{j}'></td>"
        f"<td class=num data-cell='nm:{j}'></td><td class=num data-cell='perkg:{j}'></td>"
        f"<td class=num>{view.torque_limit_nm[j]:.0f}</td></tr>"
        for j, label in enumerate(view.joint_labels))
    return f'<table class="readout">{head}{rows}</table>'


def _margins(view: ReportView) -> str:
    head = ("<tr><th>joint</th><th class=num>range [deg]</th><th class=num>peak |torque| "
            "[N m]</th><th class=num>[N m/kg]</th><th class=num>limit [N m]</th>"
            "<th class=num>of limit</th></tr>")
    deg = np.degrees(view.angle_rad)
    rows = "".join(
        f"<tr><td>{escape(label)}</td><td class=num>{deg[:, j].min():+.1f} .. "
        f"{deg[:, j].max():+.1f}</td><td class=num>{view.peak_torque_nm[j]:.1f}</td>"
        f"<td class=num>{view.peak_torque_nm[j] / view.mass_kg:.2f}</td>"
        f"<td class=num>{view.torque_limit_nm[j]:.0f}</td>"
        f"<td class=num>{view.peak_torque_nm[j] / view.torque_limit_nm[j] * 100:.0f} %</td>"
        "</tr>" for j, label in enumerate(view.joint_labels))
    checks = "".join(f"<tr><td>{escape(n)}</td><td class='{'pass' if ok else 'fail'}'>"
                     f"{'pass' if ok else 'FAIL'}</td><td>{escape(d)}</td></tr>"
                     for n, ok, d in view.checks)
    return (f"<h3>Margins</h3><p>ZMP margin to the footplate edge: <b>{view.margin_m * 1000:.1f}"
            f" mm</b> (smallest, at {view.margin_time_s:.2f} s, along {view.axis_name}; "
            f"&lt; 0: outside the support)</p><table>{head}{rows}</table>"
            f"<h3>Checks</h3><table>{checks}</table>")


def _postures(view: ReportView, stage: Stage) -> str:
    times = [(start, label) for start, _, label in view.phases]
    times.append((float(view.time_s[-1]), "end"))
    if not view.phases:
        times = [(float(view.time_s[0]), "start"), (float(view.time_s[-1]), "end")]
    figures = []
    for t, label in times:
        k = int(np.argmin(np.abs(view.time_s - t)))
        figures.append(posture_svg(view, stage, k, f"{view.time_s[k]:.1f} s: {label}"))
    return f'<h3>Key postures</h3><div class="postures">{"".join(figures)}</div>'


def _charts(view: ReportView) -> str:
    n_colours = len(OKABE_ITO)
    labels = [label.split(" (")[0] for label in view.joint_labels]  # short, for the legends
    angles = [Series(label, np.degrees(view.angle_rad[:, j]), OKABE_ITO[j % n_colours])
              for j, label in enumerate(labels)]
    if view.reference_rad is not None:
        angles += [Series(f"{label} planned", np.degrees(view.reference_rad[:, j]),
                          OKABE_ITO[j % n_colours], dashed=True)
                   for j, label in enumerate(labels)]
    per_kg = [Series(label, view.torque_nm[:, j] / view.mass_kg, OKABE_ITO[j % n_colours])
              for j, label in enumerate(labels)]
    limits = sorted({round(s * v / view.mass_kg, 3) for v in view.torque_limit_nm
                     for s in (-1, 1)})
    axis = view.axis_name
    zmp = [Series(f"ZMP {axis}", view.zmp_m, ZMP_COLOUR),
           Series(f"COG {axis} (ground projection)", view.com_m, COG_COLOUR)]
    if view.zmp_ref_m is not None:
        zmp.append(Series("ZMP reference", view.zmp_ref_m, "#000000", dashed=True))
    return "".join([
        chart_svg("joint angles, clinical convention", "deg", view.time_s, angles, view.phases),
        chart_svg("motor torque per kg of body mass (dashed: motor limits)", "N m/kg",
                  view.time_s, per_kg, view.phases, limits=tuple(limits)),
        chart_svg(f"ZMP and COG along {axis} in the shaded support region", "m", view.time_s,
                  zmp, view.phases, band=(view.support_lo_m, view.support_hi_m)),
    ])


def _section(view: ReportView) -> str:
    stage = stage_for(view)
    phases = "".join(f"<li>{escape(label)} <span class=note>({a:.1f}-{b:.1f} s)</span></li>"
                     for a, b, label in view.phases) or "<li>(no protocol found)</li>"
    n = len(view.rows)
    return f"""
<section class="view" id="{view.view_id}" data-view>
<h2>{escape(view.title)}</h2>
{_verdict(view)}
{_facts(view)}
<div class="live">
<div>{stage_svg(view, stage)}
<div class="controls"><button type="button" class="play">Play</button>
<input type="range" class="slider" min="0" max="{n - 1}" step="1" value="0"
 aria-label="time"><span class="clock"></span></div>
<div class="phase-now"></div></div>
<div>{_readout(view)}<p class="note">{escape(SIGN_CONVENTION)}</p></div>
</div>
<h3>Phases</h3><ol class="phases">{phases}</ol>
{_postures(view, stage)}
{_margins(view)}
<h3>Over time</h3>
{_charts(view)}
{_json_script(view_data(view, stage))}
</section>"""


def _run_cell(row: GateRow) -> str:
    if row.view_id is None:
        return escape(row.label)
    return f'<a href="#{row.view_id}">{escape(row.label)}</a>'


def _gate_table(rows: list[GateRow]) -> str:
    body = "".join(
        f"<tr><td>{_run_cell(r)}</td><td class='{'pass' if r.passed else 'fail'}'>"
        f"{'PASS' if r.passed else 'FAIL'}</td><td>{escape(r.detail)}</td></tr>" for r in rows)
    return ("<table class='gate'><tr><th>run</th><th>verdict</th><th>checks</th></tr>"
            f"{body}</table>")


def _comparison(views: list[ReportView]) -> str:
    rows = []
    for v in views:
        j, ratio = peak_ratio(v)
        rows.append(GateRow(v.title, v.passed,
                            f"{v.time_s[-1]:.1f} s; ZMP margin {v.margin_m * 1000:.1f} mm; "
                            f"peak {v.joint_labels[j]} {v.peak_torque_nm[j] / v.mass_kg:.2f} "
                            f"N m/kg ({ratio * 100:.0f} % of its motor)", v.view_id))
    return _gate_table(rows)


def _unique_ids(views: list[ReportView]) -> list[ReportView]:
    """The views with distinct ids (the same run compared twice: ``-2``, ``-3``...)."""
    seen: dict[str, int] = {}
    out = []
    for view in views:
        seen[view.view_id] = seen.get(view.view_id, 0) + 1
        n = seen[view.view_id]
        out.append(view if n == 1 else replace(view, view_id=f"{view.view_id}-{n}"))
    return out


def render_page(views: list[ReportView], title: str | None = None,
                gate: list[GateRow] | None = None) -> str:
    """The whole report.html: one view, several compared, or a gate's table (``gate``: its
    rows, each linking to its view on the page)."""
    views = _unique_ids(views)
    title = title or (views[0].title if len(views) == 1 else "exotraj report")
    summary = ""
    if gate is not None:
        summary = f"<h2>Gate</h2>{_gate_table(gate)}"
    elif len(views) > 1:
        summary = f"<h2>Comparison</h2>{_comparison(views)}"
    sections = "".join(_section(v) for v in views)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="exotraj {escape(__version__)}">
<title>{escape(title)}</title>
<style>{STYLE}</style></head>
<body>
<h1>{escape(title)}</h1>
<p class="note">exotraj {escape(__version__)}. Press Play or move the slider; the summary
below each view reads without playing, and prints on one or two pages per view.</p>
{summary}
{sections}
<script>{SCRIPT}</script>
</body></html>
"""
