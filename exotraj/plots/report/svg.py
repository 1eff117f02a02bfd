"""The page's pictures as inline SVG text: the stage (figure, footplates, support, COG and
ZMP), the small key postures, and the time charts with their moving cursor.

Colours are Okabe and Ito's palette (distinguishable with every common colour-vision
deficiency); each curve also differs by dash or label, never by colour alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from html import escape

import numpy as np

from exotraj.plots.report.kinematics import HEAD_RADIUS_M
from exotraj.plots.report.view import ReportView

__all__ = ["OKABE_ITO", "Stage", "chart_svg", "posture_svg", "stage_for", "stage_svg"]

#: Okabe-Ito: blue, vermillion, bluish green, reddish purple, orange, sky blue, yellow, black.
OKABE_ITO = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442",
             "#000000")
COG_COLOUR, ZMP_COLOUR, SUPPORT_COLOUR, LIMIT_COLOUR = "#E69F00", "#0072B2", "#009E73", "#D55E00"


#: The stage is at least this wide for its height (the phase label fits above a front view).
MIN_ASPECT = 1.1


@dataclass(frozen=True, slots=True)
class Stage:
    """Metres -> pixels of the stage: px = (h - h_min) * scale, py = (v_max - v) * scale."""

    h_min_m: float
    v_max_m: float
    scale_px_m: float
    width_px: float
    height_px: float

    def x(self, h_m: np.ndarray | float) -> np.ndarray:
        return np.round((np.asarray(h_m) - self.h_min_m) * self.scale_px_m, 1)

    def y(self, v_m: np.ndarray | float) -> np.ndarray:
        return np.round((self.v_max_m - np.asarray(v_m)) * self.scale_px_m, 1)


def stage_for(view: ReportView, height_px: float = 300.0) -> Stage:
    """A stage that holds every frame of the figure, the plates and the seat."""
    allp = np.concatenate([p for p in view.points.values()])
    edges = [allp[:, 0].min(), allp[:, 0].max()] + [e for p in view.plates_m for e in p]
    if view.seat_m is not None:
        edges += [view.seat_m[1] - 0.4, view.seat_m[1]]
    h_min, h_max = min(edges) - 0.15, max(edges) + 0.15
    v_max = float(allp[:, 1].max()) + 2 * HEAD_RADIUS_M + 0.05
    widen = max(0.0, MIN_ASPECT * v_max - (h_max - h_min))  # room for the labels
    h_min, h_max = h_min - widen / 2, h_max + widen / 2
    scale = height_px / (v_max + 0.05)
    return Stage(h_min, v_max, scale, (h_max - h_min) * scale, height_px)


def _points(stage: Stage, view: ReportView, chain: tuple[str, ...], k: int) -> str:
    xs = stage.x(np.array([view.points[p][k, 0] for p in chain]))
    ys = stage.y(np.array([view.points[p][k, 1] for p in chain]))
    return " ".join(f"{x:g},{y:g}" for x, y in zip(xs, ys, strict=True))


def _feet(view: ReportView) -> tuple[tuple[str, ...], ...]:
    if view.plane == "frontal":
        return (("free_sole_in", "free_sole", "free_sole_out"),)
    return (("heel", "ankle", "toe", "heel"),)


def _ground(stage: Stage, view: ReportView) -> list[str]:
    """Floor, footplates, seat (static parts of the stage)."""
    floor = stage.y(0.0)
    out = [f'<line class="floor" x1="0" x2="{stage.width_px:.1f}" y1="{floor}" y2="{floor}"/>']
    for lo, hi in view.plates_m:
        out.append(f'<rect class="plate" x="{stage.x(lo)}" y="{floor}" '
                   f'width="{stage.x(hi) - stage.x(lo):.1f}" '
                   f'height="{0.02 * stage.scale_px_m:.1f}"/>')
    if view.seat_m is not None:
        height, front = view.seat_m
        out.append(f'<rect class="seat" x="{stage.x(front - 0.4)}" y="{stage.y(height)}" '
                   f'width="{0.4 * stage.scale_px_m:.1f}" '
                   f'height="{stage.y(0) - stage.y(height):.1f}"/>')
    return out


def _figure(stage: Stage, view: ReportView, k: int, live: bool) -> list[str]:
    cls = ' class="limb"' if live else ""
    out = [f'<polyline class="foot" points="{_points(stage, view, c, k)}"/>' for c in _feet(view)]
    out += [f'<polyline{cls} points="{_points(stage, view, c, k)}"/>' for c in view.chains]
    hx, hy = stage.x(view.points["head"][k, 0]), stage.y(view.points["head"][k, 1])
    out.append(f'<circle class="head" cx="{hx}" cy="{hy}" '
               f'r="{HEAD_RADIUS_M * stage.scale_px_m:.1f}"/>')
    return out


def _markers(stage: Stage, view: ReportView, k: int) -> list[str]:
    """The shaded support region, the COG's ground projection (triangle), the ZMP (dot)."""
    floor = stage.y(0.0)
    lo, hi = stage.x(view.support_lo_m[k]), stage.x(view.support_hi_m[k])
    tri = f"-7,{floor + 14} 7,{floor + 14} 0,{floor + 2}"
    return [f'<rect class="support" x="{lo}" y="{floor - 6}" width="{hi - lo:.1f}" '
            f'height="8"/>',
            f'<polygon class="com" points="{tri}" '
            f'transform="translate({stage.x(view.com_m[k])},0)"><title>COG ground projection'
            '</title></polygon>',
            f'<circle class="zmp" cx="{stage.x(view.zmp_m[k])}" cy="{floor - 2}" r="5">'
            '<title>ZMP</title></circle>']


