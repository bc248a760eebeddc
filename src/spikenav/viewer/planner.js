/* spikenav viewer: the SWP in the browser, equal to the Python engine (spikenav.swp.engine).
 * combine: sum the chosen layers per edge in the order given, min-max rescale over all edges
 * to [1, 10] (clipped), delays = max(1, rint(k * value)) with rint rounding half to even.
 * wave: the event engine's bucket queue (per time step, last in first out; a neuron whose
 * arrival improves is queued again and its stale entry skipped), the causal tie rule
 * (shorter route in metres, within 1e-9 m the lower id) and the legacy trace-back.
 * Sums along a path use numpy's pairwise summation so the numbers equal `spikenav plan`'s. */
"use strict";
var SWP = (function () {
  var LENGTH_TOL_M = 1e-9;

  function rint(x) {  // numpy.rint: round half to even
    var f = Math.floor(x), d = x - f;
    if (d > 0.5) return f + 1;
    if (d < 0.5) return f;
    return (f % 2 === 0) ? f : f + 1;
  }

  function combine(layerValues, names) {  // layerValues: {name: Float64Array}
    var first = layerValues[names[0]], m = first.length, total = new Float64Array(first);
    for (var k = 1; k < names.length; k++) {
      var v = layerValues[names[k]];
      for (var e = 0; e < m; e++) total[e] += v[e];
    }
    if (m === 0) return total;
    var lo = 1.0, hi = 10.0, tmin = Infinity, tmax = -Infinity;
    for (e = 0; e < m; e++) { if (total[e] < tmin) tmin = total[e]; if (total[e] > tmax) tmax = total[e]; }
    var out = new Float64Array(m);
    if (!(tmax - tmin > 0)) { out.fill(lo); return out; }
    for (e = 0; e < m; e++) {
      var w = lo + (hi - lo) * (total[e] - tmin) / (tmax - tmin);
      out[e] = w < lo ? lo : (w > hi ? hi : w);
    }
    return out;
  }

  function delays(values, resolution) {
    var d = new Int32Array(values.length);
    for (var e = 0; e < values.length; e++) d[e] = Math.max(1, rint(values[e] * resolution));
    return d;
  }

  function pairwiseSum(a, lo, n) {  // numpy's pairwise summation of a[lo:lo+n]
    var i, res;
    if (n < 8) { res = 0.0; for (i = 0; i < n; i++) res += a[lo + i]; return res; }
    if (n <= 128) {
      var r = [a[lo], a[lo + 1], a[lo + 2], a[lo + 3], a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]];
      for (i = 8; i < n - (n % 8); i += 8) for (var j = 0; j < 8; j++) r[j] += a[lo + i + j];
      res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
      for (; i < n; i++) res += a[lo + i];
      return res;
    }
    var n2 = Math.floor(n / 2); n2 -= n2 % 8;
    return pairwiseSum(a, lo, n2) + pairwiseSum(a, lo + n2, n - n2);
  }

  /* One wave from source until goal fires (goal < 0: a full wave).
   * g = {n, indptr: Int32Array, indices: Int32Array, elen: Float64Array} */
  function wave(g, d, source, goal) {
    var n = g.n, UNR = Infinity;
    var tFirst = new Float64Array(n).fill(UNR), parent = new Int32Array(n).fill(-1), length = new Float64Array(n);
    var buckets = new Map(), order = [];
    tFirst[source] = 0; length[source] = 0; buckets.set(0, [source]);
    var pending = 1, t = 0, goalTime = -1;
    while (pending > 0) {
      var items = buckets.get(t);
      if (items !== undefined) {
        buckets.delete(t);
        pending -= items.length;
        for (var q = items.length - 1; q >= 0; q--) {
          var i = items[q];
          if (tFirst[i] !== t) continue;  // stale: queued again for an earlier time
          order.push(i);
          if (i === goal) goalTime = t;
          if (goalTime >= 0) continue;
          var li = length[i];
          for (var k = g.indptr[i]; k < g.indptr[i + 1]; k++) {
            var j = g.indices[k], tj = t + d[k], tt = tFirst[j];
            if (tj > tt) continue;
            var lj = li + g.elen[k];
            if (tj === tt) {
              var dl = lj - length[j];
              if (dl < -LENGTH_TOL_M || (dl <= LENGTH_TOL_M && i < parent[j])) { parent[j] = i; length[j] = lj; }
              continue;
            }
            tFirst[j] = tj; parent[j] = i; length[j] = lj;
            var b = buckets.get(tj);
            if (b === undefined) buckets.set(tj, [j]); else b.push(j);
            pending += 1;
          }
        }
      }
      if (goalTime >= 0) break;
      t += 1;
    }
    var first = new Int32Array(n);
    for (var x = 0; x < n; x++) first[x] = tFirst[x] <= t ? tFirst[x] : -1;
    return {first: first, parent: parent, goalTime: goalTime, order: order};
  }

  function legacyTrace(g, first, source, goal) {  // the authors' trace-back (spikenav.swp.readout)
    var path = [goal], i = goal;
    while (i !== source) {
      var ti = first[i], best = -1, bestT = 0, bestD = 0;
      for (var e = g.indptr[i]; e < g.indptr[i + 1]; e++) {
        var j = g.indices[e], tj = first[j];
        if (tj < 0 || tj >= ti) continue;
        var dr = g.rowcol[2 * j] - g.rowcol[2 * i], dc = g.rowcol[2 * j + 1] - g.rowcol[2 * i + 1], dd = dr * dr + dc * dc;
        if (best < 0 || tj < bestT || (tj === bestT && (dd < bestD || (dd === bestD && j > best)))) { best = j; bestT = tj; bestD = dd; }
      }
      if (best < 0) return null;
      i = best; path.push(i);
    }
    return path.reverse();
  }

  function edgeId(g, a, b) {
    for (var e = g.indptr[a]; e < g.indptr[a + 1]; e++) if (g.indices[e] === b) return e;
    return -1;
  }

  /* Plan like Model.plan(planner="swp"): returns {path, edges, delayCost, normalizedCost,
   * lengthM, goalTime, first, order} or {error}. */
  function plan(g, values, d, source, goal, readout) {
    if (source === goal) return {error: "start and goal are the same waypoint; nothing to plan"};
    var w = wave(g, d, source, goal);
    if (w.goalTime < 0) return {error: "no path: no spike can reach the goal from the start (unreachable)", first: w.first, order: w.order};
    var path;
    if (readout === "legacy") {
      path = legacyTrace(g, w.first, source, goal);
      if (path === null) return {error: "spike table has no earlier-firing neighbour to trace back through"};
    } else {
      path = [goal];
      for (var i = goal; i !== source; ) { i = w.parent[i]; path.push(i); }
      path.reverse();
    }
    var edges = [], dc = 0;
    for (var k = 0; k + 1 < path.length; k++) edges.push(edgeId(g, path[k], path[k + 1]));
    var v = new Float64Array(edges.length), len = new Float64Array(edges.length);
    for (k = 0; k < edges.length; k++) { v[k] = values[edges[k]]; len[k] = g.elen[edges[k]]; dc += d[edges[k]]; }
    return {path: path, edges: edges, delayCost: dc, normalizedCost: pairwiseSum(v, 0, v.length),
            lengthM: pairwiseSum(len, 0, len.length), goalTime: w.goalTime, first: w.first, order: w.order};
  }

  function fixed(x, digits) {  // Python's format(x, ".Nf"): exact value, ties to even
    var s = x.toFixed(digits), exact = x.toFixed(Math.min(100, digits + 60));
    var tail = exact.slice(exact.length - 60);
    if (/^50*$/.test(tail)) {  // an exact tie: toFixed rounded up; Python keeps the even digit
      var down = exact.slice(0, exact.length - 60);
      var last = down.charCodeAt(down.length - 1) - 48;
      if (last % 2 === 0) return down.replace(/\.$/, "");
    }
    return s;
  }

  return {rint: rint, combine: combine, delays: delays, pairwiseSum: pairwiseSum, wave: wave, plan: plan,
          legacyTrace: legacyTrace, fixed: fixed};
})();
if (typeof module !== "undefined") module.exports = SWP;
