// viewer.html's linking script (srl/report/viewer.py passes it to plotly as post_script: it runs once Plotly.newPlot has
// drawn the figure; plotly replaces {plot_id} with the figure's div id). Links the two views, shows the frame of the
// point under the pointer, highlights a clicked point's k nearest neighbours in learned space.
(function (init) {
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", init); else init();
})(function () {
viewerMark("figure");
var gd = document.getElementById("{plot_id}");
var D = JSON.parse(document.getElementById("viewer-data").textContent);
function dec(b64, T) { var s = atob(b64), u = new Uint8Array(s.length); for (var i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
  return new T(u.buffer); }
var n = D.n, k = D.k, L = dec(D.learned, Float32Array), G = dec(D.gview, Float32Array), GT = dec(D.gt, Float32Array);
var EP = dec(D.episode, Int32Array), ST = dec(D.step, Int32Array), RW = dec(D.reward, Float32Array);
var IDX = dec(D.index, Int32Array), NN = dec(D.nn, Int32Array), SQ = dec(D.sq, Float32Array);
var VAL = D.val ? dec(D.val, Uint8Array) : null, TH = dec(D.thumb_of, Int32Array), TST = dec(D.thumb_step, Int32Array);
var dims = [D.three[0] ? 3 : 2, D.three[1] ? 3 : 2], views = [L, G];
var sheets = []; for (var i = 0; i < D.n_sheets; i++) sheets.push(document.getElementById("viewer-sheet-" + i));
var frame = document.getElementById("viewer-frame"), fctx = frame.getContext("2d", {willReadFrequently: true});
function drawThumb(ctx, t, w, h) {
  var per = D.atlas_cols * D.atlas_cols, sh = sheets[Math.floor(t / per)], j = t % per, s = D.thumb_size;
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(sh, (j % D.atlas_cols) * s, Math.floor(j / D.atlas_cols) * s, s, s, 0, 0, w, h);
}
function label(i) { return "frame " + IDX[i] + " (sequence " + EP[i] + ", step " + ST[i] + ", reward " + RW[i] +
  (VAL ? (VAL[i] ? ", validation" : ", training") : "") + ")"; }
function coords(v, list) {  // {x, y[, z]} of the points in list (-1: a gap between line segments)
  var d = dims[v], a = views[v], o = {x: [], y: []}; if (d === 3) o.z = [];
  list.forEach(function (i) { ["x", "y", "z"].slice(0, d).forEach(function (c, j) { o[c].push(i < 0 ? null : a[i * d + j]); }); });
  return o;
}
function restyle(traces, lists) {  // one Plotly.restyle call for several auxiliary traces (trace t: view t % 2)
  var u = {x: [], y: [], z: [], "marker.color": []};
  traces.forEach(function (t, j) { var o = coords(t % 2, lists[j]); u.x.push(o.x); u.y.push(o.y); u.z.push(o.z || []);
    u["marker.color"].push(t === 4 || t === 5 ? lists[j].map(function (_, r) { return r ? "#ffd400" : "#000000"; })
      : (t >= 6 ? "#ff00ff" : "#000000")); });
  return Plotly.restyle(gd, u, traces);
}
// colouring
var sel = document.getElementById("viewer-colour"), legend = document.getElementById("viewer-legend");
var opts = [["reward", "reward"], ["sequence", "sequence"], ["step", "step"]];
if (VAL) opts.push(["split", "split (training / validation)"]);
D.gt_names.forEach(function (nm, j) { opts.push(["gt" + j, "ground truth: " + nm]); });
opts.forEach(function (o) { var e = document.createElement("option"); e.value = o[0]; e.textContent = o[1]; sel.appendChild(e); });
function swatches(items) { legend.innerHTML = items.map(function (it) { return '<span><i style="background:' + it[0] +
  '"></i>' + it[1] + "</span>"; }).join(""); }
function colour(what, legendOnly) {  // legendOnly: the figure already has these colours (the first, reward)
  var c = new Array(n), numeric = null, i;
  if (what === "reward") { for (i = 0; i < n; i++) c[i] = D.reward_colors[String(RW[i])] || D.other_reward;
    var seen = {}; for (i = 0; i < n; i++) seen[RW[i]] = 1;
    swatches(Object.keys(seen).map(Number).sort(function (a, b) { return a - b; }).map(function (r) {
      return [D.reward_colors[String(r)] || D.other_reward, "reward " + r]; })); }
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
    restyle([6, 7], [[j], [j]]); });
}
// selection: the point and its k nearest neighbours in learned space
var pickInfo = document.getElementById("viewer-pick-info"), nbBox = document.getElementById("viewer-neighbours");
function select(i) {
  var nb = Array.prototype.slice.call(NN, i * k, i * k + k), lines = [], mean = 0;
  nb.forEach(function (j) { lines.push(i, j, -1); });
  restyle([2, 3, 4, 5], [lines, lines, [i].concat(nb), [i].concat(nb)]);
  nbBox.innerHTML = "";
  [i].concat(nb).forEach(function (j, r) {
    var box = document.createElement("div"), cv = document.createElement("canvas"), cap = document.createElement("div");
    box.className = "nb"; cv.width = D.thumb_size; cv.height = D.thumb_size; drawThumb(cv.getContext("2d"), TH[j], cv.width, cv.height);
    if (r > 0) mean += SQ[i * k + r - 1];
    cap.textContent = r === 0 ? "selected" : "nn " + r + ": " + SQ[i * k + r - 1].toPrecision(3);
    box.title = label(j); box.appendChild(cv); box.appendChild(cap); nbBox.appendChild(box);
  });
  mean /= k;
  pickInfo.textContent = label(i) + ". Its " + k + " nearest neighbours in learned space (yellow, joined to it in both " +
    "views; it is black), with their squared ground-truth distance; mean " + mean.toPrecision(3) + " (this frame's KNN-MSE term; " +
    "KNN-MSE over the plotted points " + D.knn_mse.toPrecision(3) + ")";
  showFrame(i);
}
function clearSel() { restyle([2, 3, 4, 5], [[], [], [], []]);
  nbBox.innerHTML = ""; pickInfo.textContent = "(click a point)"; }
document.getElementById("viewer-clear").addEventListener("click", clearSel);
function pointOf(e) { var p = e && e.points && e.points[0]; return p && p.curveNumber < 2 ? p.pointNumber : null; }
gd.on("plotly_hover", function (e) { var i = pointOf(e); if (i !== null) hover(i); });
gd.on("plotly_click", function (e) { var i = pointOf(e); if (i !== null) select(i); });
window.viewer = {hover: hover, select: select, clear: clearSel, colour: colour, data: D};
function ready() {
  var status = document.getElementById("viewer-status");
  if (status.getAttribute("data-state") === "error") return;
  var t0 = performance.now();
  colour("reward", true);
  if (location.hash.indexOf("selftest") >= 0) {  // the browser test: hover and select a point (#selftest&point=i)
    var m = location.hash.match(/point=(\d+)/), p0 = m ? Number(m[1]) % n : 0;
    hover(p0); select(p0);
    var px = fctx.getImageData(frame.width / 2, frame.height / 2, 1, 1).data;
    status.setAttribute("data-frame-pixel", px[0] + "," + px[1] + "," + px[2] + "," + px[3]);
    status.setAttribute("data-selftest-ms", (performance.now() - t0).toFixed(1));
  }
  viewerMark("ready");
  status.setAttribute("data-marks", JSON.stringify(window.viewerMarks));
  status.setAttribute("data-load-ms", performance.now().toFixed(0));
  status.setAttribute("data-state", "ready");
  status.textContent = "viewer-ready (" + n + " points, " + performance.now().toFixed(0) + " ms after navigation)";
}
function whenSheets() { return Promise.all(sheets.map(function (s) { return s.decode ? s.decode().catch(function () {}) : null; })); }
whenSheets().then(ready).catch(function (e) { viewerFail(e && (e.stack || e.message) || e); });
});
