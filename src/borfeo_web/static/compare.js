// The comparison page: "which face looks more <emotion>?" for the pair the run asks about,
// answered through POST /api/comparisons (see docs/web.md).
"use strict";
(function () {
  const B = window.borfeo, $ = B.$;
  const SIDES = ["left", "right"];
  let live = null, shownKey = null, doneKey = null, sending = false;
  // Another rater on this tablet starts afresh on the pair shown.
  const raterOf = B.raterId(function () { shownKey = null; render(); }, say);

  function say(text, bad) { $("pair-msg").textContent = text; $("pair-msg").className = bad ? "msg error" : "msg"; }
  // A pair as this rater sees it: answered once per run, pair and rater.
  function pairKey(c) { return c ? live.generation + ":" + c.trial + ":" + c.other + ":" + raterOf() : null; }

  // Which photo is on the left is drawn per pair (so a side a rater favours does not favour
  // the new trial), from the pair itself, so a reload shows the same placement.
  function trialOnLeft(trial, other) {
    let h = 2166136261;   // FNV-1a of "trial/other", then MurmurHash3's finalizer to mix its bits
    const s = trial + "/" + other;
    for (let i = 0; i < s.length; i++) { h ^= s.charCodeAt(i); h = Math.imul(h, 16777619); }
    h ^= h >>> 16; h = Math.imul(h, 0x85ebca6b); h ^= h >>> 13; h = Math.imul(h, 0xc2b2ae35); h ^= h >>> 16;
    return (h >>> 31) === 0;
  }

  function drawCountdown() {
    const c = live && live.comparison;
    $("countdown").textContent = c ? B.ratingNeeds(c) : "";
  }
  setInterval(drawCountdown, 250);

  function showPair(c) {
    // The photos are cached for an hour: a query naming the run keeps another run's trial i out.
    const onLeft = trialOnLeft(c.trial, c.other), query = "?run=" + encodeURIComponent(live.run.run_dir || live.generation);
    const placed = onLeft ? [["trial", c.images[0]], ["other", c.images[1]]]
                          : [["other", c.images[1]], ["trial", c.images[0]]];
    SIDES.forEach(function (side, n) {
      const img = $(side + "-img");
      img.dataset.choice = placed[n][0];
      img.src = placed[n][1] + query;
    });
  }

  function setButtons(enabled) {
    ["choose-left", "choose-right", "choose-tie"].forEach(function (id) { $(id).disabled = !enabled; });
  }

  const OVER = { done: "The run is done.", cancelled: "The run was cancelled.", failed: "The run has stopped." };

  function render() {
    const c = live && live.comparison, rater = raterOf(), key = pairKey(c);
    drawCountdown();
    $("rate-note").hidden = !(live && live.run.rater_page === "/rate");
    if (!c) {
      $("pair").hidden = true;
      shownKey = null;
      const last = live && live.comparison_last;
      if (last && last.outcome === "timed out") {
        say("Trial " + last.trial + "'s pair closed before enough raters had answered: it is not counted.", true);
      }
      if (live && B.ended(live.run)) {
        $("pair-title").textContent = "The run is over";
        $("question").textContent = OVER[live.run.status] + " Thank you for comparing!";
        return;
      }
      const active = live && ["starting", "running"].indexOf(live.run.status) >= 0;
      $("pair-title").textContent = active ? "The robot is moving" : "No run awaits comparisons";
      $("question").textContent = live && ["cancelling", "writing_report"].indexOf(live.run.status) >= 0
        ? "The run is ending: no more faces to compare." : "Waiting for the robot's next face…";
      return;
    }
    $("pair-title").textContent = "Trial " + c.trial + " and trial " + c.other;
    if (!rater) { $("pair").hidden = true; $("question").textContent = "Enter your rater id first."; return; }
    $("question").textContent = "Which face looks more " + B.adjective(c.emotion) + "?";
    if (shownKey !== key) {
      shownKey = key;
      showPair(c);
      say("");
    }
    $("pair").hidden = false;
    const answered = doneKey === key || c.raters.indexOf(rater) >= 0;
    setButtons(!answered && !sending);
    if (answered && !$("pair-msg").textContent) say("You have already answered this pair. Wait for the next one.");
  }

  async function choose(side) {
    const c = live && live.comparison, key = pairKey(c);
    if (!c || sending || $("pair").hidden || doneKey === key || c.raters.indexOf(raterOf()) >= 0) return;
    const choice = side === "tie" ? "tie" : $(side + "-img").dataset.choice;
    sending = true;
    setButtons(false);
    const res = await B.post("/api/comparisons", { trial: c.trial, other: c.other, rater: raterOf(), choice: choice });
    sending = false;
    if (res.ok) {
      doneKey = key;
      say("Counted: " + (side === "tie" ? "about the same" : "the " + side + " face") + ". Wait for the next pair.");
    } else if (res.data.code === "duplicate") {
      doneKey = key;
      say("You have already answered this pair. Wait for the next one.", true);
    } else if (["wrong_pair", "late", "not_awaiting"].indexOf(res.data.code) >= 0) {
      doneKey = key;
      say("This pair is no longer open (" + res.data.error + "). Wait for the next pair.", true);
    } else {
      say(res.data.error, true);
    }
    render();
  }

  $("choose-left").addEventListener("click", function () { choose("left"); });
  $("choose-right").addEventListener("click", function () { choose("right"); });
  $("choose-tie").addEventListener("click", function () { choose("tie"); });
  const KEYS = { ArrowLeft: "left", 1: "left", ArrowRight: "right", 2: "right", ArrowDown: "tie", 3: "tie" };
  document.addEventListener("keydown", function (ev) {
    const side = KEYS[ev.key];
    if (!side || ev.target.tagName === "INPUT" || ev.altKey || ev.ctrlKey || ev.metaKey) return;
    ev.preventDefault();
    choose(side);
  });

  B.stream({ snapshot: function (s) { live = s; render(); }, live: function (l) { live = l; render(); } });
})();
