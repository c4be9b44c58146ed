#include "motion/export/html_template.h"

#include "absl/strings/string_view.h"

namespace mugl {
namespace {

// Keep the colours in step with kHtmlPersonColors.
constexpr char kTemplate[] = R"MUGLHTML(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>@@MUGL_TITLE@@</title>
<style>
html, body { margin: 0; height: 100%; overflow: hidden; background: #15171c;
  color: #e8e8e8; font: 14px system-ui, sans-serif; }
#view { position: absolute; left: 0; top: 0; width: 100%; height: 100%;
  display: block; cursor: grab; touch-action: none; }
#view.dragging { cursor: grabbing; }
#caption { position: absolute; left: 12px; top: 10px; right: 12px;
  pointer-events: none; text-shadow: 0 1px 2px #000; }
#caption .title { font-size: 18px; font-weight: 600; }
#caption .details { opacity: 0.8; margin-top: 2px; }
#caption .legend span { display: inline-block; margin-right: 14px; }
#controls { position: absolute; left: 0; right: 0; bottom: 0; display: flex;
  align-items: center; gap: 12px; padding: 8px 12px;
  background: rgba(0, 0, 0, 0.45); }
#controls button { min-width: 72px; font: inherit; padding: 3px 10px; }
#slider { flex: 1; }
#counter { font-variant-numeric: tabular-nums; min-width: 120px;
  text-align: right; }
</style>
</head>
<body>
<canvas id="view"></canvas>
<div id="caption"><div class="title" id="title"></div>
<div class="details" id="details"></div>
<div class="details legend" id="legend"></div></div>
<div id="controls"><button id="play" type="button">Pause</button>
<input id="slider" type="range" min="0" max="0" step="1" value="0"
  aria-label="frame">
