// The motion of report.html: play/pause and a time scrubber over the
// frames in #animation-data (see src/output/motion.rs, `Animation`).
(function () {
  "use strict";
  var el = document.getElementById("animation-data");
  if (!el) { return; }
  var a = JSON.parse(el.textContent);
  var n = a.times.length;
  var scrub = document.getElementById("scrub");
  var play = document.getElementById("play");
  var timeEl = document.getElementById("time");
  var frameEl = document.getElementById("frame");
  var table = document.getElementById("values");
  var balanceEl = document.getElementById("balance");
  var lines = document.querySelectorAll("#stage polyline.link");

  function fmt(v) {
    if (v === null || v === undefined) { return "n/a"; }
    if (v === 0) { return "0"; }
    var m = Math.abs(v);
    if (m >= 1e5 || m < 1e-3) { return v.toExponential(4); }
    return String(Number(v.toPrecision(6)));
  }
  function col(name) {
    for (var k = 0; k < a.columns.length; k++) {
      if (a.columns[k].name === name) { return k; }
    }
    return -1;
  }
  var energy = ["energy.kinetic", "energy.strain", "energy.work", "energy.dissipated"].map(col);
  var hasEnergy = energy.every(function (k) { return k >= 0; });

  var cells = [];
  a.columns.forEach(function (c) {
    var tr = document.createElement("tr");
    var th = document.createElement("th");
    th.textContent = c.name + " [" + c.unit + "]";
    var td = document.createElement("td");
    tr.appendChild(th);
    tr.appendChild(td);
    table.appendChild(tr);
    cells.push(td);
  });

  function balance(v) {
    if (!hasEnergy) { return null; }
    var x = energy.map(function (k) { return v[k]; });
    if (x.some(function (e) { return e === null; })) { return null; }
    return x[0] + x[1] - x[2] + x[3];
  }
  var b0 = n > 0 ? balance(a.values[0]) : null;

  var current = 0;
  function show(i) {
    i = Math.max(0, Math.min(n - 1, i));
    current = i;
    var shape = a.shapes[i];
    for (var l = 0; l < lines.length; l++) {
      var p = shape[l] || [];
      var s = [];
      for (var j = 0; j + 1 < p.length; j += 2) { s.push(p[j] + "," + (-p[j + 1])); }
      lines[l].setAttribute("points", s.join(" "));
    }
    timeEl.textContent = "t = " + fmt(a.times[i]) + " s";
    frameEl.textContent = "frame " + (i + 1) + " of " + n;
    var v = a.values[i];
    for (var k = 0; k < cells.length; k++) { cells[k].textContent = fmt(v[k]); }
    var b = balance(v);
    balanceEl.textContent = b === null ? "" :
      "energy balance K + V − W + D = " + fmt(b) + " J (" + fmt(b - b0) + " J since t = " + fmt(a.times[0]) + " s)";
    if (String(scrub.value) !== String(i)) { scrub.value = String(i); }
  }

  var playing = false, startWall = 0, startT = 0, raf = 0;
  var t0 = n > 0 ? a.times[0] : 0, t1 = n > 0 ? a.times[n - 1] : 0;
  var speed = a.play_s > 0 ? (t1 - t0) / a.play_s : 1;
  function frameAt(t) {
    var lo = 0, hi = n - 1;
    while (lo < hi) {
      var mid = (lo + hi + 1) >> 1;
      if (a.times[mid] <= t) { lo = mid; } else { hi = mid - 1; }
    }
    return lo;
  }
  function tick(now) {
    if (!playing) { return; }
    var t = startT + (now - startWall) / 1000 * speed;
    if (t > t1) { t = t0 + (t - t0) % Math.max(t1 - t0, 1e-300); startT = t; startWall = now; }
    show(frameAt(t));
    raf = window.requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    playing = on && n > 1;
    play.textContent = playing ? "Pause" : "Play";
    if (playing) {
      startT = a.times[current] >= t1 ? t0 : a.times[current];
      startWall = window.performance.now();
      raf = window.requestAnimationFrame(tick);
    } else if (raf) {
      window.cancelAnimationFrame(raf);
      raf = 0;
    }
  }
  play.addEventListener("click", function () { setPlaying(!playing); });
  scrub.addEventListener("input", function () {
    setPlaying(false);
    show(parseInt(scrub.value, 10));
  });
  show(0);
}());
