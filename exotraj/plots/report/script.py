"""The page's stylesheet and script, as text inlined into every report.html.

Plain SVG written by Python plus this small vanilla script, rather than an inlined plotting
library: the script only moves what Python already drew (polyline points, a few attributes,
text), so it is about 4 kB against 1-3 MB for a minified plotting library, has no version to
keep up with, uses only DOM calls that every browser of the last ten years has, and the page
still reads (static summary, curves) with scripts off and when printed.
"""

__all__ = ["SCRIPT", "STYLE"]

STYLE = """
:root { --ink: #1a1a1a; --muted: #555; --pass: #009E73; --fail: #D55E00; }
body { font: 14px/1.4 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: var(--ink);
  margin: 0 auto; max-width: 1100px; padding: 12px 20px; }
h1 { font-size: 22px; margin: 4px 0; } h2 { font-size: 18px; margin: 18px 0 6px; }
h3 { font-size: 15px; margin: 10px 0 4px; }
table { border-collapse: collapse; margin: 6px 0; }
td, th { border-bottom: 1px solid #ddd; padding: 2px 8px; text-align: left; }
th { white-space: nowrap; } table.gate td { white-space: pre-line; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
.pass { color: var(--pass); font-weight: 600; } .fail { color: var(--fail); font-weight: 600; }
.verdict { font-size: 15px; margin: 4px 0; }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: 0 12px; margin: 6px 0; }
dl.facts dt { color: var(--muted); } dl.facts dd { margin: 0; word-break: break-all; }
.live { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }
.live > div { max-width: 560px; }
.stage { height: 340px; width: auto; max-width: 100%; border: 1px solid #ccc;
  background: #fcfcfc; }
.controls { display: flex; gap: 8px; align-items: center; margin: 6px 0; }
.controls input[type=range] { width: 220px; }
.phase-now { font-weight: 600; min-height: 1.4em; }
ol.phases li.now { font-weight: 700; background: #F0E44255; }
.postures { display: flex; flex-wrap: wrap; gap: 6px; }
figure.posture { margin: 0; text-align: center; font-size: 11px; max-width: 120px; }
figure.posture svg { height: 120px; width: auto; border: 1px solid #ddd; }
.chart { width: 640px; max-width: 100%; display: block; }
.floor { stroke: #333; stroke-width: 1.5; } .plate { fill: #999; } .seat { fill: #CC79A766; }
.support { fill: #009E7340; stroke: #009E73; }
.com { fill: #E69F00; stroke: #000; stroke-width: .5; } .zmp { fill: #0072B2; stroke: #fff; }
.limb, polyline.foot, .stage polyline, .posture polyline { fill: none; stroke: #333;
  stroke-width: 5; stroke-linejoin: round; stroke-linecap: round; }
.posture polyline { stroke-width: 7; }
.head { fill: #fff; stroke: #333; stroke-width: 3; }
.side { font-size: 11px; fill: var(--muted); } .phase-label { font-size: 13px; font-weight: 600; }
.chart-title { font-size: 12px; font-weight: 600; } .tick, .legend { font-size: 10px; }
.grid { stroke: #eee; } .curve { fill: none; stroke-width: 1.6; }
.band { fill: #009E7330; } .limit { stroke: #D55E00; stroke-dasharray: 3 3; }
.phase-edge { stroke: #888; stroke-dasharray: 1 3; } .cursor { stroke: #000; stroke-width: 1; }
.note { color: var(--muted); font-size: 12px; }
@media print {
  @page { size: A4 portrait; margin: 10mm; }
  body { font-size: 10px; max-width: none; padding: 0; }
  .live, .controls, .no-print { display: none !important; }
  .chart { width: 48%; display: inline-block; } .cursor { display: none; }
  figure.posture svg { height: 90px; }
  section.view { break-before: page; } section.view:first-of-type { break-before: auto; }
  h2 { margin-top: 4px; }
}
"""

