"""The cohort's page: ``report.html``, one self-contained file (no script, no network).

A pass/fail matrix (patients down, exercise x scenario across; each cell the outcome, its
margin in mm, and a link to the run's files when the cohort kept them), then the smallest
margin of each run against height and against BMI as two inline SVG scatter plots, one colour
per exercise (Okabe-Ito, safe for colour-blind readers), and the summary's numbers. Plain
HTML + SVG: it opens from a USB stick on a clinic PC and prints as it shows.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence

from exotraj.cohort.jobs import CohortRow
from exotraj.cohort.summary import CohortSummary

__all__ = ["cohort_page"]

#: Okabe-Ito colours (colour-blind safe).
COLOURS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442",
           "#000000")
OUTCOME_COLOURS = {"kept": "#cfe8d8", "safe_stop": "#d7e3f4", "refused": "#f3e0b5",
                   "lost": "#f4c7c3", "error": "#dddddd"}
_STYLE = """body{font-family:system-ui,sans-serif;margin:1.5em;color:#222}
table{border-collapse:collapse;font-size:0.85em}td,th{border:1px solid #bbb;padding:2px 6px}
th{background:#eee}td.c{text-align:center}h1{font-size:1.4em}svg{margin:0.5em 1em 0 0}
@media print{body{margin:0.5cm}a{color:inherit;text-decoration:none}}"""


def _scatter(rows: Sequence[CohortRow], attr: str, label: str, exercises: list[str]) -> str:
    """An SVG scatter of the margin [mm] against ``attr`` (one colour per exercise)."""
    ran = [r for r in rows if math.isfinite(r.zmp_margin_m)]
    w, h, pad = 420, 260, 45
    if not ran:
        return f"<p>No run to plot against {html.escape(label)}.</p>"
    xs = [getattr(r, attr) for r in ran]
    ys = [1000 * r.zmp_margin_m for r in ran]
    x0, x1 = min(xs), max(xs) + (1e-9 if max(xs) == min(xs) else 0)
    y0, y1 = min(min(ys), 0.0), max(max(ys), 1.0)

    def px(x: float) -> float:
        return pad + (x - x0) / (x1 - x0) * (w - 1.5 * pad)

    def py(y: float) -> float:
        return h - pad - (y - y0) / (y1 - y0) * (h - 1.5 * pad)

    parts = [f'<svg width="{w}" height="{h}" role="img" aria-label="margin against {label}">',
             f'<rect x="{pad}" y="{pad / 2}" width="{w - 1.5 * pad}" height="{h - 1.5 * pad}" '
             'fill="none" stroke="#888"/>',
             f'<line x1="{pad}" x2="{w - pad / 2}" y1="{py(0):.1f}" y2="{py(0):.1f}" '
             'stroke="#D55E00" stroke-dasharray="4 3"/>',
             f'<text x="{w / 2}" y="{h - 8}" text-anchor="middle">{html.escape(label)}</text>',
             f'<text x="12" y="{h / 2}" transform="rotate(-90 12 {h / 2})" '
             'text-anchor="middle">smallest margin [mm]</text>']
    for value, anchor in ((x0, "start"), (x1, "end")):
        parts.append(f'<text x="{px(value):.1f}" y="{h - pad + 14}" text-anchor="{anchor}">'
                     f"{value:.3g}</text>")
    for value in (y0, y1):
        parts.append(f'<text x="{pad - 4}" y="{py(value) + 4:.1f}" text-anchor="end">'
                     f"{value:.0f}</text>")
    for r, x, y in zip(ran, xs, ys, strict=True):
        colour = COLOURS[exercises.index(r.exercise) % len(COLOURS)]
        parts.append(f'<circle cx="{px(x):.1f}" cy="{py(y):.1f}" r="3.5" fill="{colour}">'
                     f"<title>{html.escape(r.patient_id)} {html.escape(r.exercise)} "
                     f"{html.escape(r.run_label)}: {y:.1f} mm</title></circle>")
    parts.append("</svg>")
    return "".join(parts)


def _matrix(rows: Sequence[CohortRow], links: dict[tuple[str, str, str], str]) -> str:
    columns = list(dict.fromkeys((r.exercise, r.run_label) for r in rows))
    patients = list(dict.fromkeys(r.patient_id for r in rows))
    cell = {(r.patient_id, r.exercise, r.run_label): r for r in rows}
    head = "".join(f"<th>{html.escape(e)}<br>{html.escape(s)}</th>" for e, s in columns)
    body = []
    for pid in patients:
        first = next(r for r in rows if r.patient_id == pid)
        tds = [f"<td>{html.escape(pid)}</td><td>{first.height_m:.3f}</td>"
               f"<td>{first.mass_kg:.1f}</td><td>{first.bmi_kg_m2:.1f}</td>"
               f"<td>{html.escape(first.sex)}</td>"]
        for e, s in columns:
            r = cell.get((pid, e, s))
            if r is None:
                tds.append("<td></td>")
                continue
            text = r.outcome + ("" if not math.isfinite(r.zmp_margin_m)
                                else f" {1000 * r.zmp_margin_m:.1f}")
            link = links.get((pid, e, s))
            if link:
                text = f'<a href="{html.escape(link)}/">{text}</a>'
            tip = html.escape(r.reason or "every check passed")
            tds.append(f'<td class="c" style="background:{OUTCOME_COLOURS[r.outcome]}" '
                       f'title="{tip}">{text}</td>')
        body.append("<tr>" + "".join(tds) + "</tr>")
    return ("<table><tr><th>patient</th><th>height [m]</th><th>mass [kg]</th>"
            f"<th>BMI [kg/m²]</th><th>sex</th>{head}</tr>" + "".join(body) + "</table>")


def cohort_page(rows: Sequence[CohortRow], summary: CohortSummary,
                links: dict[tuple[str, str, str], str], title: str) -> str:
    """The page (module docstring); ``links``: (patient, exercise, scenario) -> the run's
    folder, relative to the page."""
    exercises = list(dict.fromkeys(r.exercise for r in rows))
    lo, hi = summary.pass_rate_ci95
    legend = " ".join(f'<span style="color:{COLOURS[i % len(COLOURS)]}">● {html.escape(e)}'
                      "</span>" for i, e in enumerate(exercises))
    worst = "".join(f"<li>{html.escape(e)}: {html.escape(pid)}, {1000 * m:.1f} mm</li>"
                    for e, (pid, m) in summary.worst.items())
    counts = ", ".join(f"{n} {k}" for k, n in summary.outcomes.items() if n)
    rate = ("n/a" if math.isnan(summary.pass_rate)
            else f"{100 * summary.pass_rate:.1f} % (95 % CI {100 * lo:.1f}-{100 * hi:.1f} %)")
    return (f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>"
            f"<h1>{html.escape(title)}</h1><p>{summary.rows} runs: {counts}. Kept: {rate}. "
            "Margin: the smallest distance of the ZMP (frontal: COG, capture point and "
            "centre of pressure) to the support's edge over the run, in mm.</p>"
            f"{_matrix(rows, links)}<h2>Margin against height and BMI</h2><p>{legend}</p>"
            f"{_scatter(rows, 'height_m', 'height [m]', exercises)}"
            f"{_scatter(rows, 'bmi_kg_m2', 'BMI [kg/m²]', exercises)}"
            f"<h2>Worst patient per exercise</h2><ul>{worst}</ul></body></html>\n")
