"""The replay page's markup, style and script (:mod:`koala.view` fills in the run).

Everything is inline: the page loads nothing, so it works from ``file://`` and with no network. The script
builds its SVG through ``innerHTML`` of inline ``<svg>`` elements (no namespace URL is named) and reads the
run from the JSON in ``<script id="run-data">``.
"""

from __future__ import annotations

STYLE = """
body { font: 14px/1.4 sans-serif; margin: 16px; color: #222; background: #fff; }
h1 { font-size: 18px; margin: 0 0 8px; }
#controls { display: flex; gap: 12px; align-items: center; margin-bottom: 8px; }
#slider { flex: 1; }
#layout { display: flex; gap: 16px; align-items: flex-start; flex-wrap: wrap; }
#arena { width: 560px; height: 420px; border: 1px solid #bbb; background: #fafaf6; }
table { border-collapse: collapse; }
td, th { padding: 1px 6px; text-align: right; border-bottom: 1px solid #eee; }
.bar { display: inline-block; height: 8px; background: #c33; vertical-align: middle; }
#belief, #decision { width: 360px; border: 1px solid #ddd; background: #fff; display: block; }
h2 { font-size: 15px; margin: 8px 0 4px; }
#belief { height: 150px; }
#decision { height: 120px; }
.note { color: #666; font-size: 12px; }
"""