SCRIPT = """
(function () {
  "use strict";
  function signed(v, digits) { return (v < 0 ? "\\u2212" : "+") + Math.abs(v).toFixed(digits); }
  function setup(sec) {
    var d = JSON.parse(sec.querySelector("script.view-data").textContent);
    var limbs = sec.querySelectorAll(".stage .limb"), feet = sec.querySelectorAll(".stage .foot");
    var head = sec.querySelector(".stage .head"), com = sec.querySelector(".stage .com");
    var zmp = sec.querySelector(".stage .zmp"), sup = sec.querySelector(".stage .support");
    var label = sec.querySelector(".stage .phase-label"), now = sec.querySelector(".phase-now");
    var slider = sec.querySelector(".slider"), button = sec.querySelector(".play");
    var clock = sec.querySelector(".clock"), items = sec.querySelectorAll("ol.phases li");
    var charts = sec.querySelectorAll("svg.chart"), cells = sec.querySelectorAll("[data-cell]");
    var n = d.t.length, k = 0, playing = false, last = null, time = d.t[0];
    function pts(flat) {
      var s = [];
      for (var i = 0; i < flat.length; i += 2) { s.push(flat[i] + "," + flat[i + 1]); }
      return s.join(" ");
    }
    function phaseAt(t) {
      for (var i = 0; i < d.phases.length; i++) {
        if (t < d.phases[i][1] || i === d.phases.length - 1) { return i; }
      }
      return -1;
    }
    function show(j) {
      k = j; var t = d.t[k], i;
      for (i = 0; i < limbs.length; i++) { limbs[i].setAttribute("points", pts(d.fig[i][k])); }
      for (i = 0; i < feet.length; i++) { feet[i].setAttribute("points", pts(d.feet[i][k])); }
      head.setAttribute("cx", d.head[k][0]); head.setAttribute("cy", d.head[k][1]);
      com.setAttribute("transform", "translate(" + d.com[k] + ",0)");
      zmp.setAttribute("cx", d.zmp[k]);
      sup.setAttribute("x", d.sup[k][0]); sup.setAttribute("width", d.sup[k][1]);
      for (i = 0; i < charts.length; i++) {
        var c = charts[i], t0 = +c.dataset.t0, t1 = +c.dataset.t1;
        var x = +c.dataset.left + (t - t0) / ((t1 - t0) || 1) * +c.dataset.width;
        var line = c.querySelector(".cursor");
        line.setAttribute("x1", x.toFixed(1)); line.setAttribute("x2", x.toFixed(1));
      }
      var p = phaseAt(t), text = p < 0 ? "" : d.phases[p][2];
      label.textContent = text; now.textContent = text ? "phase: " + text : "";
      for (i = 0; i < items.length; i++) { items[i].classList.toggle("now", i === p); }
      for (i = 0; i < cells.length; i++) {
        var cell = cells[i], q = cell.dataset.cell.split(":"), v = d[q[0]][k][+q[1]];
        cell.textContent = signed(v, q[0] === "perkg" ? 2 : 1);
      }
      clock.textContent = t.toFixed(2) + " s / " + d.t[n - 1].toFixed(2) + " s";
      slider.value = String(k);
    }
    function frame(stamp) {
      if (!playing) { return; }
      if (last !== null) { time += (stamp - last) / 1000; }
      last = stamp;
      var j = k;
      while (j < n - 1 && d.t[j + 1] <= time) { j++; }
      show(j);
      if (j >= n - 1) { playing = false; button.textContent = "Play"; return; }
      window.requestAnimationFrame(frame);
    }
    slider.addEventListener("input", function () { show(+slider.value); time = d.t[k]; });
    button.addEventListener("click", function () {
      playing = !playing; button.textContent = playing ? "Pause" : "Play"; last = null;
      if (playing) {
        if (k >= n - 1) { show(0); }
        time = d.t[k]; window.requestAnimationFrame(frame);
      }
    });
    show(0);
  }
  var views = document.querySelectorAll("section[data-view]");
  for (var v = 0; v < views.length; v++) { setup(views[v]); }
})();
"""
