// The gonio viewer: the BRTF of one incidence as the azimuthal-equidistant map or as a 3D
// mountain over the hemisphere, log or linear, with the measured points; a click on a point
// reads its direction and value as stored in the file.  Data from the local server's /api/*.
"use strict";

const state = { files: [], fileId: null, file: null, version: -1, filesVersion: -1, ready: false };
const $ = (id) => document.getElementById(id);
const fmt = (v, digits = 6) => Number(v).toPrecision(digits);

async function getJSON(url) {
  const r = await fetch(url, { cache: "no-store" });
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
  return r.json();
}

function incidenceLabel(inc) {
  return `theta_in ${inc.theta_in_deg} phi_in ${inc.phi_in_deg}` + (inc.face !== "front" ? ` (${inc.face})` : "");
}

function showErrors(files) {
  const box = $("errors");
  box.replaceChildren(...files.filter((f) => f.error).map((f) => {
    const d = document.createElement("div");
    d.className = "file-error";
    d.textContent = f.error;
    return d;
  }));
}

function fillSelect(select, labels, keep) {
  const old = select.value;
  select.replaceChildren(...labels.map(([value, text]) => new Option(text, value)));
  if (keep && labels.some(([v]) => String(v) === old)) select.value = old;
}

function budgetText(b) {
  return b ? `${fmt(b.value, 5)} \u00b1 ${fmt(b.sigma, 2)}` : "\u2013";
}

function showBudgets() {
  const rows = state.file.incidences.map((inc, k) => {
    const tr = document.createElement("tr");
    tr.dataset.incidence = k;
    if (String(k) === $("incidence").value) tr.className = "selected";
    for (const text of [inc.theta_in_deg, inc.phi_in_deg, inc.face, inc.n_points, budgetText(inc.tau), budgetText(inc.rho)]) {
      const td = document.createElement("td");
      td.textContent = text;
      tr.appendChild(td);
    }
    return tr;
  });
  $("budgets").tBodies[0].replaceChildren(...rows);
}

// the value drawn: log10 of the BRTF clipped to the range's bottom, or the BRTF itself
function scaled(values, range, log) {
  if (!log) return values;
  const lo = range[0];
  return values.map((v) => (v === null ? null : Math.log10(Math.max(v, lo))));
}

const RESIDUAL_CLIP = 5;    // the residual map's colour range, in sigmas (as gonio plot's)

// what is drawn: the measured BRTF, the fitted model (on the measured BRTF's colour range, so
// the two compare) or the fit's residuals (model - data) / sigma
function quantityView(inc, side, quantity, log) {
  const values = side.index.map((i) => inc.points[quantity][i]);
  if (quantity === "residual") {
    return { values, grid: null, log: false, label: "(model - data) / sigma",
             axis: { cmin: -RESIDUAL_CLIP, cmax: RESIDUAL_CLIP, colorscale: "RdBu", reversescale: true } };
  }
  const range = log ? side.log_range : side.linear_range;
  const cr = log ? range.map(Math.log10) : range;
  const what = (state.file && state.file.quantity) || "BRTF [1/sr]";   // the live page: detector signal
  const label = (quantity === "model" ? "model " : "") + (log ? `log10 ${what}` : what);
  return { values: scaled(values, range, log), log, label, axis: { cmin: cr[0], cmax: cr[1], colorscale: "Jet" },
           grid: (quantity === "model" ? side.model_grid : side.grid) &&
                 { axis: side.grid.axis_deg, z: (quantity === "model" ? side.model_grid : side.grid).values.map((row) => scaled(row, range, log)) } };
}

function pointHover(inc, side) {
  const p = inc.points;
  return side.index.map((i) => `theta_out ${fmt(p.theta_out_deg[i], 5)}\u00b0 phi_out ${fmt(p.phi_out_deg[i], 5)}\u00b0<br>` +
                               `BRTF ${fmt(p.brtf[i], 4)} 1/sr` + (p.model ? `, model ${fmt(p.model[i], 4)}` : ""));
}

// the points within tol_deg of the plane through the hemisphere's normal at azimuth phi_deg,
// and each one's signed angle from the normal in that plane (positive toward phi_deg)
function cutThrough(side, phiDeg, tolDeg) {
  const rad = Math.PI / 180, keep = [], angle = [];
  side.x_deg.forEach((x, n) => {
    const r = Math.hypot(x, side.y_deg[n]) * rad, dphi = Math.atan2(side.y_deg[n], x) - phiDeg * rad;
    const off = Math.asin(Math.min(1, Math.abs(Math.sin(r) * Math.sin(dphi)))) / rad;
    if (off <= tolDeg) { keep.push(n); angle.push(Math.atan2(Math.sin(r) * Math.cos(dphi), Math.cos(r)) / rad); }
  });
  return { keep, angle };
}