SCRIPT = r"""
(function () {
  "use strict";
  var run = JSON.parse(document.getElementById("run-data").textContent);
  var n = run.steps, RAY = 0.25, current = -1, timer = null;
  var slider = document.getElementById("slider"), stepOut = document.getElementById("step");
  var playButton = document.getElementById("play");
  var columnCells = Array.prototype.slice.call(document.querySelectorAll("[data-column]"));  // in run.columns' order
  function esc(v) {  // a value from the file, as text inside markup built as a string
    return String(v).replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;").replace(/"/g, "&quot;");
  }
  function fmt(v) { return typeof v === "number" && !Number.isInteger(v) ? v.toFixed(3) : String(v); }
  function pt(x, y) { return x.toFixed(4) + "," + (-y).toFixed(4); }
  function clamp(k) { return Math.max(0, Math.min(n - 1, k)); }
  function hashStep() {
    var m = /(?:^#|&)step=(\d+)/.exec(location.hash);
    return m ? clamp(parseInt(m[1], 10)) : 0;
  }

  function drawArena() {
    var b = run.bounds, parts = [];
    document.getElementById("arena").setAttribute("viewBox", [b[0], -b[3], b[2] - b[0], b[3] - b[1]].join(" "));
    if (run.arena) {
      run.arena.walls.forEach(function (w) {
        parts.push('<line class="wall" x1="' + w[0] + '" y1="' + (-w[1]) + '" x2="' + w[2] + '" y2="' + (-w[3]) +
                   '" stroke="#333" stroke-width="0.02" stroke-linecap="round"/>');
      });
      run.arena.ball.forEach(function (s) {
        parts.push('<circle class="ball" cx="' + s[0] + '" cy="' + (-s[1]) + '" r="' + s[2] / 2 + '" fill="#e66a1a"/>');
      });
      run.arena.lamps.forEach(function (s) {
        parts.push('<circle class="lamp" cx="' + s[0] + '" cy="' + (-s[1]) + '" r="0.05" fill="#f5d21a" stroke="#a80"' +
                   ' stroke-width="0.01"/>');
      });
    }
    if (run.pose) {
      run.pieces.forEach(function (piece) {
        var points = [];
        for (var k = piece[0]; k < piece[1]; k++) { points.push(pt(run.pose[k][0], run.pose[k][1])); }
        parts.push('<polyline class="trajectory" points="' + points.join(" ") +
                   '" fill="none" stroke="#7aa6d8" stroke-width="0.01"/>');
      });
      parts.push('<polyline id="travelled" points="" fill="none" stroke="#1f5fa8" stroke-width="0.015"/>');
    }
    var body = run.robot.body.map(function (p) { return pt(p[0], p[1]); }).join(" "), rays = [];
    run.robot.sensors.forEach(function (s, i) {
      var x2 = s[0] + RAY * Math.cos(s[2]), y2 = s[1] + RAY * Math.sin(s[2]);
      rays.push('<line data-ray="' + i + '" x1="' + s[0] + '" y1="' + (-s[1]) + '" x2="' + x2.toFixed(4) + '" y2="' +
                (-y2).toFixed(4) + '" stroke="#d22" stroke-width="0.012"/>');
    });
    parts.push('<g id="robot">' + rays.join("") + '<polygon points="' + body +
               '" fill="#4a8d3c" fill-opacity="0.85" stroke="#234" stroke-width="0.008"/>' +
               '<line x1="0" y1="0" x2="0.14" y2="0" stroke="#fff" stroke-width="0.02"/></g>');
    document.getElementById("arena").innerHTML = parts.join("");
  }

  function drawBelief(k) {
    var belief = run.belief, box = document.getElementById("belief");
    if (!belief) { return; }
    var p = belief.p[k], cols = belief.values[0], rows = belief.values.length > 1 ? belief.values[1] : [""];
    var w = 24, h = 28, left = 60, top = 8, parts = [], top_p = p ? Math.max.apply(null, p) : 0;
    box.setAttribute("viewBox", "0 0 " + (left + cols.length * w + 8) + " " + (top + rows.length * h + 30));
    cols.forEach(function (c, i) {
      rows.forEach(function (r, j) {
        var q = p ? p[i * rows.length + j] : 0, shade = top_p > 0 ? q / top_p : 0;
        var name = esc(belief.variables[0] + "=" + c + (belief.values.length > 1 ? "," + belief.variables[1] + "=" + r : ""));
        parts.push('<rect data-cell="' + name + '" data-p="' + q + '" x="' + (left + i * w) + '" y="' + (top + j * h) +
                   '" width="' + (w - 1) + '" height="' + (h - 1) + '" fill="rgb(' + Math.round(255 - 225 * shade) + ',' +
                   Math.round(255 - 165 * shade) + ',' + Math.round(255 - 55 * shade) + ')"><title>P(' + name + ') = ' +
                   q.toFixed(4) + '</title></rect>');
      });
      parts.push('<text x="' + (left + i * w + w / 2) + '" y="' + (top + rows.length * h + 14) +
                 '" font-size="11" text-anchor="middle">' + esc(c) + '</text>');
    });
    rows.forEach(function (r, j) {
      parts.push('<text x="' + (left - 6) + '" y="' + (top + j * h + h / 2 + 4) + '" font-size="11" text-anchor="end">' +
                 (belief.values.length > 1 ? esc(belief.variables[1] + "=" + r) : "") + '</text>');
    });
    parts.push('<text x="' + left + '" y="' + (top + rows.length * h + 28) + '" font-size="11">' + esc(belief.variables[0]) +
               '</text>');
    box.innerHTML = parts.join("");
  }

  function drawDecision(k) {
    var d = run.decision, box = document.getElementById("decision");
    if (!d) { return; }
    var p = d.p[k], parts = [], w = 360 / d.values.length;
    box.setAttribute("viewBox", "0 0 360 120");
    d.values.forEach(function (v, i) {
      var q = p ? p[i] : 0, height = 80 * q, chosen = d.chosen[k] === v;
      parts.push('<rect data-action="' + esc(v) + '" data-p="' + q + '" x="' + (i * w + 10) + '" y="' + (90 - height) +
                 '" width="' + (w - 20) + '" height="' + height + '" fill="' + (chosen ? "#c0392b" : "#9bb0c8") + '"/>');
      parts.push('<text x="' + (i * w + w / 2) + '" y="106" font-size="11" text-anchor="middle">' + esc(d.variable + '=' + v) +
                 ': ' + q.toFixed(3) + (chosen ? ' (taken)' : '') + '</text>');
    });
    box.innerHTML = parts.join("");
  }

  function show(k) {
    k = clamp(k);
    current = k;
    slider.value = String(k);
    stepOut.textContent = String(k);
    stepOut.setAttribute("data-step", String(k));
    document.getElementById("time").textContent = fmt(run.t[k]);
    run.px[k].forEach(function (v, i) {
      document.querySelector('[data-sensor="' + i + '"]').textContent = String(v);
      document.querySelector('[data-sensor-bar="' + i + '"]').style.width = (v / 1023 * 80).toFixed(1) + "px";
      var ray = document.querySelector('[data-ray="' + i + '"]');
      ray.setAttribute("stroke-opacity", (0.12 + 0.88 * v / 1023).toFixed(3));
    });
    if (run.amb) {
      run.amb[k].forEach(function (v, i) { document.querySelector('[data-light="' + i + '"]').textContent = String(v); });
    }
    columnCells.forEach(function (cell, i) { cell.textContent = fmt(run.table[run.columns[i]][k]); });
    if (run.pose) {
      var pose = run.pose[k], piece = run.pieces.filter(function (p) { return p[0] <= k && k < p[1]; })[0], pts = [];
      for (var j = piece[0]; j <= k; j++) { pts.push(pt(run.pose[j][0], run.pose[j][1])); }
      document.getElementById("travelled").setAttribute("points", pts.join(" "));
      document.getElementById("robot").setAttribute("transform", "translate(" + pt(pose[0], pose[1]) + ") rotate(" +
                                                  (-pose[2] * 180 / Math.PI).toFixed(3) + ")");
    }
    drawBelief(k);
    drawDecision(k);
  }

  function go(k) {
    show(k);
    try { history.replaceState(null, "", "#step=" + current); } catch (e) { /* a page opened where that is refused */ }
  }

  function toggle() {
    if (timer !== null) { clearInterval(timer); timer = null; playButton.textContent = "Play"; return; }
    if (current >= n - 1) { go(0); }
    playButton.textContent = "Pause";
    timer = setInterval(function () {
      if (current >= n - 1) { toggle(); return; }
      go(current + 1);
    }, 100);
  }

  slider.max = String(n - 1);
  slider.addEventListener("input", function () { go(parseInt(slider.value, 10)); });
  playButton.addEventListener("click", toggle);
  window.addEventListener("hashchange", function () { show(hashStep()); });
  drawArena();
  show(hashStep());
  if (/(?:^#|&)play(?:&|$)/.test(location.hash)) { toggle(); }
})();
"""

TEMPLATE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>{style}</style>
</head>
<body>
<h1>{title}</h1>
<div id="controls">
<button id="play" type="button">Play</button>
<input id="slider" type="range" min="0" max="0" value="0" aria-label="step">
<span>step <output id="step" data-step="0">0</output> of {last}, t = <span id="time"></span> s</span>
</div>
<div id="layout">
<div>
<svg id="arena" role="img" aria-label="arena, trajectory and robot"></svg>
<p class="note">{note}</p>
{belief}
{decision}
</div>
<div>
<table id="sensors">
<tr><th>sensor</th><th>facing</th><th>proximity</th><th></th>{light_head}</tr>
{sensor_rows}
</table>
</div>
<div>
<table id="columns">
{column_rows}
</table>
</div>
</div>
<script type="application/json" id="run-data">{data}</script>
<script>{script}</script>
</body>
</html>
"""
