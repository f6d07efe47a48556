// viewer.html's script (srl/report/viewer.py writes it at the end of the page). Unzips the arrays
// (DecompressionStream: nothing is fetched), draws the two views on plain canvas 2D with its own small renderer (no
// library, no WebGL: software WebGL's start-up alone was over the page's load budget, docs/viewer.md), links them,
// shows the frame of the point under the pointer, highlights a clicked point's k nearest neighbours in learned
// space, and runs the latent traversal: sliders over the state, the run's decoder in plain JS (int8 weights) and the
// nearest frame.
(async function () {
var D = JSON.parse(document.getElementById("viewer-data").textContent);
var sheets = []; for (var i = 0; i < D.n_sheets; i++) sheets.push(document.getElementById("viewer-sheet-" + i));
var sheetsDecoded = Promise.all(sheets.map(function (s) {  // started first: the frames decode off the main thread
  return s.decode ? s.decode().catch(function () {}) : null; }));  // while the arrays unzip and the views draw
function gunzip(id) {  // the base64 of a gzip, in a <script type="application/octet-stream">, as an ArrayBuffer
  var s = atob(document.getElementById(id).textContent), u = new Uint8Array(s.length);
  for (var i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
  return new Response(new Blob([u]).stream().pipeThrough(new DecompressionStream("gzip"))).arrayBuffer();
}
var TYPES = {"<f4": Float32Array, "<i4": Int32Array, "<u2": Uint16Array, "|u1": Uint8Array, "|i1": Int8Array};
var buf = await gunzip("viewer-arrays");
var A = {};
Object.keys(D.arrays).forEach(function (name) { var e = D.arrays[name]; A[name] = new TYPES[e[1]](buf, e[0], e[2]); });
viewerMark("arrays");
var n = D.n, k = D.k, L = A.learned || A.states, G = A.gview || A.gt, GT = A.gt, EP = A.episode, ST = A.step, RW = A.reward;
var IDX = A.index, NN = A.nn, VAL = A.val || null, TH = A.thumb_of, TST = A.thumb_step;
function rewardColour(r) { return D.reward_colors[String(r)] || D.other_reward; }
var cursor = D.traverse && A.proj_w ? Array.prototype.slice.call(L, 0, D.views[0].dims) : null;  // the sliders' state
var marks = {pick: [], hover: null};  // the selected point and its neighbours; the point under the pointer

// ---- the renderer: plain canvas 2D --------------------------------------------------------------------------------
// A view maps a point x (2 or 3 coordinates) to its canvas (CSS px, y down) by an affine map, X = ax.x + bx,
// Y = ay.x + by, and in 3-D gives it a depth Z = az.x (larger: nearer the eye). 3-D: orthographic, aspect "data"
// (w = (x - mid) * unit, one unit for all axes: 1 / the largest range), a turntable orbit about the third axis (up,
// as in the 3-D views before issue 40): eye direction e = (cos el cos az, cos el sin az, sin el), screen right
// r = (-sin az, cos az, 0), screen up u = e x r = (-sin el cos az, -sin el sin az, cos el);
// X = cx + panX + s w.r, Y = cy + panY - s w.u, s = zoom * fit, the fit putting the box's bounding sphere inside the
// plot area whatever the rotation. 2-D: each axis scaled to the plot area (as the 2-D views before issue 40: not
// equal aspect), then zoom and pan. Points are drawn into one ImageData (a disc stamp per point, back to front in
// 3-D: a counting sort of the depths on every rotation, O(n)), the axes on a canvas below, the marks on a canvas
// above (hover redraws only those).
// the camera at start: the eye (1.45, 1.45, 0.9) of the views before issue 40
var PI = Math.PI, DEFAULT_CAM = {az: PI / 4, el: Math.atan2(0.9, 1.45 * Math.SQRT2), zoom: 1, panX: 0, panY: 0};
var PROJ = 1, POINTS = 2, AXES = 4, MARKS = 8, ALL = 15, GRID = 8;  // what a redraw redoes; GRID: the pick grid's cell, px
var dpr = window.devicePixelRatio || 1, radius = null;  // the markers' radius (CSS px); null: by the number of points
var PC = new Uint32Array(n), numeric = null;  // each point's colour (RGBA bytes as a little-endian uint32); the colour bar
function markerRadius(V) { return radius !== null ? radius : (n <= 2000 ? 3 : 2.2) + (V.d === 2 ? 0.5 : 0); }
function bounds(x, d) {  // per axis lo, hi, mid, range (a constant axis gets range 1: no division by zero)
  var lo = [], hi = [], mid = [], range = [];
  for (var j = 0; j < d; j++) { var a = Infinity, b = -Infinity;
    for (var i = 0; i < n; i++) { var v = x[i * d + j]; if (v < a) a = v; if (v > b) b = v; }
    lo.push(a); hi.push(b); mid.push((a + b) / 2); range.push(b - a > 0 ? b - a : 1); }
  return {lo: lo, hi: hi, mid: mid, range: range};
}
function makeView(v) {
  var el = document.getElementById("viewer-view-" + v), spec = D.views[v], d = spec.dims, x = v === 0 ? L : G;
  el.querySelector(".view-title").textContent = spec.title;
  return {v: v, d: d, x: x, spec: spec, el: el, box: bounds(x, d), cam: Object.assign({}, DEFAULT_CAM),
    axes: el.querySelector(".view-axes"), points: el.querySelector(".view-points"), top: el.querySelector(".view-marks"),
    sx: new Float32Array(n), sy: new Float32Array(n), depth: new Float32Array(n), order: new Uint32Array(n),
    rank: new Uint32Array(n), W: 0, H: 0, img: null, dirty: 0, map: null, cellStart: null, cellItems: null};
}
function plotArea(V) {  // the rectangle the points fit into: the canvas less the axes' labels and the colour bar
  var bar = V.v === 1 && numeric ? 90 : 0;
  return V.d === 3 ? {x0: 10, y0: 10, x1: V.W - 10 - bar, y1: V.H - 10}
                   : {x0: 60, y0: 10, x1: V.W - 16 - bar, y1: V.H - 44};
}
function mapOf(V) {  // the affine map of the header comment, from the camera and the plot area
  var P = plotArea(V), c = V.cam, b = V.box, cx = (P.x0 + P.x1) / 2 + c.panX, cy = (P.y0 + P.y1) / 2 + c.panY;
  var ax, ay, az, j;
  if (V.d === 3) {
    var unit = 1 / Math.max(b.range[0], b.range[1], b.range[2]), half = 0;
    for (j = 0; j < 3; j++) half += b.range[j] * unit * b.range[j] * unit;
    half = Math.sqrt(half) / 2;  // the bounding sphere's radius, in w units
    var s = c.zoom * Math.max(1, Math.min(P.x1 - P.x0, P.y1 - P.y0)) / 2 / half, ca = Math.cos(c.az), sa = Math.sin(c.az),
      ce = Math.cos(c.el), se = Math.sin(c.el);
    var r = [-sa, ca, 0], u = [-se * ca, -se * sa, ce], e = [ce * ca, ce * sa, se];
    ax = r.map(function (q) { return s * unit * q; }); ay = u.map(function (q) { return -s * unit * q; });
    az = e.map(function (q) { return unit * q; });
    return {ax: ax, ay: ay, az: az, bx: cx - dot(ax, b.mid), by: cy - dot(ay, b.mid), s: s, unit: unit, cx: cx, cy: cy};
  }
  // the data's range fills 1 / 1.08 of the frame: a 4 % margin on each side, no point on the frame's line
  var fx = c.zoom * Math.max(1, P.x1 - P.x0) / (b.range[0] * 1.08), fy = c.zoom * Math.max(1, P.y1 - P.y0) / (b.range[1] * 1.08);
  ax = [fx, 0, 0]; ay = [0, -fy, 0]; az = [0, 0, 0];
  return {ax: ax, ay: ay, az: az, bx: cx - fx * b.mid[0], by: cy + fy * b.mid[1], s: c.zoom, unit: 1, cx: cx, cy: cy};
}
function dot(a, p) { var s = 0; for (var j = 0; j < p.length; j++) s += a[j] * p[j]; return s; }
function toScreen(M, p) { return [dot(M.ax, p) + M.bx, dot(M.ay, p) + M.by]; }
function layout(V) {  // the canvases' size from the page's layout (device pixels: sharp on a high-DPI screen)
  var r = V.axes.parentNode.getBoundingClientRect();
  V.W = Math.max(1, Math.round(r.width)); V.H = Math.max(1, Math.round(r.height));
  [V.axes, V.points, V.top].forEach(function (cv) { cv.width = Math.round(V.W * dpr); cv.height = Math.round(V.H * dpr); });
  V.img = null;
}
function project(V) {  // every point's screen position and depth, the draw order, the pick grid
  var M = V.map = mapOf(V), d = V.d, x = V.x, sx = V.sx, sy = V.sy, z = V.depth, i;
  var a0 = M.ax[0], a1 = M.ax[1], a2 = M.ax[2], b0 = M.ay[0], b1 = M.ay[1], b2 = M.ay[2], c0 = M.az[0], c1 = M.az[1], c2 = M.az[2];
  for (i = 0; i < n; i++) { var p = i * d, x0 = x[p], x1 = x[p + 1], x2 = d === 3 ? x[p + 2] : 0;
    sx[i] = a0 * x0 + a1 * x1 + a2 * x2 + M.bx; sy[i] = b0 * x0 + b1 * x1 + b2 * x2 + M.by; z[i] = c0 * x0 + c1 * x1 + c2 * x2; }
  var order = V.order;
  if (d === 3) depthOrder(z, order); else for (i = 0; i < n; i++) order[i] = i;
  for (i = 0; i < n; i++) V.rank[order[i]] = i;
  buildGrid(V);
}
function depthOrder(z, order) {  // far to near: a counting sort over 4096 depth buckets (exact enough for markers)
  var lo = Infinity, hi = -Infinity, i, B = 4096;
  for (i = 0; i < n; i++) { if (z[i] < lo) lo = z[i]; if (z[i] > hi) hi = z[i]; }
  var f = hi > lo ? (B - 1) / (hi - lo) : 0, count = new Uint32Array(B + 1), key = new Uint16Array(n);
  for (i = 0; i < n; i++) { key[i] = Math.floor((z[i] - lo) * f); count[key[i] + 1]++; }
  for (i = 0; i < B; i++) count[i + 1] += count[i];
  for (i = 0; i < n; i++) order[count[key[i]]++] = i;
}
function buildGrid(V) {  // a uniform grid of GRID-px cells over the canvas: the points in each (a counting sort)
  var gw = Math.ceil(V.W / GRID), gh = Math.ceil(V.H / GRID), cells = gw * gh, start = new Int32Array(cells + 1);
  var cell = new Int32Array(n), i;
  for (i = 0; i < n; i++) { var cx = Math.floor(V.sx[i] / GRID), cy = Math.floor(V.sy[i] / GRID);
    cell[i] = cx >= 0 && cy >= 0 && cx < gw && cy < gh ? cy * gw + cx : -1;
    if (cell[i] >= 0) start[cell[i] + 1]++; }
  for (i = 0; i < cells; i++) start[i + 1] += start[i];
  var fill = start.slice(0, cells), items = new Int32Array(start[cells]);
  for (i = 0; i < n; i++) if (cell[i] >= 0) items[fill[cell[i]]++] = i;
  V.gw = gw; V.gh = gh; V.cellStart = start; V.cellItems = items;
}
function pick(V, x, y) {  // the point under (x, y) (CSS px in the view's canvas): of the points whose marker covers it
  // the front-most (the one seen), else the nearest within a few px; null if none
  var r = markerRadius(V), tol = r + 4, best = null, bestD = Infinity, onTop = -1, C = clipOf(V);
  if (x < C.x0 || y < C.y0 || x > C.x1 || y > C.y1) return null;
  var cx0 = Math.max(0, Math.floor((x - tol) / GRID)), cx1 = Math.min(V.gw - 1, Math.floor((x + tol) / GRID));
  var cy0 = Math.max(0, Math.floor((y - tol) / GRID)), cy1 = Math.min(V.gh - 1, Math.floor((y + tol) / GRID));
  for (var cy = cy0; cy <= cy1; cy++) for (var cx = cx0; cx <= cx1; cx++) { var c = cy * V.gw + cx;
    for (var q = V.cellStart[c]; q < V.cellStart[c + 1]; q++) { var i = V.cellItems[q], ex = V.sx[i] - x, ey = V.sy[i] - y,
      dd = ex * ex + ey * ey;
      if (dd > tol * tol) continue;
      if (dd <= (r + 0.5) * (r + 0.5)) { if (V.rank[i] > onTop) { onTop = V.rank[i]; best = i; bestD = -1; } }
      else if (onTop < 0 && dd < bestD) { bestD = dd; best = i; } } }
  return best;
}
function stamp(r) {  // a disc of radius r (device px): pixel offsets and their coverage (0-255; the edge antialiased)
  var R = Math.ceil(r + 0.5), dx = [], dy = [], cov = [];
  for (var y = -R; y <= R; y++) for (var x = -R; x <= R; x++) {
    var c = Math.max(0, Math.min(1, r + 0.5 - Math.sqrt(x * x + y * y)));
    if (c > 0) { dx.push(x); dy.push(y); cov.push(Math.round(c * 255)); } }
  return {dx: Int16Array.from(dx), dy: Int16Array.from(dy), cov: Uint8Array.from(cov), R: R};
}
function clipOf(V) {  // where points are drawn (CSS px): the canvas in 3-D, the frame in 2-D (panned ones hide)
  return V.d === 3 ? {x0: 0, y0: 0, x1: V.W, y1: V.H} : plotArea(V);
}
function raster(V) {  // the points into the points canvas, in draw order (far to near in 3-D)
  var cv = V.points, Wd = cv.width, Hd = cv.height, ctx = cv.getContext("2d"), C = clipOf(V);
  if (!V.img || V.img.width !== Wd || V.img.height !== Hd) V.img = ctx.createImageData(Wd, Hd);
  var px = new Uint32Array(V.img.data.buffer), st = stamp(markerRadius(V) * dpr), m = st.dx.length, R = st.R;
  var X0 = Math.max(0, Math.floor(C.x0 * dpr)), Y0 = Math.max(0, Math.floor(C.y0 * dpr));
  var X1 = Math.min(Wd, Math.ceil(C.x1 * dpr)), Y1 = Math.min(Hd, Math.ceil(C.y1 * dpr));
  px.fill(0);
  for (var q = 0; q < n; q++) { var i = V.order[q], cx = Math.round(V.sx[i] * dpr), cy = Math.round(V.sy[i] * dpr);
    if (cx < X0 - R || cy < Y0 - R || cx >= X1 + R || cy >= Y1 + R) continue;
    var col = PC[i], inside = cx >= X0 + R && cy >= Y0 + R && cx < X1 - R && cy < Y1 - R;
    for (var t = 0; t < m; t++) { var x = cx + st.dx[t], y = cy + st.dy[t];
      if (!inside && (x < X0 || y < Y0 || x >= X1 || y >= Y1)) continue;
      var o = y * Wd + x, a = st.cov[t];
      var dst = px[o];  // full coverage or an empty pixel: no blending
      px[o] = a === 255 ? col : dst === 0 ? ((col & 0xffffff) | (a << 24)) >>> 0 : over(col, a, dst); } }
  ctx.putImageData(V.img, 0, 0);
}
function over(col, a, dst) {  // colour col at coverage a (0-255) over the pixel dst (RGBA, not premultiplied)
  var da = dst >>> 24, fa = a / 255, ba = da / 255 * (1 - fa), oa = fa + ba;
  if (oa <= 0) return 0;
  var r = ((col & 255) * fa + (dst & 255) * ba) / oa, g = ((col >>> 8 & 255) * fa + (dst >>> 8 & 255) * ba) / oa,
    b = ((col >>> 16 & 255) * fa + (dst >>> 16 & 255) * ba) / oa;
  return ((Math.round(oa * 255) << 24) | (Math.round(b) << 16) | (Math.round(g) << 8) | Math.round(r)) >>> 0;
}
function niceTicks(lo, hi, count) {  // round values in [lo, hi], about count of them, and their decimals
  var span = hi - lo; if (!(span > 0)) return {v: [lo], dec: 2};
  var raw = span / count, p = Math.pow(10, Math.floor(Math.log10(raw))), f = raw / p;
  var step = (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p, out = [];
  for (var t = Math.ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step) out.push(Math.abs(t) < step * 1e-9 ? 0 : t);
  return {v: out, dec: Math.max(0, -Math.floor(Math.log10(step) + 1e-9))};
}
function text(ctx, s, x, y, align, base, font) { ctx.font = font || "11px sans-serif"; ctx.textAlign = align;
  ctx.textBaseline = base; ctx.fillText(s, x, y); }
function drawAxes(V) {  // the box (3-D) or the frame (2-D) with ticks and the axis titles; the colour bar
  var ctx = V.axes.getContext("2d"), M = V.map, b = V.box, names = V.spec.axes;
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0); ctx.clearRect(0, 0, V.W, V.H); ctx.fillStyle = "#444";
  if (V.d === 3) drawBox(ctx, V, M, b, names); else drawFrame(ctx, V, M, b, names);
  if (V.v === 1 && numeric) drawColourBar(ctx, V);
}
function drawBox(ctx, V, M, b, names) {
  var corner = function (m) { return [m & 1 ? b.hi[0] : b.lo[0], m & 2 ? b.hi[1] : b.lo[1], m & 4 ? b.hi[2] : b.lo[2]]; };
  var S = [], m, j;
  for (m = 0; m < 8; m++) S.push(toScreen(M, corner(m)));
  ctx.strokeStyle = "#d8d8d8"; ctx.lineWidth = 1; ctx.beginPath();
  for (m = 0; m < 8; m++) for (j = 0; j < 3; j++) if (!(m & (1 << j))) { ctx.moveTo(S[m][0], S[m][1]);
    ctx.lineTo(S[m | (1 << j)][0], S[m | (1 << j)][1]); }
  ctx.stroke();
  var centre = toScreen(M, b.mid);
  for (j = 0; j < 3; j++) {  // each axis on one of its 4 parallel edges: x and y on the bottom face (the nearer
    // edge), z on the edge furthest left on the screen
    var best = null, score = -Infinity;
    for (m = 0; m < 8; m++) { if (m & (1 << j)) continue;
      var a = S[m], e = S[m | (1 << j)], mid3 = corner(m); mid3[j] = b.mid[j];
      var sc = j < 2 ? (m & 4 ? -1e9 : dot(M.az, mid3)) : -(a[0] + e[0]) / 2;
      if (sc > score) { score = sc; best = m; } }
    var p0 = corner(best), s0 = S[best], s1 = S[best | (1 << j)];
    var mx = (s0[0] + s1[0]) / 2, my = (s0[1] + s1[1]) / 2, ox = mx - centre[0], oy = my - centre[1], ol = Math.hypot(ox, oy) || 1;
    ox /= ol; oy /= ol;  // outward, away from the box's centre on the screen
    ctx.strokeStyle = "#666"; ctx.beginPath(); ctx.moveTo(s0[0], s0[1]); ctx.lineTo(s1[0], s1[1]); ctx.stroke();
    var len = Math.hypot(s1[0] - s0[0], s1[1] - s0[1]), ticks = niceTicks(b.lo[j], b.hi[j], Math.max(2, Math.min(5, len / 70)));
    if (len > 50) ticks.v.forEach(function (t) { var p = p0.slice(); p[j] = t; var s = toScreen(M, p);  // a
      // foreshortened axis (seen end-on) gets no ticks: their labels would pile up
      ctx.beginPath(); ctx.moveTo(s[0], s[1]); ctx.lineTo(s[0] + ox * 4, s[1] + oy * 4); ctx.stroke();
      text(ctx, t.toFixed(ticks.dec), s[0] + ox * 14, s[1] + oy * 12, "center", "middle"); });
    ctx.font = "bold 12px sans-serif";  // the title kept whole inside the canvas: clamped by its own half width
    var hw = ctx.measureText(names[j]).width / 2 + 3;
    text(ctx, names[j], Math.max(hw, Math.min(V.W - hw, mx + ox * 34)), Math.max(10, Math.min(V.H - 10, my + oy * 30)),
      "center", "middle", "bold 12px sans-serif");
  }
}
function drawFrame(ctx, V, M, b, names) {
  var P = plotArea(V), fx = M.ax[0], fy = M.ay[1];
  var xlo = (P.x0 - M.bx) / fx, xhi = (P.x1 - M.bx) / fx, ylo = (P.y1 - M.by) / fy, yhi = (P.y0 - M.by) / fy;  // visible
  ctx.strokeStyle = "#eee"; ctx.lineWidth = 1;
  var tx = niceTicks(xlo, xhi, 6), ty = niceTicks(ylo, yhi, 6);
  ctx.beginPath();
  tx.v.forEach(function (t) { var X = fx * t + M.bx; ctx.moveTo(X, P.y0); ctx.lineTo(X, P.y1); });
  ty.v.forEach(function (t) { var Y = fy * t + M.by; ctx.moveTo(P.x0, Y); ctx.lineTo(P.x1, Y); });
  ctx.stroke();
  ctx.strokeStyle = "#666"; ctx.strokeRect(P.x0, P.y0, P.x1 - P.x0, P.y1 - P.y0);
  tx.v.forEach(function (t) { text(ctx, t.toFixed(tx.dec), fx * t + M.bx, P.y1 + 4, "center", "top"); });
  ty.v.forEach(function (t) { text(ctx, t.toFixed(ty.dec), P.x0 - 4, fy * t + M.by, "right", "middle"); });
  text(ctx, names[0], (P.x0 + P.x1) / 2, P.y1 + 22, "center", "top", "bold 12px sans-serif");
  ctx.save(); ctx.translate(14, (P.y0 + P.y1) / 2); ctx.rotate(-PI / 2);
  text(ctx, names[1], 0, 0, "center", "middle", "bold 12px sans-serif"); ctx.restore();
}
function drawColourBar(ctx, V) {  // Viridis from the colouring's min (bottom) to its max (top), 60 % of the height
  var x = V.W - 70, w = 14, y0 = V.H * 0.2, y1 = V.H * 0.8, g = ctx.createLinearGradient(0, y1, 0, y0);
  D.viridis.forEach(function (c, q) { g.addColorStop(q / (D.viridis.length - 1), c); });
  ctx.fillStyle = g; ctx.fillRect(x, y0, w, y1 - y0); ctx.strokeStyle = "#666"; ctx.strokeRect(x, y0, w, y1 - y0);
  ctx.fillStyle = "#444";
  var t = niceTicks(numeric.lo, numeric.hi, 5);
  t.v.forEach(function (v) { var y = y1 - (numeric.hi > numeric.lo ? (v - numeric.lo) / (numeric.hi - numeric.lo) : 0) * (y1 - y0);
    ctx.beginPath(); ctx.moveTo(x + w, y); ctx.lineTo(x + w + 3, y); ctx.stroke();
    text(ctx, v.toFixed(t.dec), x + w + 5, y, "left", "middle"); });
  text(ctx, numeric.title, V.W - 4, y0 - 10, "right", "bottom", "bold 11px sans-serif");
}
function drawMarks(V) {  // the selected point (black) joined to its neighbours (yellow), the point under the pointer
  // (magenta), the sliders' state (cyan, learned view only), over the points
  var ctx = V.top.getContext("2d"), M = V.map, d = V.d;
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0); ctx.clearRect(0, 0, V.W, V.H);
  var C = clipOf(V); ctx.save(); ctx.beginPath(); ctx.rect(C.x0, C.y0, C.x1 - C.x0, C.y1 - C.y0); ctx.clip();
  function at(i) { return [V.sx[i], V.sy[i]]; }
  function disc(p, r, fill) { ctx.beginPath(); ctx.arc(p[0], p[1], r, 0, 2 * PI); ctx.fillStyle = fill; ctx.fill();
    ctx.lineWidth = 1; ctx.strokeStyle = "#333"; ctx.stroke(); }
  if (marks.pick.length) { var s = at(marks.pick[0]);
    ctx.strokeStyle = "#000"; ctx.lineWidth = d === 3 ? 2 : 1.5; ctx.beginPath();
    marks.pick.slice(1).forEach(function (j) { var p = at(j); ctx.moveTo(s[0], s[1]); ctx.lineTo(p[0], p[1]); }); ctx.stroke();
    marks.pick.slice(1).forEach(function (j) { disc(at(j), 4.5, "#ffd400"); });
    disc(s, 4.5, "#000000"); }
  if (marks.hover !== null) disc(at(marks.hover), 4.5, "#ff00ff");
  if (V.v === 0 && cursor) disc(toScreen(M, cursor), 5.5, "#00c8ff");
  ctx.restore();
}
var views = [makeView(0), makeView(1)], rafPending = false;
function invalidate(V, bits) { V.dirty |= bits; if (!rafPending) { rafPending = true; requestAnimationFrame(flush); } }
function flush() {  // redraws coalesced: whatever changed since the last frame, once
  rafPending = false;
  views.forEach(function (V) { var b = V.dirty; V.dirty = 0;
    if (!V.map) b |= PROJ;  // nothing drawn can precede the first projection
    if (b & PROJ) project(V);
    if (b & (PROJ | POINTS)) raster(V);
    if (b & (PROJ | AXES)) drawAxes(V);
    if (b & (PROJ | MARKS)) drawMarks(V); });
}
function redrawMarks() { views.forEach(function (V) { invalidate(V, MARKS); }); }
function hexColour(h) { var r = parseInt(h.slice(1, 3), 16), g = parseInt(h.slice(3, 5), 16), b = parseInt(h.slice(5, 7), 16);
  return ((255 << 24) | (b << 16) | (g << 8) | r) >>> 0; }
var VIR = D.viridis.map(hexColour);
function viridis(t) {  // t in [0, 1] -> the packed colour, linear between the 17 stops
  var x = Math.max(0, Math.min(1, t)) * (VIR.length - 1), q = Math.min(VIR.length - 2, Math.floor(x)), f = x - q, a = VIR[q], b = VIR[q + 1];
  function ch(s) { return Math.round((a >>> s & 255) * (1 - f) + (b >>> s & 255) * f); }
  return ((255 << 24) | (ch(16) << 16) | (ch(8) << 8) | ch(0)) >>> 0;
}
// the pointer: drag to orbit (3-D) or pan (2-D; shift-drag pans in 3-D too), wheel to zoom about the pointer,
// double-click or "reset view" to go back; hover and click pick the nearest point in screen space
var pointer = null, hoverAt = null, hoverRaf = false;
function local(V, e) { var r = V.top.getBoundingClientRect(); return [e.clientX - r.left, e.clientY - r.top]; }
function rotate(V, dAz, dEl) { V.cam.az += dAz; V.cam.el = Math.max(-PI / 2 + 1e-3, Math.min(PI / 2 - 1e-3, V.cam.el + dEl)); invalidate(V, ALL); }
function resetView(V) { V.cam = Object.assign({}, DEFAULT_CAM); invalidate(V, ALL); }
views.forEach(function (V) {
  var t = V.top;
  t.addEventListener("pointerdown", function (e) { var p = local(V, e);
    pointer = {V: V, x0: p[0], y0: p[1], x: p[0], y: p[1], drag: false, pan: V.d === 2 || e.shiftKey || e.button !== 0};
    t.setPointerCapture(e.pointerId); });
  t.addEventListener("pointermove", function (e) { var p = local(V, e);
    if (pointer && pointer.V === V) {
      if (!pointer.drag && Math.hypot(p[0] - pointer.x0, p[1] - pointer.y0) > 3) pointer.drag = true;
      if (pointer.drag) { var dx = p[0] - pointer.x, dy = p[1] - pointer.y;
        if (pointer.pan) { V.cam.panX += dx; V.cam.panY += dy; invalidate(V, ALL); } else rotate(V, -dx * 0.008, dy * 0.008); }
      pointer.x = p[0]; pointer.y = p[1]; return; }
    hoverAt = [V, p[0], p[1]];
    if (!hoverRaf) { hoverRaf = true; requestAnimationFrame(function () { hoverRaf = false;
      var i = pick(hoverAt[0], hoverAt[1], hoverAt[2]); if (i !== null && i !== marks.hover) hover(i); }); } });
  t.addEventListener("pointerup", function (e) { var p = local(V, e), was = pointer; pointer = null;
    if (was && was.V === V && !was.drag) { var i = pick(V, p[0], p[1]); if (i !== null) { select(i); traverseFrom(i); } } });
  t.addEventListener("wheel", function (e) { e.preventDefault(); var p = local(V, e), f = Math.exp(-e.deltaY * 0.0015), M = V.map;
    V.cam.zoom *= f;  // about the pointer: the point under it stays (the map is linear in zoom about the centre)
    V.cam.panX = (p[0] - M.cx + V.cam.panX) - (p[0] - M.cx) * f; V.cam.panY = (p[1] - M.cy + V.cam.panY) - (p[1] - M.cy) * f;
    invalidate(V, ALL); }, {passive: false});
  t.addEventListener("dblclick", function () { resetView(V); });
  t.addEventListener("contextmenu", function (e) { e.preventDefault(); });  // right-drag pans: no menu
  V.el.querySelector(".view-reset").addEventListener("click", function () { resetView(V); });
  V.el.querySelector(".view-reset").textContent = V.d === 3 ? "reset view" : "reset zoom";
});
views.forEach(function (V) { layout(V); invalidate(V, ALL); });
if (window.ResizeObserver) new ResizeObserver(function () { views.forEach(function (V) {  // a resized window: refit
  // (not on the observer's first call, at start: the views were just laid out, a relayout would clear them)
  var r = V.axes.parentNode.getBoundingClientRect();
  if (Math.round(r.width) !== V.W || Math.round(r.height) !== V.H) { layout(V); invalidate(V, ALL); } }); })
  .observe(document.getElementById("viewer-plotbox"));
var frame = document.getElementById("viewer-frame"), fctx = frame.getContext("2d", {willReadFrequently: true});
function drawThumb(ctx, t, w, h) {
  var per = D.atlas_cols * D.atlas_cols, sh = sheets[Math.floor(t / per)], j = t % per, s = D.thumb_size;
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(sh, (j % D.atlas_cols) * s, Math.floor(j / D.atlas_cols) * s, s, s, 0, 0, w, h);
}
function label(i) { return "frame " + IDX[i] + " (sequence " + EP[i] + ", step " + ST[i] + ", reward " + RW[i] +
  (VAL ? (VAL[i] ? ", validation" : ", training") : "") + ")"; }
// colouring
var sel = document.getElementById("viewer-colour"), legend = document.getElementById("viewer-legend");
var opts = [["reward", "reward"], ["sequence", "sequence"], ["step", "step"]];
if (VAL) opts.push(["split", "split (training / validation)"]);
D.gt_names.forEach(function (nm, j) { opts.push(["gt" + j, "ground truth: " + nm]); });
opts.forEach(function (o) { var e = document.createElement("option"); e.value = o[0]; e.textContent = o[1]; sel.appendChild(e); });
function swatches(items) { legend.innerHTML = ""; items.forEach(function (it) {
  var sp = document.createElement("span"), sw = document.createElement("i"); sw.style.background = it[0];
  sp.appendChild(sw); sp.appendChild(document.createTextNode(it[1])); legend.appendChild(sp); }); }
function rewardLabel(r) { var t = D.reward_labels[String(r)]; return "reward " + r + (t ? ": " + t : ""); }
function colour(what) {  // every point's colour, both views: categorical (a legend) or numeric (Viridis, a colour bar)
  var i, cache = {}, hex = function (h) { return cache[h] || (cache[h] = hexColour(h)); }, vals = null;
  var o = opts.filter(function (p) { return p[0] === what; })[0];
  if (!o) throw new Error("colour: no colouring " + what);
  sel.value = what; numeric = null;
  if (what === "reward") { for (i = 0; i < n; i++) PC[i] = hex(rewardColour(RW[i]));
    var seen = {}; for (i = 0; i < n; i++) seen[RW[i]] = 1;
    swatches(Object.keys(seen).map(Number).sort(function (a, b) { return a - b; }).map(function (r) {
      return [rewardColour(r), rewardLabel(r)]; })); }
  else if (what === "sequence") { for (i = 0; i < n; i++) PC[i] = hex(D.sequence_colors[((EP[i] % 20) + 20) % 20]);
    legend.textContent = "20 colours, cycled over the sequences"; }
  else if (what === "split") { for (i = 0; i < n; i++) PC[i] = hex(VAL[i] ? "#d62728" : "#1f77b4");
    swatches([["#1f77b4", "training"], ["#d62728", "validation"]]); }
  else { vals = new Float32Array(n);
    if (what === "step") for (i = 0; i < n; i++) vals[i] = ST[i];
    else { var j = Number(what.slice(2)); for (i = 0; i < n; i++) vals[i] = GT[i * D.D + j]; }
    var lo = Infinity, hi = -Infinity; for (i = 0; i < n; i++) { if (vals[i] < lo) lo = vals[i]; if (vals[i] > hi) hi = vals[i]; }
    for (i = 0; i < n; i++) PC[i] = viridis(hi > lo ? (vals[i] - lo) / (hi - lo) : 0.5);
    numeric = {lo: lo, hi: hi, title: o[1]};  // the scale's ends: the data's, as before issue 40
    legend.textContent = ""; }
  invalidate(views[0], POINTS); invalidate(views[1], ALL);  // the colour bar takes room in the ground-truth view
}
sel.addEventListener("change", function () { colour(sel.value); });
colour("reward");  // the page's first colouring
flush();
viewerMark("figure");
// the point under the pointer
var hoverInfo = document.getElementById("viewer-hover-info");
function showFrame(i) {
  var t = TH[i], own = TST[t] === ST[i];
  drawThumb(fctx, t, frame.width, frame.height);
  hoverInfo.textContent = label(i) + (own ? "" : "; frame shown: step " + TST[t] + ", the nearest embedded one");
}
function hover(i) { showFrame(i); marks.hover = i; redrawMarks(); }
// selection: the point and its k nearest neighbours in learned space
var pickInfo = document.getElementById("viewer-pick-info"), nbBox = document.getElementById("viewer-neighbours");
var picked = null;
function sqGt(i, j) { var s = 0; for (var c = 0; c < D.D; c++) { var e = GT[i * D.D + c] - GT[j * D.D + c]; s += e * e; } return s; }
function select(i) {
  var nb = Array.prototype.slice.call(NN, i * k, i * k + k), mean = 0;
  picked = i;
  marks.pick = [i].concat(nb); redrawMarks();
  nbBox.innerHTML = "";
  [i].concat(nb).forEach(function (j, r) {
    var box = document.createElement("div"), cv = document.createElement("canvas"), cap = document.createElement("div");
    box.className = "nb"; cv.width = D.thumb_size; cv.height = D.thumb_size; drawThumb(cv.getContext("2d"), TH[j], cv.width, cv.height);
    var sq = r > 0 ? sqGt(i, j) : 0; mean += sq;
    cap.textContent = r === 0 ? "selected" : "nn " + r + ": " + sq.toPrecision(3);
    box.title = label(j); box.appendChild(cv); box.appendChild(cap); nbBox.appendChild(box);
  });
  mean /= k;
  pickInfo.textContent = label(i) + ". Its " + k + " nearest neighbours in learned space (yellow, joined to it in both " +
    "views; it is black), with their squared ground-truth distance; mean " + mean.toPrecision(3) + " (this frame's KNN-MSE term; " +
    "KNN-MSE over the plotted points " + D.knn_mse.toPrecision(3) + ")";
  showFrame(i);
}
function clearSel() { marks.pick = []; redrawMarks(); picked = null;
  nbBox.innerHTML = ""; pickInfo.textContent = "(click a point)"; }
document.getElementById("viewer-clear").addEventListener("click", clearSel);
// the latent traversal: one slider per state dimension over its observed range
var T = D.traverse, S = A.states, dd = D.d, z = null, sliders = [], decodeState = null;
var box = document.getElementById("viewer-traverse"), tvInfo = document.getElementById("viewer-traverse-info");
var nearCv = document.getElementById("viewer-nearest"), decCv = document.getElementById("viewer-decoded");
function makeDecoder(spec) {  // the exported ConvDecoder (srl/report/decoder_export.py): FC + ReLU, transposed convs
  function deq(q, mult, rowLen, perRow) {  // int8 -> float32; perRow: the scale's index is i / rowLen, else i % rowLen
    var w = new Float32Array(q.length);
    for (var i = 0; i < q.length; i++) w[i] = q[i] * mult[perRow ? Math.floor(i / rowLen) : i % rowLen];
    return w;
  }
  var c0 = spec.columns[0], din = spec.columns[1] - c0, s0 = spec.start, ch = spec.channels;
  var fcW = deq(A.dec_fc_q, A.dec_fc_mult, din, true), fcB = A.dec_fc_bias;
  var layers = spec.layers.map(function (l, i) { return {l: l, w: deq(A["dec_l" + i + "_q"], A["dec_l" + i + "_mult"], l.out, false),
    b: A["dec_l" + i + "_bias"]}; });
  return function (state) {  // full state (d,) -> RGB bytes (H * W * 3), rows of pixels
    var x = new Float32Array(s0 * s0 * ch), o, i, c, nOut = ch * s0 * s0;
    for (o = 0; o < nOut; o++) { var acc = fcB[o];
      for (i = 0; i < din; i++) acc += fcW[o * din + i] * state[c0 + i];
      c = Math.floor(o / (s0 * s0)); x[(o % (s0 * s0)) * ch + c] = acc > 0 ? acc : 0; }  // CHW -> HWC
    var H = s0, W = s0;
    layers.forEach(function (Ly) {
      var l = Ly.l, Ci = l.in, Co = l.out, kk = l.k, st = l.stride, pd = l.pad, w = Ly.w;
      var Ho = (H - 1) * st - 2 * pd + kk, Wo = (W - 1) * st - 2 * pd + kk, y = new Float32Array(Ho * Wo * Co);
      for (var iy = 0; iy < H; iy++) for (var ix = 0; ix < W; ix++) { var ib = (iy * W + ix) * Ci;
        for (var ci = 0; ci < Ci; ci++) { var v = x[ib + ci]; if (v === 0) continue;
          for (var ky = 0; ky < kk; ky++) { var oy = iy * st - pd + ky; if (oy < 0 || oy >= Ho) continue;
            for (var kx = 0; kx < kk; kx++) { var ox = ix * st - pd + kx; if (ox < 0 || ox >= Wo) continue;
              var ob = (oy * Wo + ox) * Co, wb = ((ci * kk + ky) * kk + kx) * Co;
              for (var co = 0; co < Co; co++) y[ob + co] += v * w[wb + co]; } } } }
      for (var p = 0; p < Ho * Wo; p++) for (var cc = 0; cc < Co; cc++) { var t = y[p * Co + cc] + Ly.b[cc];
        y[p * Co + cc] = l.act === "relu" ? (t > 0 ? t : 0) : l.act === "tanh" ? Math.tanh(t) : t; }
      x = y; H = Ho; W = Wo;
    });
    var out = new Uint8Array(H * W * 3);
    for (var q = 0; q < H * W; q++) for (c = 0; c < 3; c++)
      out[q * 3 + c] = Math.min(255, Math.max(0, Math.round((x[q * 3 + c] * A.dec_post_mult[c] + A.dec_post_bias[c]) * 255)));
    out.size = H; return out;
  };
}
function nearest(state) {  // the plotted point nearest to state in the learned space (all d dimensions)
  var best = -1, bd = Infinity;
  for (var i = 0; i < n; i++) { var s = 0; for (var c = 0; c < dd; c++) { var e = S[i * dd + c] - state[c]; s += e * e; }
    if (s < bd) { bd = s; best = i; } }
  return [best, Math.sqrt(bd)];
}
var cursorDims = A.proj_w ? A.proj_w.length / dd : 0;
function drawTraverse() {  // the decoded and the nearest frame, and the sliders' state in the learned view (a marks
  // redraw, cheap: it follows the slider while it is dragged)
  var nb = nearest(z), i = nb[0];
  drawThumb(nearCv.getContext("2d"), TH[i], nearCv.width, nearCv.height);
  tvInfo.textContent = "state (" + Array.prototype.map.call(z, function (v) { return v.toPrecision(3); }).join(", ") +
    "); nearest frame: " + label(i) + ", at distance " + nb[1].toPrecision(3) + " in learned space";
  nearCv.setAttribute("data-frame", String(IDX[i]));
  if (decodeState) { var px = decodeState(z), ctx = decCv.getContext("2d"), img = ctx.createImageData(px.size, px.size);
    for (var q = 0; q < px.size * px.size; q++) { img.data[q * 4] = px[q * 3]; img.data[q * 4 + 1] = px[q * 3 + 1];
      img.data[q * 4 + 2] = px[q * 3 + 2]; img.data[q * 4 + 3] = 255; }
    ctx.putImageData(img, 0, 0); }
  if (cursor) {  // the sliders' state in the learned view: (z - mean) W, as the page projects
    for (var c = 0; c < cursorDims; c++) { var s = 0; for (var j = 0; j < dd; j++) s += (z[j] - A.proj_mean[j]) * A.proj_w[j * cursorDims + c];
      cursor[c] = s; }
    redrawMarks(); }
}
var tvScheduled = false;
function readSliders() { sliders.forEach(function (sl, j) { z[j] = Number(sl.value); sl.nextSibling.textContent = " " + z[j].toPrecision(3); }); }
function onSlide() { readSliders();
  if (tvScheduled) return; tvScheduled = true;
  requestAnimationFrame(function () { tvScheduled = false; drawTraverse(); }); }
function onRelease() { readSliders(); drawTraverse(); }
function traverseFrom(i) { if (!T) return; sliders.forEach(function (sl, j) { sl.value = S[i * dd + j]; }); onRelease(); }
function setSlider(j, v) { sliders[j].value = v; readSliders(); drawTraverse(); }
if (T) {
  z = new Float32Array(dd);
  var sbox = document.getElementById("viewer-sliders");
  for (var j = 0; j < dd; j++) {
    var lab = document.createElement("label"), sl = document.createElement("input"), val = document.createElement("span");
    sl.type = "range"; sl.min = T.lo[j]; sl.max = T.hi[j]; sl.step = ((T.hi[j] - T.lo[j]) / 200) || 1;
    sl.value = S[j]; sl.id = "viewer-slider-" + j; sl.addEventListener("input", onSlide);
    sl.addEventListener("change", onRelease);
    lab.appendChild(document.createTextNode("s" + (j + 1) + " ")); lab.appendChild(sl); lab.appendChild(val);
    sbox.appendChild(lab); sliders.push(sl); z[j] = Number(sl.value);
  }
  if (T.decoder) { decodeState = makeDecoder(T.decoder); decCv.width = decCv.height = T.decoder.image_size;
    var cols = T.decoder.columns; if (cols[1] - cols[0] < dd)  // a split state: the decoder reads its slice
      document.getElementById("viewer-traverse-what").textContent += " (the decoder reads s" + (cols[0] + 1) +
        (cols[1] - cols[0] > 1 ? "-s" + cols[1] : "") + ")"; }
  else document.getElementById("viewer-decoded-box").style.display = "none";
  nearCv.width = nearCv.height = D.thumb_size;
  document.getElementById("viewer-from-pick").addEventListener("click", function () { if (picked !== null) traverseFrom(picked); });
} else { document.getElementById("viewer-sliders").style.display = "none";
  document.getElementById("viewer-from-pick").style.display = "none";
  nearCv.parentNode.style.display = "none"; document.getElementById("viewer-decoded-box").style.display = "none"; }
function canvasSum(cv) { var a = cv.getContext("2d").getImageData(0, 0, cv.width, cv.height).data, s = 0;
  for (var q = 0; q < a.length; q++) s = (s * 31 + a[q]) % 1000000007; return s; }
function camera(v, set) {  // view v's camera (set: the fields to change, then drawn), with its map's scale and centre
  var V = views[v]; if (set) { Object.assign(V.cam, set); invalidate(V, ALL); }
  flush(); var M = V.map;
  return Object.assign({}, V.cam, {scale: M.s, unit: M.unit, centre: [M.cx, M.cy], width: V.W, height: V.H,
    radius: markerRadius(V)});
}
window.viewer = {hover: hover, select: select, clear: clearSel, colour: colour, data: D, arrays: A, setSlider: setSlider,
  decode: decodeState ? function (state) { return Array.from(decodeState(Float32Array.from(state))); } : null,
  // the renderer, for tests and tools: canvas CSS px of view v (0: learned, 1: ground truth)
  pick: function (v, x, y) { flush(); return pick(views[v], x, y); },
  project: function (v, i) { flush(); return [views[v].sx[i], views[v].sy[i]]; },
  rotate: function (v, dAz, dEl) { rotate(views[v], dAz, dEl); return camera(v); },
  camera: camera, reset: function (v) { resetView(views[v]); return camera(v); }, draw: flush,
  markerRadius: function (r) { radius = r; views.forEach(function (V) { invalidate(V, ALL); }); flush(); }};
function ready() {  // drawn and the frames decoded: the load time ends here (the self-test below is timed apart)
  var status = document.getElementById("viewer-status");
  if (status.getAttribute("data-state") === "error") return;
  if (T) drawTraverse();
  viewerMark("ready");
  var loadMs = performance.now();
  if (location.hash.indexOf("selftest") >= 0) {  // the browser test: hover and select a point (#selftest&point=i)
    var t0 = performance.now(), m = location.hash.match(/point=(\d+)/), p0 = m ? Number(m[1]) % n : 0;
    hover(p0); select(p0); flush();  // the marks drawn too (else left to the next frame)
    var px = fctx.getImageData(frame.width / 2, frame.height / 2, 1, 1).data;
    status.setAttribute("data-frame-pixel", px[0] + "," + px[1] + "," + px[2] + "," + px[3]);
    status.setAttribute("data-selftest-ms", (performance.now() - t0).toFixed(1));
    var t2 = performance.now();  // one full redraw of both views, as each step of an orbit drag makes
    views.forEach(function (V) { V.cam.az += 0.05; invalidate(V, ALL); }); flush();
    status.setAttribute("data-redraw-ms", (performance.now() - t2).toFixed(1));
    views.forEach(function (V) { V.cam.az -= 0.05; invalidate(V, ALL); }); flush();
    if (T) {  // move the first slider from its low end to its high end: the decoded and the nearest frame follow
      var tv = {}, t1 = performance.now();
      setSlider(0, T.lo[0]); tv.before = {decoded: decodeState ? canvasSum(decCv) : null, nearest: nearCv.getAttribute("data-frame")};
      setSlider(0, T.hi[0]); tv.after = {decoded: decodeState ? canvasSum(decCv) : null, nearest: nearCv.getAttribute("data-frame")};
      tv.ms = (performance.now() - t1) / 2;
      status.setAttribute("data-traverse", JSON.stringify(tv));
    }
  }
  status.setAttribute("data-marks", JSON.stringify(window.viewerMarks));
  status.setAttribute("data-load-ms", loadMs.toFixed(0));
  status.setAttribute("data-state", "ready");
  status.textContent = "viewer-ready (" + n + " points, " + loadMs.toFixed(0) + " ms after navigation)";
}
await sheetsDecoded;
viewerMark("sheets");
ready();
})().catch(function (e) { viewerFail(e && (e.stack || e.message) || e); });