function traces(inc, side, view, q, showPoints, showContours) {
  const colourbar = { colorbar: { title: { text: q.label } } };
  const markersOnly = !q.grid;
  const out = [];
  if (view === "cut") {
    const { keep, angle } = cutThrough(side, Number($("cut-phi").value), Number($("cut-tol").value));
    const hover = pointHover(inc, side);
    out.push({ type: "scatter", mode: "markers", name: "measured points", x: angle, y: keep.map((n) => q.values[n]),
               customdata: keep.map((n) => side.index[n]), text: keep.map((n) => hover[n]), hoverinfo: "text",
               marker: { size: 5, color: "black" } });
    return out;
  }
  if (view === "map") {
    if (q.grid) {
      out.push({ type: "heatmap", name: "BRTF", x: q.grid.axis, y: q.grid.axis, z: q.grid.z, zsmooth: false,
                 hoverinfo: "skip", ...q.axis, ...colourbar });
      if (showContours) {
        const top = q.axis.cmax;
        out.push({ type: "contour", name: "contours", x: q.grid.axis, y: q.grid.axis, z: q.grid.z,
                   showscale: false, hoverinfo: "skip",
                   contours: { coloring: "none", start: top - (q.log ? 3 : 0.9 * top), end: top, size: q.log ? 0.5 : 0.1 * top },
                   line: { color: "black", width: 0.7 } });
      }
    }
    const big = q.values.length > 5000;   // SVG draws a few thousand markers quickly; WebGL the rest
    out.push({ type: big ? "scattergl" : "scatter", mode: "markers", name: "measured points", x: side.x_deg, y: side.y_deg,
               customdata: side.index, text: pointHover(inc, side), hoverinfo: "text", visible: showPoints || markersOnly,
               marker: { size: markersOnly ? 7 : 5, color: q.values, ...q.axis, showscale: markersOnly,
                         ...(markersOnly ? colourbar : {}), line: { color: "rgba(0,0,0,0.6)", width: 0.5 } } });
  } else {
    if (side.triangles.length && !markersOnly) {
      out.push({ type: "mesh3d", name: "BRTF", x: side.x_deg, y: side.y_deg, z: q.values, intensity: q.values,
                 i: side.triangles.map((t) => t[0]), j: side.triangles.map((t) => t[1]), k: side.triangles.map((t) => t[2]),
                 hoverinfo: "skip", flatshading: false, ...q.axis, ...colourbar });
    }
    out.push({ type: "scatter3d", mode: "markers", name: "measured points", x: side.x_deg, y: side.y_deg, z: q.values,
               customdata: side.index, text: pointHover(inc, side), hoverinfo: "text", visible: showPoints || markersOnly,
               marker: markersOnly ? { size: 3, color: q.values, ...q.axis, showscale: true, ...colourbar }
                                   : { size: 2, color: "black" } });
  }
  return out;
}

function layout(inc, sideName, view, q) {
  const title = { text: `${state.file.name.split("/").pop()}: ${sideName}, ${incidenceLabel(inc)} deg`, font: { size: 13 } };
  const frame = [];
  for (const r of [30, 60, 90]) {
    frame.push({ type: "circle", xref: "x", yref: "y", x0: -r, y0: -r, x1: r, y1: r, line: { color: "#888", width: 0.6 } });
  }
  if (view === "cut") {
    return { title, showlegend: false, margin: { l: 60, r: 10, t: 40, b: 50 }, hovermode: "closest",
             xaxis: { title: { text: `angle from the normal in the plane at azimuth ${$("cut-phi").value} deg [deg]` },
                      range: [-92, 92] },
             yaxis: { title: { text: q.label } } };
  }
  if (view === "map") {
    return { title, shapes: frame, showlegend: false, margin: { l: 40, r: 10, t: 40, b: 40 },
             xaxis: { title: { text: "x [deg]" }, range: [-95, 95], zeroline: false, constrain: "domain" },
             yaxis: { title: { text: "y [deg]" }, range: [-95, 95], zeroline: false, scaleanchor: "x" },
             hovermode: "closest", uirevision: sideName + view };
  }
  return { title, showlegend: false, margin: { l: 0, r: 0, t: 40, b: 0 }, uirevision: sideName + view,
           scene: { xaxis: { title: { text: "x [deg]" } }, yaxis: { title: { text: "y [deg]" } },
                    zaxis: { title: { text: q.label } }, aspectmode: "manual",
                    aspectratio: { x: 1, y: 1, z: 0.6 } } };
}

function currentIncidence() {
  return state.file && state.file.incidences[Number($("incidence").value)];
}