def _layered(stage: Stage, view: ReportView, k: int, live: bool) -> list[str]:
    """Support region under the figure, the COG and ZMP markers over it."""
    support, *markers = _markers(stage, view, k)
    return [support, *_figure(stage, view, k, live), *markers]


def stage_svg(view: ReportView, stage: Stage) -> str:
    """The animated stage at the first sample (the script moves it)."""
    side = ("side view, facing right" if view.plane != "frontal"
            else "front view: the patient's right on the left")
    parts = [f'<svg class="stage" viewBox="0 0 {stage.width_px:.1f} {stage.height_px + 20:.1f}" '
             f'role="img" aria-label="{escape(view.title)}: {side}">', *_ground(stage, view),
             *_layered(stage, view, 0, live=True),
             f'<text class="side" x="4" y="14">{side}</text>',
             f'<text class="phase-label" x="4" y="30">{escape(_phase_at(view, 0))}</text>',
             "</svg>"]
    return "\n".join(parts)


def _phase_at(view: ReportView, k: int) -> str:
    t = view.time_s[k]
    for start, end, label in view.phases:
        if start <= t < end:
            return label
    return view.phases[-1][2] if view.phases else ""


def posture_svg(view: ReportView, stage: Stage, k: int, caption: str) -> str:
    """A small static figure at sample ``k`` with its caption."""
    body = "\n".join([*_ground(stage, view), *_layered(stage, view, k, live=False)])
    return (f'<figure class="posture"><svg viewBox="0 0 {stage.width_px:.1f} '
            f'{stage.height_px + 20:.1f}" role="img">{body}</svg>'
            f"<figcaption>{escape(caption)}</figcaption></figure>")


@dataclass(frozen=True, slots=True)
class Series:
    """One curve of a chart: label, values (n,), colour, dashed?"""

    label: str
    values: np.ndarray
    colour: str
    dashed: bool = False


CHART_W, PLOT_H, LEFT, RIGHT, BOTTOM, LEGEND_ROW = 640.0, 150.0, 52.0, 10.0, 26.0, 13.0


def _legend(series: list[Series]) -> list[tuple[float, float, Series]]:
    """(x, y) of each legend entry, wrapped into rows under the title [px]."""
    out, x, y = [], LEFT, 24.0
    for s in series:
        width = 26 + 5.6 * len(s.label)
        if x > LEFT and x + width > CHART_W:
            x, y = LEFT, y + LEGEND_ROW
        out.append((x, y, s))
        x += width
    return out


def _ticks(lo: float, hi: float) -> np.ndarray:
    span = hi - lo
    if not span > 1e-9 * max(1.0, abs(lo), abs(hi)):  # a constant (a hold): one tick
        return np.array([lo]) + 0.0
    step = 10 ** np.floor(np.log10(span / 4))
    for factor in (1, 2, 5, 10):
        if span / (step * factor) <= 6:
            step *= factor
            break
    return np.arange(np.ceil(lo / step) * step, hi + 1e-9, step) + 0.0  # no "-0"


def _tick_text(value: float) -> str:
    return f"{round(value, 9) + 0.0:g}"


