// The page at GET /: every map's rooms drawn from /maps/<name>/rooms, an
// instruction box that asks /maps/<name>/query, and the answer drawn on the
// plan (the set's rooms outlined, goals marked) with its guarantee. One
// self-contained document: no scripts or styles from elsewhere.
#include "openplace/serve/server.h"

namespace openplace {

std::string MapPageHtml() {
  return R"html(<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>openplace</title>
<style>
  body { font: 15px/1.4 system-ui, sans-serif; margin: 1.5em; color: #222; }
  header { display: flex; gap: 1em; align-items: center; flex-wrap: wrap; }
  input[type=text] { width: 28em; font-size: 1em; padding: .3em; }
  button, select { font-size: 1em; padding: .3em .8em; }
  #floors { display: flex; gap: 1.5em; flex-wrap: wrap; margin-top: 1em; }
  figure { margin: 0; }
  svg { background: #fafafa; border: 1px solid #ccc; }
  .room { stroke: #555; stroke-width: .04; fill-opacity: .55; }
  .room.chosen { stroke: #d00; stroke-width: .15; fill-opacity: .9; }
  .label { font-size: .45px; text-anchor: middle; pointer-events: none; }
  .goal { fill: #d00; }
  #answer { margin-top: 1em; white-space: pre-wrap; }
  .error { color: #b00; }
  small { color: #666; }
</style>
</head>
<body>
<header>
  <strong>openplace</strong>
  <select id="map"></select>
  <input id="instruction" type="text" placeholder="What does the person ask? e.g. I need to use the toilet">
  <select id="method"><option>acp</option><option>raps</option><option>cp</option><option>top1</option></select>
  <select id="coverage"><option>any</option><option>all</option></select>
  <button id="ask">Ask</button>
  <input id="token" type="password" placeholder="token (if the server needs one)" size="18">
</header>
<div id="answer"><small>Rooms are coloured by their most likely type; the answer's rooms are outlined in red,
with their navigation goals.</small></div>
<div id="floors"></div>
<script>
"use strict";
const $ = (id) => document.getElementById(id);
const palette = {"bedroom": "#8ecae6", "bathroom": "#90be6d", "kitchen": "#f9c74f", "dining room": "#f8961e",
  "living room": "#f9844a", "office": "#b5838d", "corridor": "#dddddd", "laundry room": "#43aa8b",
  "closet": "#a68a64", "other": "#bbbbbb"};
let rooms = null;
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
function esc(s) { return String(s).replace(/[&<>"]/g, (c) => ({"&": "&amp;", "<": "&lt;", ">": "&gt;", "\"": "&quot;"}[c])); }
function draw(chosen) {
  const byFloor = new Map();
  for (const r of rooms.rooms) { if (!byFloor.has(r.floor)) byFloor.set(r.floor, []); byFloor.get(r.floor).push(r); }
  let html = "";
  for (const [floor, list] of [...byFloor.entries()].sort((a, b) => a[0] - b[0])) {
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (const r of list) for (const [x, y] of r.polygon) { x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x); y1 = Math.max(y1, y); }
    const pad = 0.5, w = x1 - x0 + 2 * pad, h = y1 - y0 + 2 * pad, scale = Math.min(560 / w, 560 / h);
    // y up in the map, down on the screen.
    let svg = `<svg width="${(w * scale).toFixed(0)}" height="${(h * scale).toFixed(0)}" viewBox="${x0 - pad} ${-(y1 + pad)} ${w} ${h}">`;
    for (const r of list) {
      const pts = r.polygon.map(([x, y]) => `${x},${-y}`).join(" ");
      const c = chosen && chosen.has(r.id);
      svg += `<polygon class="room${c ? " chosen" : ""}" points="${pts}" fill="${palette[r.type] || "#eee"}"><title>room ${r.id}: ${esc(r.type || "unknown")} (${r.area_m2} m²)</title></polygon>`;
      svg += `<text class="label" x="${r.centroid[0]}" y="${-r.centroid[1]}">${r.id} ${esc(r.type || "")}</text>`;
      if (c) svg += `<circle class="goal" cx="${r.goal[0]}" cy="${-r.goal[1]}" r="0.18"/>`;
    }
    html += `<figure>${svg}</svg><figcaption>floor ${floor}</figcaption></figure>`;
  }
  $("floors").innerHTML = html;
}
async function load() {
  try {
    rooms = await call(`/maps/${encodeURIComponent($("map").value)}/rooms`);
    draw(null);
  } catch (e) { $("answer").innerHTML = `<span class="error">${esc(e.message)}</span>`; }
}
async function ask() {
  const instruction = $("instruction").value.trim();
  if (!instruction) return;
  try {
    const a = await call(`/maps/${encodeURIComponent($("map").value)}/query`,
                         {instruction, method: $("method").value, coverage: $("coverage").value});
    const read = a.instruction_types.filter((t, i) => i < 4 && (i === 0 || t.probability >= 0.05))
                  .map((t) => `${t.type} ${Math.round(100 * t.probability)} %`).join(", ");
    $("answer").innerHTML = `<b>${esc(a.instruction)}</b>: ${a.set_size} of ${a.all_scores.length} rooms — ` +
      a.rooms.map((r) => `room ${r.id} (${esc(r.type || "unknown")}, ${r.score.toFixed(3)})`).join(", ") +
      `\n${esc(a.guarantee)}` + (read ? `\n<small>read as: ${esc(read)}</small>` : "");
    draw(new Set(a.rooms.map((r) => r.id)));
  } catch (e) { $("answer").innerHTML = `<span class="error">${esc(e.message)}</span>`; }
}
async function start() {
  try {
    const m = await call("/maps");
    $("map").innerHTML = m.maps.map((x) => `<option>${esc(x.name)}</option>`).join("");
    await load();
  } catch (e) { $("answer").innerHTML = `<span class="error">${esc(e.message)}</span>`; }
}
$("map").addEventListener("change", load);
$("ask").addEventListener("click", ask);
$("instruction").addEventListener("keydown", (e) => { if (e.key === "Enter") ask(); });
start();
</script>
</body>
</html>
)html";
}

}  // namespace openplace
