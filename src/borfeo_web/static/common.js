// Shared by the console and the raters' pages: the event stream, JSON posts, the rater id.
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
  // Seconds an open rating or comparison window has left now: the server's remaining_s when
  // the event came, counted down here between events (they come only when something changes).
  let receivedAt = performance.now();
  function secondsLeft(asking) {
    if (!asking || asking.remaining_s === null || asking.remaining_s === undefined) return null;
    return Math.max(0, asking.remaining_s - (performance.now() - receivedAt) / 1000);
  }
  function sinceEvent() { return (performance.now() - receivedAt) / 1000; }
  function plural(n, one, many) { return n + " " + (n === 1 ? one : many); }
  // "1 more rater needed, 3 s left" (or without the time when the window waits as long as it
  // takes), of an open rating or comparison window.
  function ratingNeeds(asking) {
    const parts = [];
    if (asking.needed > 0) parts.push(plural(asking.needed, "more rater", "more raters") + " needed");
    const left = secondsLeft(asking);
    if (left !== null) parts.push(Math.ceil(left) + " s left");
    return parts.join(", ");
  }
  const ADJECTIVE = { anger: "angry", disgust: "disgusted", fear: "afraid", happiness: "happy",
                      sadness: "sad", surprise: "surprised", neutral: "neutral" };
  function adjective(emotion) { return ADJECTIVE[emotion] || emotion; }
  // The rater id, entered once in the card #rater-card and kept by this browser (both raters'
  // pages); `onChange()` runs when it is saved or cleared. Returns a function that gives the id ("" none).
  const RATER_KEY = "borfeo.rater";
  const RATER_CARD = '<h2>Your rater id</h2><form class="row" id="rater-form">' +
    '<label>rater id (entered once, kept by this browser) <input name="rater" id="rater-id" required ' +
    'pattern="[A-Za-z0-9][A-Za-z0-9_.@\\-]{0,39}" placeholder="e.g. R1" autocomplete="off"></label>' +
    '<button type="submit" id="rater-save">Save</button><button type="button" id="rater-change" hidden>Change</button></form>';
  function raterId(onChange, say) {
    $("rater-card").innerHTML = RATER_CARD;
    let rater = localStorage.getItem(RATER_KEY) || "";
    function show() {
      $("rater-id").value = rater;
      $("rater-id").disabled = !!rater;
      $("rater-save").hidden = !!rater;
      $("rater-change").hidden = !rater;
      $("who").textContent = rater ? "rater " + rater : "no rater id yet";
    }
    $("rater-form").addEventListener("submit", function (ev) {
      ev.preventDefault();
      const v = $("rater-id").value.trim();
      if (!$("rater-id").checkValidity() || !v) { say("a rater id is letters, digits or _.@- (up to 40)"); return; }
      rater = v; localStorage.setItem(RATER_KEY, rater); show(); onChange();
    });
    $("rater-change").addEventListener("click", function () { rater = ""; localStorage.removeItem(RATER_KEY); show(); onChange(); });
    show();
    return function () { return rater; };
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
           secondsLeft: secondsLeft, sinceEvent: sinceEvent, ratingNeeds: ratingNeeds, plural: plural,
           adjective: adjective, raterId: raterId };
})();
