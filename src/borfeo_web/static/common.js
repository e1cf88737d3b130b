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
  // A run's state in words (borfeo/run_state's states, docs/web.md).
  const STATUS = { idle: "idle", starting: "starting (checks before the face moves)", running: "running",
                   cancelling: "cancelling (the run stops within its current trial)", writing_report: "writing the report",
                   done: "done", cancelled: "cancelled", failed: "failed" };
  const ENDED = ["done", "cancelled", "failed"];
  function statusText(run) {
    const label = STATUS[run.status] || run.status;
    if (!run.message) return label;
    // "cancelled after 4 trials", not "cancelled: cancelled after 4 trials"
    return run.message.indexOf(run.status) === 0 ? run.message : label + ": " + run.message;
  }
  function ended(run) { return ENDED.indexOf(run.status) >= 0; }
  // Seconds a rating window has left now: the server's remaining_s when the event came,
  // counted down here between events (they come only when something changes).
  let receivedAt = performance.now();
  function secondsLeft(ratings) {
    if (!ratings || !ratings.awaiting || ratings.remaining_s === null || ratings.remaining_s === undefined) return null;
    return Math.max(0, ratings.remaining_s - (performance.now() - receivedAt) / 1000);
  }
  function sinceEvent() { return (performance.now() - receivedAt) / 1000; }
  function plural(n, one, many) { return n + " " + (n === 1 ? one : many); }
  // "1 more rater needed, 3 s left" (or without the time when the trial waits as long as it takes).
  function ratingNeeds(ratings) {
    const parts = [];
    if (ratings.needed > 0) parts.push(plural(ratings.needed, "more rater", "more raters") + " needed");
    const left = secondsLeft(ratings);
    if (left !== null) parts.push(Math.ceil(left) + " s left");
    return parts.join(", ");
  }
  async function post(url, body) {
    const r = await fetch(url, { method: "POST", headers: { "Content-Type": "application/json" },
                                 body: JSON.stringify(body || {}), credentials: "same-origin" });
    let data = {};
    try { data = await r.json(); } catch (e) { data = { error: "HTTP " + r.status }; }
    return { ok: r.ok, status: r.status, data: data };
  }
  // Opens /api/events; `handlers.snapshot(state)`, `.trials(list)`, `.live(live)`.
  // EventSource reconnects by itself; every (re)connect starts with a full snapshot.
  // Opened after the page's load event: a stream open before it keeps the page loading.
  function stream(handlers) {
    if (document.readyState !== "complete") {
      window.addEventListener("load", function () { stream(handlers); });
      return;
    }
    const conn = $("conn");
    const es = new EventSource("/api/events");
    es.addEventListener("open", function () { if (conn) { conn.textContent = "live"; conn.className = "conn on"; } });
    es.addEventListener("error", function () { if (conn) { conn.textContent = "reconnecting"; conn.className = "conn off"; } });
    ["snapshot", "trials", "live"].forEach(function (name) {
      es.addEventListener(name, function (ev) {
        if (name !== "trials") receivedAt = performance.now();
        if (handlers[name]) handlers[name](JSON.parse(ev.data));
      });
    });
    return es;
  }
  return { $: $, fmt: fmt, fmtTime: fmtTime, post: post, stream: stream, statusText: statusText, ended: ended,
           secondsLeft: secondsLeft, sinceEvent: sinceEvent, ratingNeeds: ratingNeeds, plural: plural };
})();
