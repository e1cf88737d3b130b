// Shared by the console and the rater's page: the event stream and JSON posts.
"use strict";
window.borfeo = (function () {
  function $(id) { return document.getElementById(id); }
  function fmtTime(s) {
    if (s === null || s === undefined) return "–";
    s = Math.round(s);
    const m = Math.floor(s / 60), h = Math.floor(m / 60);
    return h ? h + " h " + (m % 60) + " min" : m ? m + " min " + (s % 60) + " s" : s + " s";
  }
  function fmt(x, digits) { return x === null || x === undefined ? "–" : Number(x).toFixed(digits === undefined ? 3 : digits); }
  async function post(url, body) {
    const r = await fetch(url, { method: "POST", headers: { "Content-Type": "application/json" },
                                 body: JSON.stringify(body || {}), credentials: "same-origin" });
    let data = {};
    try { data = await r.json(); } catch (e) { data = { error: "HTTP " + r.status }; }
    return { ok: r.ok, status: r.status, data: data };
  }
  // Opens /api/events; `handlers.snapshot(state)`, `.trials(list)`, `.live(live)`.
  // EventSource reconnects by itself; every (re)connect starts with a full snapshot.
  function stream(handlers) {
    const conn = $("conn");
    const es = new EventSource("/api/events");
    es.addEventListener("open", function () { if (conn) { conn.textContent = "live"; conn.className = "conn on"; } });
    es.addEventListener("error", function () { if (conn) { conn.textContent = "reconnecting"; conn.className = "conn off"; } });
    ["snapshot", "trials", "live"].forEach(function (name) {
      es.addEventListener(name, function (ev) { if (handlers[name]) handlers[name](JSON.parse(ev.data)); });
    });
    return es;
  }
  return { $: $, fmt: fmt, fmtTime: fmtTime, post: post, stream: stream };
})();
