/* spikenav viewer UI: draws the map, handles clicks and controls, animates the wave (uses SWP). */
"use strict";
(function () {
  var DATA = JSON.parse(document.getElementById("spikenav-data").textContent);
  var NS = "http://www.w3.org/2000/svg";

  function bytes(b64) { var s = atob(b64), u = new Uint8Array(s.length); for (var i = 0; i < s.length; i++) u[i] = s.charCodeAt(i); return u.buffer; }
  function f64(b64) { return new Float64Array(bytes(b64)); }
  function i32(b64) { return new Int32Array(bytes(b64)); }

  var G = DATA.graph, n = G.n, m = G.m;
  var g = {n: n, indptr: i32(G.indptr), indices: i32(G.indices), elen: f64(G.elen), rowcol: i32(G.rowcol)};
  var xy = f64(G.xy), removed = f64(G.removed), src = new Int32Array(m);
  for (var a = 0; a < n; a++) for (var e = g.indptr[a]; e < g.indptr[a + 1]; e++) src[e] = a;
  var names = DATA.layers;
  function decodeSet(vals) {
    var out = {};
    names.forEach(function (k) { out[k] = vals ? f64(vals[k]) : new Float64Array(m).fill(1.0); });
    return out;
  }
  var steps = DATA.learned.map(function (s) { return {trial: s.trial, label: s.label, values: decodeSet(s.values)}; });
  var truth = DATA.truth ? decodeSet(DATA.truth) : null;
  var state = {kind: "learned", step: steps.length - 1, layers: DATA.default_layers.slice(), readout: "causal",
               resolution: 1, start: -1, goal: -1, values: null, delays: null, result: null, anim: 0};

  // ------------------------------------------------------------------ colours
  var VIRIDIS = ["#440154", "#482878", "#3e4989", "#31688e", "#26828e", "#1f9e89", "#35b779", "#6ece58", "#b5de2b", "#fde725"];
  var PLASMA = ["#0d0887", "#46039f", "#7201a8", "#9c179e", "#bd3786", "#d8576b", "#ed7953", "#fb9f3a", "#fdca26", "#f0f921"];
  function hex(c) { return [parseInt(c.slice(1, 3), 16), parseInt(c.slice(3, 5), 16), parseInt(c.slice(5, 7), 16)]; }
  function ramp(stops, x) {
    x = Math.max(0, Math.min(1, x)) * (stops.length - 1);
    var i = Math.min(stops.length - 2, Math.floor(x)), f = x - i, p = hex(stops[i]), q = hex(stops[i + 1]);
    return "rgb(" + [0, 1, 2].map(function (k) { return Math.round(p[k] + f * (q[k] - p[k])); }).join(",") + ")";
  }
  var GREY = "#c8c8c8", NODE = "#f4f4f4";

  // ------------------------------------------------------------------ geometry
  var X = new Float64Array(n), Y = new Float64Array(n);
  var minx = Infinity, maxx = -Infinity, miny = Infinity, maxy = -Infinity;
  for (var i = 0; i < n; i++) {
    X[i] = xy[2 * i]; Y[i] = -xy[2 * i + 1];
    minx = Math.min(minx, X[i]); maxx = Math.max(maxx, X[i]); miny = Math.min(miny, Y[i]); maxy = Math.max(maxy, Y[i]);
  }
  var sorted = Array.from(g.elen).sort(function (p, q) { return p - q; });
  var s = m ? sorted[Math.floor(m / 4)] : 1;  // a typical short edge
  if (!(s > 0)) s = 1;
  var pad = 1.2 * s, W = (maxx - minx) + 2 * pad, H = (maxy - miny) + 2 * pad + 1.4 * s;
  var svg = document.getElementById("map");
  svg.setAttribute("viewBox", [minx - pad, miny - pad, W, H].map(function (v) { return v.toFixed(3); }).join(" "));
  function el(tag, attrs, parent) {
    var x = document.createElementNS(NS, tag);
    for (var k in attrs) x.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(x);
    return x;
  }
  var gEdges = el("g", {id: "edges", "stroke-width": (0.16 * s).toFixed(3), "stroke-linecap": "butt"}, svg);
  var gRemoved = el("g", {id: "removed", stroke: "#999", "stroke-width": (0.06 * s).toFixed(3)}, svg);
  var gPath = el("g", {id: "path"}, svg);
  var gNodes = el("g", {id: "nodes", stroke: "#555", "stroke-width": (0.04 * s).toFixed(3)}, svg);
  var gMarks = el("g", {id: "marks"}, svg);
  var lines = new Array(m);
  for (e = 0; e < m; e++) {  // half segment: midpoint -> target (the cost of driving into the target)
    var p0 = src[e], p1 = g.indices[e];
    lines[e] = el("line", {x1: ((X[p0] + X[p1]) / 2).toFixed(3), y1: ((Y[p0] + Y[p1]) / 2).toFixed(3),
                           x2: X[p1].toFixed(3), y2: Y[p1].toFixed(3)}, gEdges);
  }
  for (i = 0; 2 * i < removed.length; i++) {
    var rx = removed[2 * i], ry = -removed[2 * i + 1], h = 0.22 * s;
    el("path", {d: "M" + (rx - h) + " " + (ry - h) + "L" + (rx + h) + " " + (ry + h) + "M" + (rx - h) + " " + (ry + h) + "L" + (rx + h) + " " + (ry - h)}, gRemoved);
  }
  var circles = new Array(n), r0 = 0.24 * s;
  for (i = 0; i < n; i++) {
    var rc = g.rowcol[2 * i] + "," + g.rowcol[2 * i + 1];
    circles[i] = el("circle", {cx: X[i].toFixed(3), cy: Y[i].toFixed(3), r: r0.toFixed(3), fill: NODE, "data-node": i,
                               "data-rc": rc, "class": "wp"}, gNodes);
    el("title", {}, circles[i]).textContent = "(" + rc + ")";
  }
  // metre scale bar, bottom left
  var want = (maxx - minx) / 5 || s, pow = Math.pow(10, Math.floor(Math.log10(want)));
  var bar = [1, 2, 5, 10].map(function (k) { return k * pow; }).filter(function (v) { return v <= want; }).pop() || pow;
  var by = maxy + pad + 0.6 * s, bx = minx;
  el("path", {d: "M" + bx + " " + (by - 0.2 * s) + "V" + by + "H" + (bx + bar) + "V" + (by - 0.2 * s), stroke: "#222",
              fill: "none", "stroke-width": (0.07 * s).toFixed(3), id: "scalebar"}, svg);
  var lbl = el("text", {x: bx + bar + 0.3 * s, y: by, "font-size": (0.55 * s).toFixed(3), fill: "#222"}, svg);
  lbl.textContent = (bar >= 1 ? bar.toFixed(0) : bar.toPrecision(1)) + " m";

  // ------------------------------------------------------------------ legend
  var legend = document.getElementById("legend");
  function colourbar(y, stops, left, right, title) {
    var grad = el("linearGradient", {id: "grad" + y, x1: 0, x2: 1, y1: 0, y2: 0}, legend);
    stops.forEach(function (c, k) { el("stop", {offset: k / (stops.length - 1), "stop-color": c}, grad); });
    el("rect", {x: 10, y: y, width: 200, height: 12, fill: "url(#grad" + y + ")", stroke: "#999"}, legend);
    var t = el("text", {x: 10, y: y - 3, "font-size": 11}, legend); t.textContent = title;
    var l = el("text", {x: 10, y: y + 25, "font-size": 11}, legend); l.textContent = left;
    var r = el("text", {x: 210, y: y + 25, "font-size": 11, "text-anchor": "end"}, legend); r.textContent = right;
    return r;
  }
  colourbar(14, VIRIDIS, "1", "10", "edge cost (combined, rescaled)");
  if (!DATA.imported) {  // an imported map's costs all come from the map: nothing is "never driven"
    el("rect", {x: 10, y: 94, width: 24, height: 12, fill: GREY}, legend);
    el("text", {x: 40, y: 104, "font-size": 11}, legend).textContent = "never driven (initial cost)";
  }
  var waveRight = colourbar(62, PLASMA, "0", "T", "first-spike time (steps)");

  // ------------------------------------------------------------------ state -> drawing
  function current() { return state.kind === "true" && truth ? truth : steps[state.step].values; }
  function recompute() {
    var vals = current();
    var chosen = names.filter(function (k) { return state.layers.indexOf(k) >= 0; });
    state.values = SWP.combine(vals, chosen);
    state.delays = SWP.delays(state.values, state.resolution);
    var untouched = state.kind !== "true" && !DATA.imported;
    for (var e = 0; e < m; e++) {
      var never = untouched && names.every(function (k) { return vals[k][e] === 1.0; });
      lines[e].setAttribute("stroke", never ? GREY : ramp(VIRIDIS, (state.values[e] - 1) / 9));
    }
    updateCommand();
  }
  function cell(i) { return "(" + g.rowcol[2 * i] + "," + g.rowcol[2 * i + 1] + ")"; }
  function arg(i) { return g.rowcol[2 * i] + "," + g.rowcol[2 * i + 1]; }
  function updateCommand() {
    var c = document.getElementById("command");
    if (state.kind === "true") { c.textContent = "(true layers: the world's costs, not a model file)"; return; }
    var st = steps[state.step], model = DATA.kind === "run"
      ? (st.label === "final" || state.step === steps.length - 1 ? DATA.source + "/model.npz"
         : DATA.source + "/checkpoints/trial_" + String(st.trial).padStart(4, "0") + ".npz")
      : DATA.source;
    if (st.trial === 0 && st.label === "untrained") model = "(untrained: every layer 1)";
    var chosen = names.filter(function (k) { return state.layers.indexOf(k) >= 0; });
    c.textContent = "spikenav plan --model " + model + " --start " + (state.start >= 0 ? arg(state.start) : "R,C") +
      " --goal " + (state.goal >= 0 ? arg(state.goal) : "R,C") + " --layers " + chosen.join(",") +
      (state.readout !== "causal" ? " --readout " + state.readout : "") +
      (state.resolution !== 1 ? " --delay-resolution " + state.resolution : "");
  }
  function clearMarks() {
    while (gMarks.firstChild) gMarks.removeChild(gMarks.firstChild);
    while (gPath.firstChild) gPath.removeChild(gPath.firstChild);
    for (var i = 0; i < n; i++) circles[i].setAttribute("fill", NODE);
  }
  function star(x, y, r) {
    var pts = [];
    for (var k = 0; k < 10; k++) { var a = -Math.PI / 2 + k * Math.PI / 5, rr = k % 2 ? r * 0.45 : r; pts.push((x + rr * Math.cos(a)).toFixed(3) + "," + (y + rr * Math.sin(a)).toFixed(3)); }
    return pts.join(" ");
  }
  function drawMarks() {
    if (state.start >= 0) el("circle", {cx: X[state.start], cy: Y[state.start], r: 0.42 * s, fill: "#fff", stroke: "#000", "stroke-width": 0.12 * s, id: "start-mark", "pointer-events": "none"}, gMarks);
    if (state.goal >= 0) el("polygon", {points: star(X[state.goal], Y[state.goal], 0.6 * s), fill: "gold", stroke: "#000", "stroke-width": 0.07 * s, id: "goal-mark", "pointer-events": "none"}, gMarks);
  }
  function drawPath(path) {
    var pts = path.map(function (i) { return X[i].toFixed(3) + "," + Y[i].toFixed(3); }).join(" ");
    el("polyline", {points: pts, fill: "none", stroke: "#e4007c", "stroke-width": (0.28 * s).toFixed(3), "stroke-linejoin": "round",
                    "stroke-linecap": "round", opacity: 0.9, id: "route"}, gPath);
  }
  function setMessage(text, error) {
    var msg = document.getElementById("message");
    msg.textContent = text; msg.className = error ? "error" : "";
  }
  function colourWave(first, T, now) {
    for (var i = 0; i < n; i++) circles[i].setAttribute("fill", first[i] >= 0 && first[i] <= now ? ramp(PLASMA, T > 0 ? first[i] / T : 0) : NODE);
  }
  function animate(res) {
    var T = res.goalTime, t0 = null, dur = Math.min(2500, 250 + 120 * T), id = ++state.anim;
    waveRight.textContent = String(T);
    document.getElementById("replay").disabled = false;
    while (gPath.firstChild) gPath.removeChild(gPath.firstChild);
    function frame(ts) {
      if (id !== state.anim) return;
      if (t0 === null) t0 = ts;
      var now = Math.min(T, Math.floor(T * (ts - t0) / dur));
      colourWave(res.first, T, now);
      svg.setAttribute("data-wave-time", now);
      if (now < T) requestAnimationFrame(frame); else { drawPath(res.path); svg.setAttribute("data-wave-done", "1"); }
    }
    svg.removeAttribute("data-wave-done");
    requestAnimationFrame(frame);
  }
  function plan(animateIt) {
    state.anim++;  // a running animation stops: it would repaint an older wave
    svg.setAttribute("data-wave-done", "1");
    clearMarks(); drawMarks(); updateCommand();
    var out = document.getElementById("result");
    out.textContent = ""; out.removeAttribute("data-path");
    if (state.start < 0) { setMessage("Click a start waypoint."); return; }
    if (state.goal < 0) { setMessage("Start " + cell(state.start) + ". Click a goal waypoint."); return; }
    var res = SWP.plan(g, state.values, state.delays, state.start, state.goal, state.readout);
    state.result = res;
    if (res.error) {
      setMessage("No route from " + cell(state.start) + " to " + cell(state.goal) + ": " + res.error, true);
      out.setAttribute("data-error", res.error);
      return;
    }
    out.removeAttribute("data-error");
    setMessage("Route " + cell(state.start) + " -> " + cell(state.goal));
    out.textContent = res.path.map(cell).join(" -> ") + "\n" + (res.path.length - 1) + " steps, " + SWP.fixed(res.lengthM, 2) +
      " m, normalized cost " + SWP.fixed(res.normalizedCost, 2) + ", delay cost " + res.delayCost + ", " + res.order.length + " spikes";
    out.setAttribute("data-path", JSON.stringify(res.path.map(function (i) { return [g.rowcol[2 * i], g.rowcol[2 * i + 1]]; })));
    out.setAttribute("data-length", String(res.lengthM));
    out.setAttribute("data-cost", String(res.normalizedCost));
    out.setAttribute("data-delay", String(res.delayCost));
    if (animateIt) animate(res); else { waveRight.textContent = String(res.goalTime); colourWave(res.first, res.goalTime, res.goalTime); drawPath(res.path); }
  }

  // ------------------------------------------------------------------ controls
  svg.addEventListener("click", function (ev) {
    var t = ev.target;
    if (!t || !t.classList || !t.classList.contains("wp")) return;
    var i = parseInt(t.getAttribute("data-node"), 10);
    state.anim++;
    if (state.start < 0 || state.goal >= 0) { state.start = i; state.goal = -1; } else { state.goal = i; }
    plan(true);
  });
  var box = document.getElementById("layers");
  names.forEach(function (k) {
    var l = document.createElement("label"), c = document.createElement("input");
    c.type = "checkbox"; c.value = k; c.checked = state.layers.indexOf(k) >= 0; c.id = "layer-" + k;
    c.addEventListener("change", function () {
      var on = names.filter(function (x) { return document.getElementById("layer-" + x).checked; });
      if (!on.length) { c.checked = true; return; }  // at least one layer
      state.layers = on; recompute(); plan(false);
    });
    l.appendChild(c); l.appendChild(document.createTextNode(" " + k)); box.appendChild(l);
  });
  document.querySelectorAll("input[name=kind]").forEach(function (r) {
    r.addEventListener("change", function () { state.kind = r.value; document.getElementById("trial").disabled = state.kind === "true"; recompute(); plan(false); });
  });
  if (!truth) { document.getElementById("kind-true").disabled = true; document.getElementById("kind-true").parentNode.title = "a model file has no true layers; view a training run"; }
  document.getElementById("readout").addEventListener("change", function (ev) { state.readout = ev.target.value; plan(false); });
  document.getElementById("resolution").addEventListener("change", function (ev) {
    var k = parseInt(ev.target.value, 10);
    if (!(k >= 1 && k <= 100)) { ev.target.value = state.resolution; return; }
    state.resolution = k; recompute(); plan(false);
  });
  var slider = document.getElementById("trial"), tl = document.getElementById("trial-label");
  slider.max = String(steps.length - 1); slider.value = String(state.step);
  function trialLabel() { var st = steps[state.step]; tl.textContent = st.label === "final" ? "final map (" + st.trial + " trials)" : st.label; }
  slider.addEventListener("input", function () { state.step = parseInt(slider.value, 10); trialLabel(); recompute(); plan(false); });
  if (steps.length < 2) document.getElementById("trials").style.display = "none";
  document.getElementById("replay").addEventListener("click", function () { if (state.result && !state.result.error) animate(state.result); });
  document.getElementById("clear").addEventListener("click", function () { state.anim++; state.start = state.goal = -1; state.result = null; plan(false); });
  trialLabel(); recompute(); plan(false);
  window.spikenavViewer = {state: state, graph: g, steps: steps, names: names, planNodes: function (a, b) {
    return SWP.plan(g, state.values, state.delays, a, b, state.readout); }};
})();