def chart_svg(title: str, unit: str, time_s: np.ndarray, series: list[Series],
              phases: tuple[tuple[float, float, str], ...],
              band: tuple[np.ndarray, np.ndarray] | None = None,
              limits: tuple[float, ...] = ()) -> str:
    """A time chart with a legend, phase boundaries, an optional shaded band (lo, hi), dashed
    limit lines, and a cursor line the script moves (``data-left``/``data-width`` [px])."""
    finite = [s.values[np.isfinite(s.values)] for s in series]
    values = np.concatenate(finite + [np.asarray(limits, float)]
                            + ([band[0], band[1]] if band else []))
    lo, hi = float(values.min()), float(values.max())
    # a constant series (a hold at rest) gets a unit band around it, not a round-off's width
    pad = 0.05 * (hi - lo) if hi - lo > 1e-9 * max(1.0, abs(hi)) else 1.0
    lo, hi = lo - pad, hi + pad
    t0, t1 = float(time_s[0]), float(time_s[-1]) or 1.0
    legend = _legend(series)
    top = legend[-1][1] + 8 if legend else 20.0
    chart_h = top + PLOT_H + BOTTOM
    w, h = CHART_W - LEFT - RIGHT, PLOT_H

    def px(t: np.ndarray | float) -> np.ndarray:
        return np.round(LEFT + (np.asarray(t) - t0) / (t1 - t0) * w, 1)

    def py(v: np.ndarray | float) -> np.ndarray:
        return np.round(top + (hi - np.asarray(v)) / (hi - lo) * h, 1)

    out = [f'<svg class="chart" viewBox="0 0 {CHART_W:g} {chart_h:g}" role="img" '
           f'aria-label="{escape(title)}" data-left="{LEFT:g}" data-width="{w:g}" '
           f'data-t0="{t0:g}" data-t1="{t1:g}">',
           f'<text class="chart-title" x="{LEFT:g}" y="12">{escape(title)} [{escape(unit)}]'
           "</text>"]
    if band is not None:
        upper = " ".join(f"{x:g},{y:g}" for x, y in zip(px(time_s), py(band[1]), strict=True))
        lower = " ".join(f"{x:g},{y:g}" for x, y in
                          zip(px(time_s[::-1]), py(band[0][::-1]), strict=True))
        out.append(f'<polygon class="band" points="{upper} {lower}"/>')
    for tick in _ticks(lo, hi):
        out.append(f'<line class="grid" x1="{LEFT:g}" x2="{LEFT + w:g}" y1="{py(tick)}" '
                   f'y2="{py(tick)}"/><text class="tick" x="{LEFT - 4:g}" y="{py(tick) + 4}" '
                   f'text-anchor="end">{_tick_text(tick)}</text>')
    for tick in _ticks(t0, t1):
        out.append(f'<text class="tick" x="{px(tick)}" y="{chart_h - 10:g}" '
                   f'text-anchor="middle">{_tick_text(tick)}</text>')
    out.append(f'<text class="tick" x="{LEFT + w:g}" y="{chart_h - 1:g}" '
               'text-anchor="end">time [s]</text>')
    for start, _, _ in phases[1:]:
        out.append(f'<line class="phase-edge" x1="{px(start)}" x2="{px(start)}" '
                   f'y1="{top:g}" y2="{top + h:g}"/>')
    for limit in limits:
        out.append(f'<line class="limit" x1="{LEFT:g}" x2="{LEFT + w:g}" y1="{py(limit)}" '
                   f'y2="{py(limit)}"/>')
    for x_legend, y_legend, s in legend:
        pts = " ".join(f"{x:g},{y:g}" for x, y in zip(px(time_s), py(s.values), strict=True)
                       if np.isfinite(y))
        dash = ' stroke-dasharray="6 3"' if s.dashed else ""
        out.append(f'<polyline class="curve" stroke="{s.colour}"{dash} points="{pts}"/>')
        out.append(f'<line x1="{x_legend:g}" x2="{x_legend + 16:g}" y1="{y_legend - 4:g}" '
                   f'y2="{y_legend - 4:g}" stroke="{s.colour}" stroke-width="2"{dash}/>'
                   f'<text class="legend" x="{x_legend + 19:g}" y="{y_legend:g}">'
                   f"{escape(s.label)}</text>")
    out.append(f'<line class="cursor" x1="{LEFT:g}" x2="{LEFT:g}" y1="{top:g}" '
               f'y2="{top + h:g}"/></svg>')
    return "\n".join(out)
