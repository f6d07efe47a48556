// viewer.html's script (srl/report/viewer.py writes it at the end of the page). Unzips plotly.js (the vendored gl3d
// bundle) and the arrays (DecompressionStream: nothing is fetched), draws the figure, links the two views, shows the
// frame of the point under the pointer, highlights a clicked point's k nearest neighbours in learned space, and runs
// the latent traversal: sliders over the state, the run's decoder in plain JS (int8 weights) and the nearest frame.
(async function () {
var D = JSON.parse(document.getElementById("viewer-data").textContent);
var sheets = []; for (var i = 0; i < D.n_sheets; i++) sheets.push(document.getElementById("viewer-sheet-" + i));
var sheetsDecoded = Promise.all(sheets.map(function (s) {  // started first: the frames decode off the main thread
  return s.decode ? s.decode().catch(function () {}) : null; }));  // while plotly.js is parsed and draws
function gunzip(id) {  // the base64 of a gzip, in a <script type="application/octet-stream">, as an ArrayBuffer
  var s = atob(document.getElementById(id).textContent), u = new Uint8Array(s.length);
  for (var i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
  return new Response(new Blob([u]).stream().pipeThrough(new DecompressionStream("gzip"))).arrayBuffer();
}
var TYPES = {"<f4": Float32Array, "<i4": Int32Array, "<u2": Uint16Array, "|u1": Uint8Array, "|i1": Int8Array};
var bufs = await Promise.all([gunzip("viewer-plotly"), gunzip("viewer-arrays")]);
var tag = document.createElement("script");
tag.textContent = new TextDecoder().decode(bufs[0]);
document.head.appendChild(tag);  // an inline script: runs now, defines window.Plotly
viewerMark("plotly.js");
var A = {};
Object.keys(D.arrays).forEach(function (name) { var e = D.arrays[name]; A[name] = new TYPES[e[1]](bufs[1], e[0], e[2]); });
var n = D.n, k = D.k, L = A.learned || A.states, G = A.gview || A.gt, GT = A.gt, EP = A.episode, ST = A.step, RW = A.reward;
var IDX = A.index, NN = A.nn, VAL = A.val || null, TH = A.thumb_of, TST = A.thumb_step;
var dims = [D.three[0] ? 3 : 2, D.three[1] ? 3 : 2], views = [L, G];
var gd = document.getElementById("viewer-plot");
function rewardColour(r) { return D.reward_colors[String(r)] || D.other_reward; }
function column(a, d, j) { var o = new Float32Array(n); for (var i = 0; i < n; i++) o[i] = a[i * d + j]; return o; }
var fig = D.figure, first = new Array(n);
for (i = 0; i < n; i++) first[i] = rewardColour(RW[i]);  // the page's first colouring: by reward
[0, 1].forEach(function (v) { var t = fig.data[v];
  t.x = column(views[v], dims[v], 0); t.y = column(views[v], dims[v], 1); if (dims[v] === 3) t.z = column(views[v], 3, 2);
  t.marker.color = first; });
var cursor = D.traverse && A.proj_w ? Array.prototype.slice.call(L, 0, dims[0]) : null;  // the sliders' state (point 0's)
if (cursor) { var c2 = fig.data[2]; c2.x = [cursor[0]]; c2.y = [cursor[1]]; if (dims[0] === 3) c2.z = [cursor[2]];
  c2.marker.color = ["#00c8ff"]; c2.marker.size = [dims[0] === 3 ? 10 : 14]; }
await Plotly.newPlot(gd, fig.data, fig.layout, D.config);
viewerMark("figure");
var frame = document.getElementById("viewer-frame"), fctx = frame.getContext("2d", {willReadFrequently: true});
function drawThumb(ctx, t, w, h) {
  var per = D.atlas_cols * D.atlas_cols, sh = sheets[Math.floor(t / per)], j = t % per, s = D.thumb_size;
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(sh, (j % D.atlas_cols) * s, Math.floor(j / D.atlas_cols) * s, s, s, 0, 0, w, h);
}
function label(i) { return "frame " + IDX[i] + " (sequence " + EP[i] + ", step " + ST[i] + ", reward " + RW[i] +
  (VAL ? (VAL[i] ? ", validation" : ", training") : "") + ")"; }
// the marks: one lines+markers trace per view (2: learned, 3: ground truth): the selected point (black) joined to
// its neighbours (yellow), the point under the pointer (magenta), the sliders' state (cyan, learned view only);
// one trace, not one per kind: each scatter3d trace costs the page's start-up time
var marks = {pick: [], hover: null};
function redrawMarks() {
  var u = {x: [], y: [], z: [], "marker.color": [], "marker.size": []};
  [0, 1].forEach(function (v) {
    var d = dims[v], pts = [], col = [], size = [], big = d === 3 ? 1 : 1.4;
    function add(p, c, sz) { pts.push(p); col.push(c); size.push(sz * big); }
    function at(i) { return Array.prototype.slice.call(views[v], i * d, i * d + d); }
    var gap = [null, null, null].slice(0, d);
    if (marks.pick.length) { var i = marks.pick[0];
      marks.pick.slice(1).forEach(function (j) { add(at(i), "#000000", 9); add(at(j), "#ffd400", 9); add(gap, "#000000", 1); }); }
    if (marks.hover !== null) { add(gap, "#000000", 1); add(at(marks.hover), "#ff00ff", 8); }
    if (v === 0 && cursor) { add(gap, "#000000", 1); add(cursor, "#00c8ff", 10); }
    u.x.push(pts.map(function (p) { return p[0]; })); u.y.push(pts.map(function (p) { return p[1]; }));
    u.z.push(d === 3 ? pts.map(function (p) { return p[2]; }) : []);
    u["marker.color"].push(col); u["marker.size"].push(size);
  });
  return Plotly.restyle(gd, u, [2, 3]);
}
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
function colour(what, legendOnly) {  // legendOnly: the figure already has these colours (the first, reward)
  var c = new Array(n), numeric = null, i;
  if (what === "reward") { for (i = 0; i < n; i++) c[i] = rewardColour(RW[i]);
    var seen = {}; for (i = 0; i < n; i++) seen[RW[i]] = 1;
    swatches(Object.keys(seen).map(Number).sort(function (a, b) { return a - b; }).map(function (r) {
      return [rewardColour(r), rewardLabel(r)]; })); }
  else if (what === "sequence") { for (i = 0; i < n; i++) c[i] = D.sequence_colors[((EP[i] % 20) + 20) % 20];
    legend.textContent = "20 colours, cycled over the sequences"; }
  else if (what === "split") { for (i = 0; i < n; i++) c[i] = VAL[i] ? "#d62728" : "#1f77b4";
    swatches([["#1f77b4", "training"], ["#d62728", "validation"]]); }
  else { numeric = new Array(n);
    if (what === "step") for (i = 0; i < n; i++) numeric[i] = ST[i];
    else { var j = Number(what.slice(2)); for (i = 0; i < n; i++) numeric[i] = GT[i * D.D + j]; }
    legend.textContent = ""; }
  var upd = numeric ? {"marker.color": [numeric, numeric], "marker.colorscale": "Viridis", "marker.showscale": [false, true],
      "marker.colorbar.title.text": sel.options[sel.selectedIndex].text, "marker.colorbar.len": 0.6}
    : {"marker.color": [c, c], "marker.showscale": [false, false]};
  return legendOnly ? null : Plotly.restyle(gd, upd, [0, 1]);
}
sel.addEventListener("change", function () { colour(sel.value); });
// the point under the pointer
var hoverInfo = document.getElementById("viewer-hover-info"), pendingHover = null, hoverScheduled = false;
function showFrame(i) {
  var t = TH[i], own = TST[t] === ST[i];
  drawThumb(fctx, t, frame.width, frame.height);
  hoverInfo.textContent = label(i) + (own ? "" : "; frame shown: step " + TST[t] + ", the nearest embedded one");
}
function hover(i) {
  showFrame(i); pendingHover = i;
  if (hoverScheduled) return; hoverScheduled = true;
  requestAnimationFrame(function () { hoverScheduled = false; var j = pendingHover;
    marks.hover = j; redrawMarks(); });
}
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
function pointOf(e) { var p = e && e.points && e.points[0]; return p && p.curveNumber < 2 ? p.pointNumber : null; }
gd.on("plotly_hover", function (e) { var i = pointOf(e); if (i !== null) hover(i); });
gd.on("plotly_click", function (e) { var i = pointOf(e); if (i !== null) { select(i); traverseFrom(i); } });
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
function drawTraverse(withCursor) {  // the frames; withCursor: the state in the learned view too (a restyle: it
  // redraws both scenes, slow in software WebGL at 20k points, so dragging a slider moves it only on release)
  var nb = nearest(z), i = nb[0];
  drawThumb(nearCv.getContext("2d"), TH[i], nearCv.width, nearCv.height);
  tvInfo.textContent = "state (" + Array.prototype.map.call(z, function (v) { return v.toPrecision(3); }).join(", ") +
    "); nearest frame: " + label(i) + ", at distance " + nb[1].toPrecision(3) + " in learned space";
  nearCv.setAttribute("data-frame", String(IDX[i]));
  if (decodeState) { var px = decodeState(z), ctx = decCv.getContext("2d"), img = ctx.createImageData(px.size, px.size);
    for (var q = 0; q < px.size * px.size; q++) { img.data[q * 4] = px[q * 3]; img.data[q * 4 + 1] = px[q * 3 + 1];
      img.data[q * 4 + 2] = px[q * 3 + 2]; img.data[q * 4 + 3] = 255; }
    ctx.putImageData(img, 0, 0); }
  if (cursor && withCursor) {  // the sliders' state in the learned view: (z - mean) W, as the page projects
    for (var c = 0; c < cursorDims; c++) { var s = 0; for (var j = 0; j < dd; j++) s += (z[j] - A.proj_mean[j]) * A.proj_w[j * cursorDims + c];
      cursor[c] = s; }
    redrawMarks(); }
}
var tvScheduled = false;
function readSliders() { sliders.forEach(function (sl, j) { z[j] = Number(sl.value); sl.nextSibling.textContent = " " + z[j].toPrecision(3); }); }
function onSlide() { readSliders();
  if (tvScheduled) return; tvScheduled = true;
  requestAnimationFrame(function () { tvScheduled = false; drawTraverse(false); }); }
function onRelease() { readSliders(); drawTraverse(true); }
function traverseFrom(i) { if (!T) return; sliders.forEach(function (sl, j) { sl.value = S[i * dd + j]; }); onRelease(); }
function setSlider(j, v, withCursor) { sliders[j].value = v; readSliders(); drawTraverse(withCursor); }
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
window.viewer = {hover: hover, select: select, clear: clearSel, colour: colour, data: D, arrays: A, setSlider: setSlider,
  decode: decodeState ? function (state) { return Array.from(decodeState(Float32Array.from(state))); } : null};
function ready() {  // drawn and the frames decoded: the load time ends here (the self-test below is timed apart)
  var status = document.getElementById("viewer-status");
  if (status.getAttribute("data-state") === "error") return;
  colour("reward", true);
  if (T) drawTraverse(false);  // the cursor is already in the figure
  viewerMark("ready");
  var loadMs = performance.now();
  if (location.hash.indexOf("selftest") >= 0) {  // the browser test: hover and select a point (#selftest&point=i)
    var t0 = performance.now(), m = location.hash.match(/point=(\d+)/), p0 = m ? Number(m[1]) % n : 0;
    hover(p0); select(p0);
    var px = fctx.getImageData(frame.width / 2, frame.height / 2, 1, 1).data;
    status.setAttribute("data-frame-pixel", px[0] + "," + px[1] + "," + px[2] + "," + px[3]);
    status.setAttribute("data-selftest-ms", (performance.now() - t0).toFixed(1));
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