async function draw() {
  const inc = currentIncidence();
  const plot = $("plot");
  if (!inc) { Plotly.purge(plot); state.ready = true; return; }
  let sideName = $("side").value;
  if (!inc.sides[sideName]) sideName = inc.sides.transmission ? "transmission" : "reflection";
  $("side").value = sideName;
  const side = inc.sides[sideName];
  for (const opt of $("quantity").options) opt.disabled = opt.value !== "brtf" && !inc.has_fit;
  if (!inc.has_fit) $("quantity").value = "brtf";
  const quantity = $("quantity").value;
  const log = $("scale").value === "log" && side.log_range !== null && quantity !== "residual";
  if ($("scale").value === "log" && side.log_range === null) $("scale").value = "linear";
  const q = quantityView(inc, side, quantity, log);
  state.ready = false;
  if (state.drawnView !== $("view").value) {
    // a new plot between the 2D map and the WebGL scene: morphing one into the other leaves
    // the old scene's mouse handlers running on a half-built plot
    Plotly.purge(plot);            // which drops the click listener too
    plot._gonioClick = false;
    state.drawnView = $("view").value;
  }
  await Plotly.react(plot, traces(inc, side, $("view").value, q, $("points").checked, $("contours").checked),
                     layout(inc, sideName, $("view").value, q), { responsive: false, displaylogo: false });
  if (!plot._gonioClick) {
    plot.on("plotly_click", (ev) => showPoint((ev.points || []).find((p) => p.customdata !== undefined)));
    plot._gonioClick = true;
  }
  showBudgets();
  state.ready = true;
}

// the readout: the clicked point's direction and value, from the file's own numbers
function showPoint(pt) {
  if (!pt) return;
  const inc = currentIncidence(), i = pt.customdata, p = inc.points;
  $("readout").dataset.point = i;
  $("readout").textContent = `point ${i}: theta_out ${fmt(p.theta_out_deg[i], 8)} deg, phi_out ${fmt(p.phi_out_deg[i], 8)} deg, ` +
                             `BRTF ${fmt(p.brtf[i], 8)} \u00b1 ${fmt(p.sigma[i], 3)} 1/sr` +
                             (p.model ? `; model ${fmt(p.model[i], 8)} 1/sr` : "") +
                             (p.residual && p.residual[i] !== null ? `, residual ${fmt(p.residual[i], 4)} sigma` : "");
}

function showLive(live) {
  const box = $("live");
  if (!live) { box.replaceChildren(); return; }
  const line = (text, cls) => { const d = document.createElement("div"); d.textContent = text; if (cls) d.className = cls; return d; };
  box.replaceChildren(
    line(`${live.state}: ${live.raw_file}`, "state"),
    line(`${live.sweeps_done} of ${live.sweeps_planned} sweeps planned so far, ${live.points} points measured, ` +
         `about ${Math.round(live.seconds_left)} s of rig time left in the current plan`, "progress"),
    ...(live.plan || []).map((p) => line(`plan: ${p}`, "plan")),
    ...(live.warnings || []).map((w) => line(w, "warning")));
}

async function loadFile(id) {
  state.fileId = id;
  state.file = await getJSON(`api/file/${id}`);
  fillSelect($("incidence"), state.file.incidences.map((inc, k) => [k, incidenceLabel(inc)]), true);
  await draw();
}

async function refresh() {
  const list = await getJSON("api/files");
  state.files = list.files;
  state.version = list.version;
  showErrors(list.files);
  showLive(list.live);
  if (list.files_version === state.filesVersion) return;   // only the status changed
  state.filesVersion = list.files_version;
  const readable = list.files.filter((f) => !f.error);
  fillSelect($("file"), readable.map((f) => [f.id, f.name]), true);
  if (readable.length) await loadFile(Number($("file").value));
  else state.ready = true;
}

// one refresh at a time: events that come while one runs are folded into a single next one
let refreshing = null, again = false;
function refreshSoon() {
  if (refreshing) { again = true; return; }
  refreshing = refresh().catch(reportError).finally(() => {
    refreshing = null;
    if (again) { again = false; refreshSoon(); }
  });
}

function listen() {
  // server-sent events: each new version (a sweep measured, a warning) reloads the data; the
  // browser reconnects by itself, and a reopened page starts from the current state
  const events = new EventSource("api/events");
  events.onmessage = (ev) => {
    const { version } = JSON.parse(ev.data);
    if (version !== state.version) refreshSoon();
  };
}

function reportError(e) {
  const d = document.createElement("div");
  d.className = "file-error";
  d.textContent = String(e);
  $("errors").appendChild(d);
  console.error(e);
}

window.gonioView = state;     // for the browser tests: state.ready, state.file
$("file").addEventListener("change", () => loadFile(Number($("file").value)).catch(reportError));
for (const id of ["incidence", "side", "view", "quantity", "scale", "points", "contours", "cut-phi", "cut-tol"]) {
  $(id).addEventListener("change", () => draw().catch(reportError));
}
refresh().then(listen).catch(reportError);