<span id="counter"></span></div>
<script type="application/json" id="motion-data">@@MUGL_DATA@@</script>
<script>
(function () {
  'use strict';
  var data = JSON.parse(document.getElementById('motion-data').textContent);
  var COLORS = ['#e4572e', '#2e86de'];
  var GRID_COLOR = '#3a3f4b';
  var AXIS_COLOR = '#596073';
  var numFrames = data.num_frames;
  var numPeople = data.num_people;
  var parents = data.parents;
  var numJoints = parents.length;
  var fps = data.fps > 0 ? data.fps : 30;

  // Extent of the motion over all frames: the grid goes at the lowest joint.
  var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  data.joints.forEach(function (frame) {
    frame.forEach(function (person) {
      person.forEach(function (p) {
        for (var k = 0; k < 3; ++k) {
          lo[k] = Math.min(lo[k], p[k]);
          hi[k] = Math.max(hi[k], p[k]);
        }
      });
    });
  });
  if (!isFinite(lo[0])) { lo = [-1, 0, -1]; hi = [1, 2, 1]; }
  var ground = lo[1];
  var target = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
  var span = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1.0);

  // View state, optionally from "#frame=N&yaw=D&pitch=D" or "?frame=N".
  var view = { yaw: 0.35, pitch: 0.3, distance: 1.3 * span + 1.2 };
  var frame = 0, playing = numFrames > 1, clock = 0, lastTime = null;
  function readParams() {
    var text = (location.hash || '').replace(/^#/, '') + '&' +
        (location.search || '').replace(/^\?/, '');
    var params = {};
    text.split('&').forEach(function (pair) {
      var kv = pair.split('=');
      if (kv.length === 2 && kv[0]) params[kv[0]] = decodeURIComponent(kv[1]);
    });
    if (params.frame !== undefined && !isNaN(parseInt(params.frame, 10))) {
      frame = Math.max(0, Math.min(numFrames - 1, parseInt(params.frame, 10)));
      playing = false;
    }
    if (params.yaw !== undefined && !isNaN(parseFloat(params.yaw))) {
      view.yaw = parseFloat(params.yaw) * Math.PI / 180;
    }
    if (params.pitch !== undefined && !isNaN(parseFloat(params.pitch))) {
      view.pitch = parseFloat(params.pitch) * Math.PI / 180;
    }
    clock = frame / fps;
  }
  readParams();

  var canvas = document.getElementById('view');
  var ctx = canvas.getContext('2d');
  var slider = document.getElementById('slider');
  var counter = document.getElementById('counter');
  var playButton = document.getElementById('play');
  slider.max = String(Math.max(0, numFrames - 1));

  document.getElementById('title').textContent = data.class_name;
  document.getElementById('details').textContent =
      'seed ' + data.seed + ' \u00b7 motion ' + data.index + ' \u00b7 ' +
      numPeople + (numPeople === 1 ? ' person' : ' people') + ' \u00b7 ' +
      numFrames + ' frames at ' + fps + ' fps \u00b7 ' + data.model_version;
  var legend = document.getElementById('legend');
  for (var p = 0; p < numPeople; ++p) {
    var item = document.createElement('span');
    item.textContent = '\u25a0 person ' + (p + 1);
    item.style.color = COLORS[p % COLORS.length];
    legend.appendChild(item);
  }

  // A perspective camera orbiting `target`.
  var camera = null;
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) {
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0]];
  }
  function normalize(a) {
    var n = Math.sqrt(dot(a, a)) || 1;
    return [a[0] / n, a[1] / n, a[2] / n];
  }
  function setupCamera(width, height) {
    var cp = Math.cos(view.pitch);
    var eye = [target[0] + view.distance * cp * Math.sin(view.yaw),
               target[1] + view.distance * Math.sin(view.pitch),
               target[2] + view.distance * cp * Math.cos(view.yaw)];
    var forward = normalize(sub(target, eye));
    var right = normalize(cross(forward, [0, 1, 0]));
    var up = cross(right, forward);
    var focal = 0.5 * height / Math.tan(25 * Math.PI / 180);
    camera = { eye: eye, forward: forward, right: right, up: up,
               focal: focal, cx: width / 2, cy: height / 2 };
  }
  var NEAR = 0.05;
  function toCamera(q) {
    var d = sub(q, camera.eye);
    return [dot(d, camera.right), dot(d, camera.up), dot(d, camera.forward)];
  }
  function toScreen(c) {
    return [camera.cx + camera.focal * c[0] / c[2],
            camera.cy - camera.focal * c[1] / c[2]];
  }
  // A 3-D segment, clipped at the near plane.
  function segment(a, b) {
    var ca = toCamera(a), cb = toCamera(b);
    if (ca[2] < NEAR && cb[2] < NEAR) return;
    if (ca[2] < NEAR || cb[2] < NEAR) {
      var t = (NEAR - ca[2]) / (cb[2] - ca[2]);
      var c = [ca[0] + t * (cb[0] - ca[0]), ca[1] + t * (cb[1] - ca[1]), NEAR];
      if (ca[2] < NEAR) ca = c; else cb = c;
    }
    var sa = toScreen(ca), sb = toScreen(cb);
    ctx.moveTo(sa[0], sa[1]);
    ctx.lineTo(sb[0], sb[1]);
  }

  function drawGrid(scale) {
    var step = 0.5;
    var half = Math.ceil((span / 2 + 2) / step) * step;
    var x0 = Math.round(target[0] / step) * step;
    var z0 = Math.round(target[2] / step) * step;
    ctx.lineWidth = 1 * scale;
    ctx.strokeStyle = GRID_COLOR;
    ctx.beginPath();
    for (var u = -half; u <= half + 1e-9; u += step) {
      segment([x0 + u, ground, z0 - half], [x0 + u, ground, z0 + half]);
      segment([x0 - half, ground, z0 + u], [x0 + half, ground, z0 + u]);
    }
    ctx.stroke();
    ctx.strokeStyle = AXIS_COLOR;
    ctx.lineWidth = 2 * scale;
    ctx.beginPath();
    segment([x0 - half, ground, 0], [x0 + half, ground, 0]);
    segment([0, ground, z0 - half], [0, ground, z0 + half]);
    ctx.stroke();
  }

  function drawPerson(points, color, scale) {
    ctx.strokeStyle = color;
    ctx.fillStyle = color;
    ctx.lineWidth = 4 * scale;
    ctx.lineCap = 'round';
    ctx.beginPath();
    for (var j = 1; j < numJoints; ++j) segment(points[parents[j]], points[j]);
    ctx.stroke();
    for (var k = 0; k < numJoints; ++k) {
      var c = toCamera(points[k]);
      if (c[2] < NEAR) continue;
      var s = toScreen(c);
      ctx.beginPath();
      ctx.arc(s[0], s[1], 4 * scale, 0, 2 * Math.PI);
      ctx.fill();
    }
  }

  function render() {
    var scale = window.devicePixelRatio || 1;
    var width = Math.max(1, Math.round(canvas.clientWidth * scale));
    var height = Math.max(1, Math.round(canvas.clientHeight * scale));
    if (canvas.width !== width || canvas.height !== height) {
      canvas.width = width;
      canvas.height = height;
    }
    ctx.fillStyle = '#15171c';
    ctx.fillRect(0, 0, width, height);
    setupCamera(width, height);
    drawGrid(scale);
    if (numFrames > 0) {
      // Farther person first, so the nearer one is drawn over it.
      var people = [];
      for (var p = 0; p < numPeople; ++p) {
        var root = data.joints[frame][p][0];
        people.push({ p: p, depth: toCamera(root)[2] });
      }
      people.sort(function (a, b) { return b.depth - a.depth; });
      people.forEach(function (e) {
        drawPerson(data.joints[frame][e.p], COLORS[e.p % COLORS.length], scale);
      });
    }
    slider.value = String(frame);
    counter.textContent = 'frame ' + (numFrames ? frame + 1 : 0) + ' / ' +
        numFrames;
    playButton.textContent = playing ? 'Pause' : 'Play';
  }

  function tick(now) {
    if (playing && numFrames > 0) {
      if (lastTime !== null) clock += (now - lastTime) / 1000;
      frame = Math.floor(clock * fps) % numFrames;
      render();
    }
    lastTime = now;
    requestAnimationFrame(tick);
  }

  function setPlaying(on) {
    playing = on && numFrames > 1;
    clock = frame / fps;
    lastTime = null;
    render();
  }
  playButton.addEventListener('click', function () { setPlaying(!playing); });
  slider.addEventListener('input', function () {
    frame = parseInt(slider.value, 10) || 0;
    setPlaying(false);
  });
  window.addEventListener('keydown', function (e) {
    if (e.key === ' ') { setPlaying(!playing); e.preventDefault(); }
    if (e.key === 'ArrowRight' || e.key === 'ArrowLeft') {
      var step = e.key === 'ArrowRight' ? 1 : -1;
      frame = (frame + step + numFrames) % Math.max(1, numFrames);
      setPlaying(false);
    }
  });
  var drag = null;
  canvas.addEventListener('pointerdown', function (e) {
    drag = { x: e.clientX, y: e.clientY };
    canvas.classList.add('dragging');
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointermove', function (e) {
    if (!drag) return;
    view.yaw -= (e.clientX - drag.x) * 0.01;
    view.pitch = Math.max(-0.2, Math.min(1.5,
        view.pitch + (e.clientY - drag.y) * 0.01));
    drag = { x: e.clientX, y: e.clientY };
    render();
  });
  function endDrag() { drag = null; canvas.classList.remove('dragging'); }
  canvas.addEventListener('pointerup', endDrag);
  canvas.addEventListener('pointercancel', endDrag);
  canvas.addEventListener('wheel', function (e) {
    view.distance = Math.max(0.5, Math.min(100,
        view.distance * Math.exp(e.deltaY * 0.001)));
    render();
    e.preventDefault();
  }, { passive: false });
  window.addEventListener('resize', render);
  window.addEventListener('hashchange', function () { readParams(); render(); });

  render();
  requestAnimationFrame(tick);
})();
</script>
</body>
</html>
)MUGLHTML";

}  // namespace

absl::string_view HtmlViewerTemplate() { return kTemplate; }

}  // namespace mugl
