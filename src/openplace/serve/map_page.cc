// The map page: GET / of `openplace serve` (live: it asks the server) and
// the file `openplace report` writes (the same page with its data and the
// answers to a few instructions embedded). One self-contained document:
// inline SVG, CSS and plain JavaScript, no fetches from elsewhere.
#include <string>

#include "openplace/serve/server.h"

namespace openplace {

namespace {

// JSON inside <script>: "</" would end the element, so it is written "<\/".
std::string ScriptSafe(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (size_t i = 0; i < json.size(); ++i) {
    out += json[i];
    if (json[i] == '<' && i + 1 < json.size() && json[i + 1] == '/') out += '\\';
  }
  return out;
}

const char* const kPageHead = R"html(<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>openplace</title>
<style>
  body { font: 15px/1.4 system-ui, sans-serif; margin: 1em; color: #222; }
  header { display: flex; gap: .6em; align-items: center; flex-wrap: wrap; }
  #instruction { flex: 1 1 18em; min-width: 12em; font-size: 1em; padding: .35em; }
  button, select { font-size: 1em; padding: .3em .7em; }
  #floors { display: flex; gap: 1.2em; flex-wrap: wrap; margin-top: 1em; }
  figure { margin: 0; max-width: 100%; }
  svg.plan { background: #fafafa; border: 1px solid #ccc; max-width: 100%; height: auto; }
  .room { stroke: #555; stroke-width: .04; fill-opacity: .55; cursor: pointer; }
  .room.chosen { stroke: #d00; stroke-width: .15; fill-opacity: .95; }
  .label { font-size: .42px; text-anchor: middle; pointer-events: none; }
  .goal { fill: #d00; }
  .door { stroke: #06c; stroke-width: .12; }
  #answer { margin-top: .8em; white-space: pre-wrap; }
  #details { margin-top: .8em; }
  #table { overflow-x: auto; }
  #details img { width: 160px; height: 160px; margin: 2px; border: 1px solid #ccc; }
  table { border-collapse: collapse; margin-top: 1em; font-size: .92em; }
  td, th { border-bottom: 1px solid #ddd; padding: .2em .6em; text-align: left; }
  tr.chosen td { background: #fde2e2; }
  .error { color: #b00; }
  small { color: #666; }
</style>
</head>
<body>
<header>
  <strong>openplace</strong>
  <select id="map" aria-label="map"></select>
  <input id="instruction" type="text" aria-label="instruction" placeholder="What does the person ask? e.g. I need to use the toilet">
  <select id="asked" aria-label="instruction" hidden></select>
  <select id="method" aria-label="method"><option>acp</option><option>raps</option><option>cp</option><option>top1</option></select>
  <select id="coverage" aria-label="coverage"><option>any</option><option>all</option></select>
  <button id="ask">Ask</button>
  <input id="token" type="password" placeholder="token (if the server needs one)" size="16" aria-label="token">
</header>
<div id="answer"><small>Rooms are coloured by their most likely type; an answer's rooms are outlined in red with their
navigation goals. Click a room for its type probabilities and views.</small></div>
<div id="floors"></div>
<div id="details"></div>
<div id="table"></div>
)html";

const char* const kPageScript = R"html(<script>
"use strict";
const $ = (id) => document.getElementById(id);
const embedded = document.getElementById("openplace-data");
const DATA = embedded ? JSON.parse(embedded.textContent) : null;  // a report: everything is here
const palette = {"bedroom": "#8ecae6", "bathroom": "#90be6d", "kitchen": "#f9c74f", "dining room": "#f8961e",
  "living room": "#f9844a", "office": "#b5838d", "corridor": "#dddddd", "laundry room": "#43aa8b",
  "closet": "#a68a64", "other": "#bbbbbb"};
let rooms = null, answer = null, selected = null;
function esc(s) { return String(s).replace(/[&<>"]/g, (c) => ({"&": "&amp;", "<": "&lt;", ">": "&gt;", "\"": "&quot;"}[c])); }
function headers() {
  const h = {"Content-Type": "application/json"};
  const t = $("token").value || localStorage.getItem("openplace-token") || "";
  if (t) { h["Authorization"] = "Bearer " + t; localStorage.setItem("openplace-token", t); }
  return h;
}
async function call(path, body) {
  const r = await fetch(path, body === undefined ? {headers: headers()} :
                              {method: "POST", headers: headers(), body: JSON.stringify(body)});
  const j = await r.json();
  if (!r.ok) throw new Error(j.error || ("HTTP " + r.status));
  return j;
}
function mapName() { return $("map").value; }
function topTypes(probabilities, n) {
  return Object.entries(probabilities || {}).sort((a, b) => b[1] - a[1]).slice(0, n)
               .map(([t, p]) => `${esc(t)} ${Math.round(100 * p)} %`).join(", ");
}
function draw() {
  const chosen = new Set(answer ? answer.rooms.map((r) => r.id) : []);
  const byFloor = new Map();
  for (const r of rooms.rooms) { if (!byFloor.has(r.floor)) byFloor.set(r.floor, []); byFloor.get(r.floor).push(r); }
  let html = "";
  for (const [floor, list] of [...byFloor.entries()].sort((a, b) => a[0] - b[0])) {
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (const r of list) for (const [x, y] of r.polygon) { x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x); y1 = Math.max(y1, y); }
    const pad = 0.5, w = x1 - x0 + 2 * pad, h = y1 - y0 + 2 * pad, scale = Math.min(560 / w, 560 / h);
    // y up in the map, down on the screen.
    let svg = `<svg class="plan" data-floor="${floor}" width="${(w * scale).toFixed(0)}" height="${(h * scale).toFixed(0)}" viewBox="${x0 - pad} ${-(y1 + pad)} ${w} ${h}">`;
    for (const r of list) {
      const pts = r.polygon.map(([x, y]) => `${x},${-y}`).join(" ");
      const c = chosen.has(r.id);
      svg += `<polygon class="room${c ? " chosen" : ""}" data-room="${r.id}" points="${pts}" fill="${palette[r.type] || "#eee"}"><title>room ${r.id}: ${esc(r.type || "unknown")} (${r.area_m2} m²)</title></polygon>`;
    }
    for (const d of (rooms.doors || []).filter((d) => d.floor === floor)) {
      svg += `<circle class="door" cx="${d.position[0]}" cy="${-d.position[1]}" r="${Math.max(0.1, d.width / 2)}" fill="none"/>`;
    }
    // Goals first, labels over them; each label as large as fits its room's
    // box (0.42 m at most), so that small rooms' labels do not run into their
    // neighbours'.
    for (const r of list) {
      if (chosen.has(r.id)) svg += `<circle class="goal" cx="${r.goal[0]}" cy="${-r.goal[1]}" r="0.18"/>`;
    }
    for (const r of list) {
      const name = `${r.id} ${r.type || ""}`, area = `${r.area_m2} m²`;
      const xs = r.polygon.map((p) => p[0]), ys = r.polygon.map((p) => p[1]);
      const bw = Math.max(...xs) - Math.min(...xs), bh = Math.max(...ys) - Math.min(...ys);
      const size = Math.max(0.1, Math.min(0.42, 0.9 * bw / (0.6 * Math.max(name.length, area.length)), 0.8 * bh / 2.2));
      const style = `style="font-size:${size.toFixed(3)}px"`;
      svg += `<text class="label" ${style} x="${r.centroid[0]}" y="${-r.centroid[1]}">${esc(name)}</text>`;
      svg += `<text class="label" ${style} x="${r.centroid[0]}" y="${-r.centroid[1] + 1.2 * size}">${area}</text>`;
    }
    html += `<figure>${svg}</svg><figcaption>floor ${floor}</figcaption></figure>`;
  }
  $("floors").innerHTML = html;
  for (const p of document.querySelectorAll("polygon.room")) p.addEventListener("click", () => details(+p.dataset.room));
  let table = "<table><tr><th>room</th><th>floor</th><th>type</th><th>area</th><th>type probabilities</th><th>evidence</th>" +
              (answer ? "<th>score</th>" : "") + "</tr>";
  const scores = new Map(answer ? answer.all_scores.map((s) => [s.id, s.score]) : []);
  for (const r of rooms.rooms) {
    table += `<tr class="${chosen.has(r.id) ? "chosen" : ""}"><td>${r.id}</td><td>${r.floor}</td><td>${esc(r.type || "unknown")}</td>` +
             `<td>${r.area_m2} m²</td><td>${topTypes(r.type_probabilities, 3)}</td><td>${esc((r.evidence || []).join(", "))}</td>` +
             (answer ? `<td>${(scores.get(r.id) || 0).toFixed(3)}</td>` : "") + "</tr>";
  }
  $("table").innerHTML = table + "</table>";
}
function details(id) {
  const r = rooms.rooms.find((x) => x.id === id);
  if (!r) return;
  let views = "";
  if (r.thumbnails) views = r.thumbnails.map((src) => `<img alt="view of room ${id}" src="${src}">`).join("");
  else if (!DATA) for (let k = 0; k < Math.min(r.views || 0, 4); ++k) views += `<img alt="view ${k} of room ${id}" src="/maps/${encodeURIComponent(mapName())}/rooms/${id}/views/${k}.png">`;
  $("details").innerHTML = `<b>room ${id}</b> (${esc(r.type || "unknown")}, floor ${r.floor}, ${r.area_m2} m²): ` +
    `${topTypes(r.type_probabilities, 5)} <small>from ${esc((r.evidence || []).join(" and ") || "nothing")}</small><br>${views}`;
}
function show(a) {
  answer = a;
  const read = (a.instruction_types || []).filter((t, i) => i < 4 && (i === 0 || t.probability >= 0.05))
                .map((t) => `${t.type} ${Math.round(100 * t.probability)} %`).join(", ");
  $("answer").innerHTML = `<b>${esc(a.instruction)}</b>: ${a.set_size} of ${a.all_scores.length} rooms (${esc(a.method)}, ` +
    `${esc(a.coverage)}, alpha ${a.alpha}) — ` + a.rooms.map((r) => `room ${r.id} (${esc(r.type || "unknown")}, ${r.score.toFixed(3)})`).join(", ") +
    `\n${esc(a.guarantee)}` + (read ? `\n<small>read as: ${esc(read)}</small>` : "");
  draw();
}
function fail(e) { $("answer").innerHTML = `<span class="error">${esc(e.message)}</span>`; }
async function ask(text) {
  const instruction = (text || $("instruction").value).trim();
  if (!instruction) return;
  if (DATA) {
    const m = DATA.maps.find((x) => x.name === mapName());
    const a = m.answers.find((x) => x.instruction === instruction);
    return a ? show(a) : fail(new Error("this report holds no answer for that instruction"));
  }
  try {
    show(await call(`/maps/${encodeURIComponent(mapName())}/query`,
                    {instruction, method: $("method").value, coverage: $("coverage").value}));
  } catch (e) { fail(e); }
}
async function load() {
  answer = null;
  try {
    if (DATA) {
      const m = DATA.maps.find((x) => x.name === mapName());
      rooms = m.rooms;
      $("asked").innerHTML = m.answers.map((a) => `<option>${esc(a.instruction)}</option>`).join("");
    } else {
      rooms = await call(`/maps/${encodeURIComponent(mapName())}/rooms`);
    }
    draw();
  } catch (e) { fail(e); }
}
async function start() {
  try {
    const maps = DATA ? DATA.maps : (await call("/maps")).maps;
    $("map").innerHTML = maps.map((x) => `<option>${esc(x.name)}</option>`).join("");
    if (DATA) {
      for (const id of ["instruction", "method", "coverage", "token"]) $(id).hidden = true;
      $("asked").hidden = false;
    }
    await load();
    const q = new URLSearchParams(location.search).get("q") || (DATA && $("asked").value);
    if (q) { $("instruction").value = q; await ask(q); if (DATA) $("asked").value = q; }
  } catch (e) { fail(e); }
}
$("map").addEventListener("change", load);
$("ask").addEventListener("click", () => ask(DATA ? $("asked").value : ""));
$("asked").addEventListener("change", () => ask($("asked").value));
$("instruction").addEventListener("keydown", (e) => { if (e.key === "Enter") ask(); });
start();
</script>
</body>
</html>
)html";

}  // namespace

std::string MapPageHtml(const std::string& embedded_json) {
  std::string page = kPageHead;
  if (!embedded_json.empty()) {
    page += "<script id=\"openplace-data\" type=\"application/json\">" + ScriptSafe(embedded_json) + "</script>\n";
  }
  page += kPageScript;
  return page;
}

}  // namespace openplace
