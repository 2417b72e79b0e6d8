// The page of report.html around its data (pipeline/video_report.h): HTML,
// CSS and the script, all inline (the page works offline, from the folder it
// is in). The 3D view is our own canvas renderer; its camera is the one
// documented in video_report.h. The page honours ?frame=N (start at frame N),
// ?seek=T (the overlay's time set to T s, the slider following it) and
// ?shot=1 (only the 3D view, at the top left: for screenshots), and
// writes a self-check into <pre id="selfcheck"> (script errors, the pixels
// the 3D view drew, the frame shown, the overlay's time).
//
// The script's strings use single quotes: the text is a C++ raw string.
#include "pipeline/video_report.h"

namespace plcr {

const char kReportPageHead[] = R"(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="plcr video, report.html">
<title>)";

const char kReportPageBody[] = R"(</title>
<script>
window.plcrErrors = [];
window.addEventListener('error', function (e) {
  window.plcrErrors.push(String(e.message || e.type) + (e.lineno ? ' (line ' + e.lineno + ')' : ''));
});
window.addEventListener('unhandledrejection', function (e) { window.plcrErrors.push('unhandled rejection: ' + e.reason); });
(function () {
  var original = console.error;
  console.error = function () {
    window.plcrErrors.push('console.error: ' + Array.prototype.join.call(arguments, ' '));
    return original.apply(console, arguments);
  };
})();
</script>
<style>
body { font: 14px/1.4 system-ui, sans-serif; margin: 16px; background: #f4f5f7; color: #1c1e22; }
h1 { font-size: 20px; margin: 0 0 8px; word-break: break-all; }
h2 { font-size: 16px; margin: 20px 0 6px; }
table { border-collapse: collapse; margin: 4px 0 8px; }
td, th { padding: 2px 10px 2px 0; text-align: left; vertical-align: top; }
th { font-weight: 600; color: #555; }
.warn { color: #a15c00; }
.fail { color: #b00020; font-weight: 600; }
#player { display: flex; flex-wrap: wrap; gap: 12px; align-items: flex-start; }
#view-box { position: relative; }
#view3d { width: 640px; height: 480px; display: block; background: #15171c; cursor: grab; touch-action: none; }
#overlay { max-width: 640px; max-height: 480px; background: #000; }
#controls { display: flex; gap: 8px; align-items: center; margin: 8px 0; width: 100%; }
#slider { flex: 1; max-width: 1000px; }
#frame-label { font-variant-numeric: tabular-nums; min-width: 16em; }
.hint { color: #666; font-size: 12px; margin-top: 4px; }
.plots { display: flex; flex-wrap: wrap; gap: 10px; }
.plot { position: relative; background: #fff; border: 1px solid #d8dbe0; }
.plot canvas { display: block; }
.cursor { position: absolute; top: 0; width: 1px; background: #d62728; pointer-events: none; }
body.shot { margin: 0; background: #15171c; overflow: hidden; }
body.shot > *:not(#player):not(script):not(pre) { display: none; }
body.shot #player > *:not(#view-box), body.shot .hint { display: none; }
body.shot #view-box { position: fixed; left: 0; top: 0; }
</style>
</head>
<body>
<h1 id="title">plcr video</h1>
<div id="headline"></div>
<div id="player">
  <div id="view-box">
    <canvas id="view3d" width="640" height="480"></canvas>
    <div class="hint">drag: turn the view; wheel: zoom; double click: the first view.
      <label><input type="checkbox" id="perspective"> perspective</label></div>
  </div>
  <video id="overlay" controls muted playsinline preload="auto" hidden></video>
  <div id="controls">
    <button id="play" type="button">play</button>
    <input id="slider" type="range" min="0" max="0" value="0" step="1">
    <span id="frame-label"></span>
  </div>
</div>
<div id="tracks"></div>
<details><summary>summary.json (without its fingerprint)</summary><pre id="summary-json"></pre></details>
<pre id="selfcheck" hidden></pre>
)";

const char kReportPageTail[] = R"(
<script>
(function () {
  'use strict';
  var data = JSON.parse(document.getElementById('plcr-data').textContent);
  var params = new URLSearchParams(window.location.search);
  var W = 640, H = 480, BACKGROUND = '#15171c';
  var frames = data.frames, times = data.times, nf = frames.length;
  var NJ = data.joint_names.length, parents = data.joint_parents, upi = data.units_per_integer;
  var tracks = data.tracks, summary = data.summary || {};
  var fps = (summary.input && summary.input.fps) || 25;
  var maxPoints = data.max_plot_points || 2000;
  var DEG = Math.PI / 180;
  var cur = -1, playing = false, lastTick = 0, playTime = 0;
  if (params.get('shot') === '1') document.body.classList.add('shot');

  function el(tag, text, cls) {
    var e = document.createElement(tag);
    if (text !== undefined && text !== null) e.textContent = String(text);
    if (cls) e.className = cls;
    return e;
  }
  function fixed(x, d) { return (x === null || x === undefined || !isFinite(x)) ? '-' : Number(x).toFixed(d); }

  // The joints in a y-up display frame (video_report.h).
  function toDisplay(x, y, z) { return data.output_frame === 'camera' ? [x, -y, -z] : [x, y, z]; }
  var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  tracks.forEach(function (t, k) {
    t.colour = data.track_colours[k % data.track_colours.length];
    t.pose = t.joints.map(function (a) {
      if (!a) return null;
      var p = new Float64Array(3 * NJ);
      for (var l = 0; l < NJ; ++l) {
        var d = toDisplay(a[3 * l] * upi, a[3 * l + 1] * upi, a[3 * l + 2] * upi);
        for (var c = 0; c < 3; ++c) {
          p[3 * l + c] = d[c];
          lo[c] = Math.min(lo[c], d[c]);
          hi[c] = Math.max(hi[c], d[c]);
        }
      }
      return p;
    });
  });
  if (!isFinite(lo[0])) { lo = [-1, -1, -1]; hi = [1, 1, 1]; }
  var centre = [0, 1, 2].map(function (c) { return (lo[c] + hi[c]) / 2; });
  var radius = Math.max(1e-6, Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2);
  function poseAt(t, i) { var k = i - t.start; return k >= 0 && k < t.pose.length ? t.pose[k] : null; }
  function valueAt(t, key, i) { var k = i - t.start; return k >= 0 && k < t[key].length ? t[key][k] : null; }

  // ---- the 3D view: orthographic (or perspective) projection, drag to orbit.
  var view = { yaw: 30, pitch: 20, zoom: 1, perspective: false };
  var canvas = document.getElementById('view3d');
  var dpr = window.devicePixelRatio || 1;
  canvas.width = Math.round(W * dpr);
  canvas.height = Math.round(H * dpr);
  var ctx = canvas.getContext('2d');
  function project(x, y, z) {
    var px = x - centre[0], py = y - centre[1], pz = z - centre[2];
    var a = view.yaw * DEG, b = view.pitch * DEG;
    var x1 = Math.cos(a) * px + Math.sin(a) * pz, z1 = -Math.sin(a) * px + Math.cos(a) * pz, y1 = py;
    var y2 = Math.cos(b) * y1 - Math.sin(b) * z1, z2 = Math.sin(b) * y1 + Math.cos(b) * z1;
    var s = view.zoom * 0.45 * Math.min(W, H) / radius, f = 1;
    if (view.perspective) {
      var distance = 3 * radius;
      if (distance - z2 < 0.05 * radius) return null;
      f = distance / (distance - z2);
    }
    return [W / 2 + s * x1 * f, H / 2 - s * y2 * f];
  }
  function line(p, q) {
    if (!p || !q) return;
    ctx.beginPath();
    ctx.moveTo(p[0], p[1]);
    ctx.lineTo(q[0], q[1]);
    ctx.stroke();
  }
  function floorStep() {
    var span = Math.max(hi[0] - lo[0], hi[2] - lo[2], 1e-6), steps = [0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500];
    for (var k = 0; k < steps.length; ++k) if (span / steps[k] <= 12) return steps[k];
    return 1000;
  }
  function drawFloor() {
    // The floor at y = 0 in the world frame, else the lowest joint's height.
    var y = data.output_frame === 'world' ? 0 : lo[1], g = floorStep();
    var x0 = Math.floor(lo[0] / g) * g, x1 = Math.ceil(hi[0] / g) * g;
    var z0 = Math.floor(lo[2] / g) * g, z1 = Math.ceil(hi[2] / g) * g;
    ctx.strokeStyle = '#2c313a';
    ctx.lineWidth = 1;
    for (var x = x0; x <= x1 + 1e-9; x += g) line(project(x, y, z0), project(x, y, z1));
    for (var z = z0; z <= z1 + 1e-9; z += g) line(project(x0, y, z), project(x1, y, z));
    tracks.forEach(function (t) {  // the waist's path on the floor, faint
      ctx.strokeStyle = t.colour;
      ctx.globalAlpha = 0.3;
      ctx.beginPath();
      var down = false;
      t.pose.forEach(function (p) {
        var q = p && project(p[0], y, p[2]);
        if (!q) { down = false; return; }
        if (down) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]);
        down = true;
      });
      ctx.stroke();
      ctx.globalAlpha = 1;
    });
  }
  function drawSkeleton(t, p) {
    var q = [];
    for (var l = 0; l < NJ; ++l) q.push(project(p[3 * l], p[3 * l + 1], p[3 * l + 2]));
    ctx.strokeStyle = t.colour;
    ctx.fillStyle = t.colour;
    ctx.lineWidth = 3;
    ctx.lineCap = 'round';
    for (var j = 0; j < NJ; ++j) if (parents[j] >= 0) line(q[parents[j]], q[j]);
    for (var m = 0; m < NJ; ++m) {
      if (!q[m]) continue;
      ctx.beginPath();
      ctx.arc(q[m][0], q[m][1], 4, 0, 2 * Math.PI);
      ctx.fill();
    }
    var top = q[5] || q[4];
    if (top) {
      ctx.font = '12px sans-serif';
      ctx.fillText('track ' + t.id, top[0] + 10, top[1] - 10);
    }
  }
  function draw3d() {
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = BACKGROUND;
    ctx.fillRect(0, 0, W, H);
    drawFloor();
    tracks.forEach(function (t) { var p = poseAt(t, cur); if (p) drawSkeleton(t, p); });
  }
  var drag = null;
  canvas.addEventListener('pointerdown', function (e) {
    drag = { x: e.clientX, y: e.clientY };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointermove', function (e) {
    if (!drag) return;
    view.yaw += (e.clientX - drag.x) * 0.5;
    view.pitch = Math.max(-89, Math.min(89, view.pitch + (e.clientY - drag.y) * 0.5));
    drag = { x: e.clientX, y: e.clientY };
    draw3d();
  });
  canvas.addEventListener('pointerup', function () { drag = null; scheduleCheck(); });
  canvas.addEventListener('wheel', function (e) {
    e.preventDefault();
    view.zoom = Math.max(0.1, Math.min(20, view.zoom * Math.exp(-e.deltaY * 0.001)));
    draw3d();
  }, { passive: false });
  canvas.addEventListener('dblclick', function () {
    view.yaw = 30; view.pitch = 20; view.zoom = 1;
    draw3d();
  });
  document.getElementById('perspective').addEventListener('change', function (e) {
    view.perspective = e.target.checked;
    draw3d();
  });

  // ---- the plots over time (at most maxPoints points a line: min and max per bucket).
  var plots = [];
  function bucketed(values, start) {
    var n = values.length, buckets = Math.max(1, Math.floor(maxPoints / 2)), per = Math.max(1, Math.ceil(n / buckets));
    var out = [];
    for (var b = 0; b < n; b += per) {
      var lo_i = -1, hi_i = -1;
      for (var k = b; k < Math.min(n, b + per); ++k) {
        var v = values[k];
        if (v === null || !isFinite(v)) continue;
        if (lo_i < 0 || v < values[lo_i]) lo_i = k;
        if (hi_i < 0 || v > values[hi_i]) hi_i = k;
      }
      if (lo_i < 0) { out.push(null); continue; }
      var first = Math.min(lo_i, hi_i), second = Math.max(lo_i, hi_i);
      out.push([start + first, values[first]]);
      if (per > 1 && second !== first) out.push([start + second, values[second]]);
    }
    return out;
  }
  function timePlot(parent, title, series, yLabel, fixedRange) {
    var pw = 420, ph = 170, left = 46, right = 8, top = 20, bottom = 24;
    var box = el('div', null, 'plot'), c = el('canvas');
    c.width = pw * dpr; c.height = ph * dpr;
    c.style.width = pw + 'px'; c.style.height = ph + 'px';
    box.appendChild(c);
    var cursor = el('div', null, 'cursor');
    cursor.style.height = ph + 'px';
    box.appendChild(cursor);
    parent.appendChild(box);
    var g = c.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    var lines = series.map(function (s) { return { colour: s.colour, points: bucketed(s.values, s.start) }; });
    var ymin = Infinity, ymax = -Infinity;
    lines.forEach(function (s) { s.points.forEach(function (p) { if (p) { ymin = Math.min(ymin, p[1]); ymax = Math.max(ymax, p[1]); } }); });
    if (fixedRange) { ymin = Math.min(ymin, fixedRange[0]); ymax = Math.max(ymax, fixedRange[1]); }
    if (!isFinite(ymin)) { ymin = 0; ymax = 1; }
    if (ymax - ymin < 1e-9) { ymin -= 0.5; ymax += 0.5; }
    var t0 = times[0] || 0, t1 = Math.max(times[nf - 1] || 0, t0 + 1e-6);
    function xOf(i) { return left + (times[i] - t0) / (t1 - t0) * (pw - left - right); }
    function yOf(v) { return ph - bottom - (v - ymin) / (ymax - ymin) * (ph - top - bottom); }
    g.fillStyle = '#fff'; g.fillRect(0, 0, pw, ph);
    g.strokeStyle = '#ccc'; g.lineWidth = 1;
    g.strokeRect(left, top, pw - left - right, ph - top - bottom);
    g.fillStyle = '#333'; g.font = '12px sans-serif';
    g.fillText(title, left, 14);
    g.font = '10px sans-serif';
    g.fillText(fixed(ymax, 2), 2, top + 8);
    g.fillText(fixed(ymin, 2), 2, ph - bottom);
    g.fillText(yLabel, 2, ph - 6);
    g.fillText(fixed(t0, 1) + ' s', left, ph - 6);
    g.fillText(fixed(t1, 1) + ' s', pw - right - 40, ph - 6);
    lines.forEach(function (s) {
      g.strokeStyle = s.colour; g.lineWidth = 1.2; g.beginPath();
      var down = false;
      s.points.forEach(function (p) {
        if (!p) { down = false; return; }
        if (down) g.lineTo(xOf(p[0]), yOf(p[1])); else g.moveTo(xOf(p[0]), yOf(p[1]));
        down = true;
      });
      g.stroke();
    });
    c.addEventListener('click', function (e) {
      var r = c.getBoundingClientRect(), t = t0 + (e.clientX - r.left - left) / (pw - left - right) * (t1 - t0);
      setFrame(indexAtTime(t), 'plot');
    });
    plots.push({ cursor: cursor, xOf: xOf, points: lines.reduce(function (n, s) { return n + s.points.length; }, 0) });
  }
  function pathPlot(parent, t) {
    var size = 300, pad = 24;
    var box = el('div', null, 'plot'), c = el('canvas');
    c.width = size * dpr; c.height = size * dpr;
    c.style.width = size + 'px'; c.style.height = size + 'px';
    box.appendChild(c);
    parent.appendChild(box);
    var g = c.getContext('2d');
    var pts = [];
    var per = Math.max(1, Math.ceil(t.pose.length / maxPoints));
    for (var k = 0; k < t.pose.length; k += per) pts.push(t.pose[k] ? [t.pose[k][0], t.pose[k][2]] : null);
    var xs = pts.filter(Boolean);
    var x0 = Math.min.apply(null, xs.map(function (p) { return p[0]; })), x1 = Math.max.apply(null, xs.map(function (p) { return p[0]; }));
    var z0 = Math.min.apply(null, xs.map(function (p) { return p[1]; })), z1 = Math.max.apply(null, xs.map(function (p) { return p[1]; }));
    var span = Math.max(x1 - x0, z1 - z0, 1e-6), s = (size - 2 * pad) / span;
    var cx = (x0 + x1) / 2, cz = (z0 + z1) / 2;
    function uv(p) { return [size / 2 + (p[0] - cx) * s, size / 2 + (p[1] - cz) * s]; }
    function redraw() {
      g.setTransform(dpr, 0, 0, dpr, 0, 0);
      g.fillStyle = '#fff'; g.fillRect(0, 0, size, size);
      g.fillStyle = '#333'; g.font = '12px sans-serif';
      g.fillText('waist on the floor (x, z), ' + data.unit, 4, 14);
      g.font = '10px sans-serif';
      g.fillText('x right, z down the page: towards the camera', 4, 28);
      g.font = '10px sans-serif';
      g.fillText('width ' + fixed(x1 - x0, 2) + ', depth ' + fixed(z1 - z0, 2) + ' ' + data.unit, 4, size - 6);
      g.strokeStyle = t.colour; g.lineWidth = 1.5; g.beginPath();
      var down = false;
      pts.forEach(function (p) {
        if (!p) { down = false; return; }
        var q = uv(p);
        if (down) g.lineTo(q[0], q[1]); else g.moveTo(q[0], q[1]);
        down = true;
      });
      g.stroke();
      var now = poseAt(t, cur);
      if (now) {
        var q = uv([now[0], now[2]]);
        g.fillStyle = '#d62728'; g.beginPath(); g.arc(q[0], q[1], 4, 0, 2 * Math.PI); g.fill();
      }
    }
    if (xs.length) plots.push({ redraw: redraw, points: pts.length });
  }
  function sideColour(name) { return name.indexOf('r_') === 0 ? '#e0533c' : name.indexOf('l_') === 0 ? '#3c8de0' : '#888'; }
  function trackSection(t) {
    var s = el('section'), st = (summary.tracks || {})[String(t.id)] || {};
    var h = el('h2', 'track ' + t.id);
    h.style.color = t.colour;
    s.appendChild(h);
    s.appendChild(el('div', (st.frames || 0) + ' frames (' + (st.first_frame || 0) + ' to ' + (st.last_frame || 0) + '), ' +
      (st.failed_frames || 0) + ' failed, mean reprojection error ' + fixed(st.mean_reprojection_error_px, 2) + ' px'));
    var box = el('div', null, 'plots');
    s.appendChild(box);
    timePlot(box, 'reprojection error', [{ values: t.reprojection_error_px, start: t.start, colour: t.colour }], 'px');
    timePlot(box, 'confidence (mean of the 18 joints)', [{ values: t.confidence, start: t.start, colour: t.colour }], '', [0, 1]);
    var heights = [];
    for (var l = 0; l < NJ; ++l) {
      (function (joint) {
        heights.push({ start: t.start, colour: sideColour(data.joint_names[joint]),
          values: t.pose.map(function (p) { return p ? p[3 * joint + 1] : null; }) });
      })(l);
    }
    var upName = data.output_frame === 'world' ? 'height above the floor' : data.output_frame === 'camera' ? 'up (-y of the camera)' : 'up (y)';
    timePlot(box, 'joints: ' + upName + ' (right red, left blue, centre grey)', heights, data.unit);
    pathPlot(box, t);
    document.getElementById('tracks').appendChild(s);
  }

  // ---- the headline.
  function headline() {
    var clip = data.clip || {}, input = summary.input || {}, timing = summary.timing || {}, coords = summary.coordinates;
    document.getElementById('title').textContent = 'plcr video: ' + (clip.keypoints || '');
    var rows = [
      ['status', summary.status + (summary.error ? ': ' + summary.error : '')],
      ['keypoints', clip.keypoints + ' (' + (summary.options ? summary.options.format + ', ' + summary.options.layout : '') + ')'],
      ['video', clip.video ? clip.video : 'none (a blank canvas)'],
      ['frames', (timing.frames || nf) + ' (' + (input.width || 0) + 'x' + (input.height || 0) + ' at ' + fixed(fps, 2) + ' fps; ' +
        (input.keypoint_frames || 0) + ' keypoint frames, ' + (input.detections || 0) + ' detections)'],
      ['tracks', tracks.length + ' drawn, ' + Object.keys(summary.tracks || {}).length + ' in summary.json'],
      ['model', (summary.model ? summary.model.id + ' (' + summary.model.path + ')' : '-') +
        (summary.options ? ', method ' + summary.options.method : '')],
      ['coordinates', data.output_frame + ', ' + data.unit + (coords ? ', focal length ' + fixed(coords.focal_px, 1) + ' px (' +
        coords.focal_from + ')' + (coords.camera_height_m !== undefined ? ', camera ' + fixed(coords.camera_height_m, 2) + ' m above the floor' : '') : '')],
      ['time', fixed(timing.total_seconds, 1) + ' s (' + fixed(timing.frames_per_second, 1) + ' frames/s, ' + (timing.threads || 0) + ' threads)']
    ];
    var table = el('table');
    rows.forEach(function (r) {
      var tr = el('tr');
      tr.appendChild(el('th', r[0]));
      var td = el('td', r[1], r[0] === 'status' && summary.status !== 'complete' ? 'fail' : '');
      tr.appendChild(td);
      table.appendChild(tr);
    });
    var box = document.getElementById('headline');
    box.appendChild(table);
    (summary.warnings || []).forEach(function (w) { box.appendChild(el('div', 'warning: ' + w, 'warn')); });
    (summary.notes || []).forEach(function (n) { box.appendChild(el('div', 'note: ' + n)); });
    var per = el('table'), head = el('tr');
    ['track', 'frames', 'failed', 'first', 'last', 'mean reprojection error (px)'].forEach(function (n) { head.appendChild(el('th', n)); });
    per.appendChild(head);
    Object.keys(summary.tracks || {}).forEach(function (id) {
      var st = summary.tracks[id], tr = el('tr');
      [id, st.frames, st.failed_frames, st.first_frame, st.last_frame, fixed(st.mean_reprojection_error_px, 2)].forEach(function (v) { tr.appendChild(el('td', v)); });
      per.appendChild(tr);
    });
    var ids = Object.keys(summary.tracks || {});
    if (ids.length > 8) {  // many tracks: their table folded, the 3D view stays in sight
      var fold = el('details');
      fold.appendChild(el('summary', 'the ' + ids.length + ' tracks'));
      fold.appendChild(per);
      box.appendChild(fold);
    } else {
      box.appendChild(per);
    }
    document.getElementById('summary-json').textContent = JSON.stringify(summary, null, 2);
  }

  // ---- frames, the slider, the overlay video and play / pause.
  var slider = document.getElementById('slider'), label = document.getElementById('frame-label');
  var playButton = document.getElementById('play'), video = document.getElementById('overlay');
  var hasVideo = !!data.overlay;
  var videoFrameIndex = null;
  slider.max = String(Math.max(0, nf - 1));
  function overlayTime(i) { return times[i] - times[0]; }
  function indexAtTime(t) {  // the last frame at or before t (a quarter frame's slack)
    var a = 0, b = nf - 1;
    if (nf === 0) return 0;
    if (t < times[0]) return 0;
    while (a < b) {
      var m = Math.ceil((a + b) / 2);
      if (times[m] <= t + 0.25 / fps) a = m; else b = m - 1;
    }
    return a;
  }
  function setFrame(i, from) {
    i = Math.max(0, Math.min(nf - 1, Math.round(i)));
    if (nf === 0 || i === cur) return;
    cur = i;
    slider.value = String(i);
    label.textContent = 'frame ' + frames[i] + ' (' + (i + 1) + ' of ' + nf + '), ' + fixed(times[i], 3) + ' s';
    draw3d();
    plots.forEach(function (p) {
      if (p.cursor) p.cursor.style.left = p.xOf(i) + 'px';
      if (p.redraw) p.redraw();
    });
    if (hasVideo && from !== 'video') {
      var target = overlayTime(i) + 0.25 / fps;
      if (Math.abs(video.currentTime - target) > 0.4 / fps) video.currentTime = target;
    }
    scheduleCheck();
  }
  slider.addEventListener('input', function () { setFrame(Number(slider.value), 'slider'); });
  function followVideo() {
    videoFrameIndex = indexAtTime(video.currentTime + times[0]);
    setFrame(videoFrameIndex, 'video');
    scheduleCheck();
  }
  function tick(now) {
    if (!playing) return;
    if (hasVideo) {
      followVideo();
    } else {
      playTime += (now - lastTick) / 1000;
      var i = indexAtTime(times[0] + playTime);
      setFrame(i, 'play');
      if (i >= nf - 1) stop();
    }
    lastTick = now;
    if (playing) window.requestAnimationFrame(tick);
  }
  function start() {
    if (nf === 0) return;
    playing = true;
    playButton.textContent = 'pause';
    lastTick = performance.now();
    if (!hasVideo && cur >= nf - 1) setFrame(0, 'play');
    playTime = times[Math.max(cur, 0)] - times[0];
    window.requestAnimationFrame(tick);
  }
  function stop() { playing = false; playButton.textContent = 'play'; }
  playButton.addEventListener('click', function () {
    if (hasVideo) { if (video.paused) video.play(); else video.pause(); return; }
    if (playing) stop(); else start();
  });
  if (hasVideo) {
    video.hidden = false;
    video.addEventListener('play', start);
    video.addEventListener('pause', function () { stop(); followVideo(); });
    video.addEventListener('seeked', followVideo);
    video.addEventListener('error', function () {
      hasVideo = false;
      video.hidden = true;
      document.getElementById('controls').appendChild(el('span', data.overlay + ' cannot be played here: the slider alone', 'warn'));
    });
    video.src = data.overlay;
    // ?seek=T: the overlay's time set as a reader's scrubbing would (the slider follows).
    if (params.get('seek') !== null) video.currentTime = Number(params.get('seek'));
  }
  document.addEventListener('keydown', function (e) {
    if (e.target && e.target.tagName === 'INPUT') return;  // the slider steps by itself
    if (e.key === 'ArrowRight') setFrame(cur + 1, 'key');
    else if (e.key === 'ArrowLeft') setFrame(cur - 1, 'key');
  });

  // ---- the self-check (for tests; also a reader's hint that something broke).
  var checkTimer = null;
  function scheduleCheck() {
    if (checkTimer !== null) return;
    checkTimer = window.setTimeout(function () { checkTimer = null; selfCheck(); }, 50);
  }
  function selfCheck() {
    var pixels = 0, image = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
    for (var k = 0; k < image.length; k += 4)
      if (Math.abs(image[k] - 0x15) + Math.abs(image[k + 1] - 0x17) + Math.abs(image[k + 2] - 0x1c) > 30) ++pixels;
    var check = {
      errors: window.plcrErrors.slice(),
      frame: nf ? frames[cur] : null,
      index: cur,
      frames: nf,
      tracks: tracks.length,
      drawn_pixels: pixels,
      plots: plots.length,
      plot_points: plots.map(function (p) { return p.points; }),
      overlay: hasVideo ? { time: video.currentTime, ready_state: video.readyState, index: videoFrameIndex } : null,
      view: { width: W, height: H, yaw: view.yaw, pitch: view.pitch, zoom: view.zoom, centre: centre, radius: radius }
    };
    check.ok = check.errors.length === 0 && (tracks.length === 0 || pixels > 0);
    var out = document.getElementById('selfcheck');
    out.textContent = JSON.stringify(check);
    out.dataset.ok = String(check.ok);
  }

  headline();
  tracks.forEach(trackSection);
  var wanted = params.get('frame'), first = 0;
  if (wanted !== null) {
    var n = Number(wanted);
    for (var k = 0; k < nf; ++k) if (frames[k] <= n) first = k;
  }
  if (!(hasVideo && params.get('seek') !== null)) setFrame(first, 'start');
  selfCheck();
})();
</script>
</body>
</html>
)";

}  // namespace plcr
