// The rater's page: one rating per trial, 1..7, through POST /api/ratings.
"use strict";
(function () {
  const B = window.borfeo, $ = B.$;
  let shownTrial = null, sentTrial = null, live = null;
  const raterOf = B.raterId(function () { render(); }, function (text) { $("rating-msg").textContent = text; });

  function scale(emotion) {
    const block = document.createElement("div");
    block.className = "emotion-block";
    const h = document.createElement("h3");
    h.textContent = B.adjective(emotion);
    block.appendChild(h);
    const row = document.createElement("div");
    row.className = "scale";
    for (let v = 1; v <= 7; v++) {
      const label = document.createElement("label");
      const input = document.createElement("input");
      input.type = "radio"; input.name = emotion; input.value = String(v); input.required = true;
      input.id = "rate-" + emotion + "-" + v;
      label.appendChild(input);
      label.appendChild(document.createTextNode(String(v)));
      row.appendChild(label);
    }
    block.appendChild(row);
    const ends = document.createElement("div");
    ends.className = "scale-ends";
    ends.innerHTML = "<span>1 = not at all</span><span>7 = very much</span>";
    block.appendChild(ends);
    return block;
  }

  const OVER = { done: "The run is done.", cancelled: "The run was cancelled.", failed: "The run has stopped." };

  // The countdown and how many raters the trial still needs, between events too.
  function drawCountdown() {
    const r = live && live.ratings;
    $("countdown").textContent = r && r.awaiting ? B.ratingNeeds(r) : "";
  }
  setInterval(drawCountdown, 250);

  // A run that asks which of two faces looks more <emotion> is rated on /compare.
  function drawComparisonNote() {
    const asks = !!(live && live.run.rater_page === "/compare");
    $("compare-note").hidden = !asks;
    if (asks) $("compare-emotion").textContent = B.adjective(live.run.emotion);
  }

  function render() {
    const r = live && live.ratings, form = $("rating-form"), rater = raterOf();
    drawCountdown();
    drawComparisonNote();
    if (!r || !r.awaiting) {
      form.hidden = true; shownTrial = null;
      if (live && B.ended(live.run)) {
        $("trial-title").textContent = "The run is over";
        $("question").textContent = OVER[live.run.status] + " Thank you for rating!";
        return;
      }
      const active = live && ["starting", "running", "cancelling", "writing_report"].indexOf(live.run.status) >= 0;
      $("trial-title").textContent = active ? "The robot is moving" : "No run awaits ratings";
      $("question").textContent = active && live.run.status !== "running" && live.run.status !== "starting"
        ? "The run is ending: no more faces to rate." : "Waiting for the robot's next face…";
      if (r && r.last_outcome === "timed out" && r.last_trial !== null && sentTrial !== r.last_trial) {
        $("rating-msg").textContent = "Trial " + r.last_trial + " closed before enough raters had rated it.";
        $("rating-msg").className = "msg error";
      }
      return;
    }
    $("trial-title").textContent = "Trial " + r.trial;
    if (!rater) { form.hidden = true; $("question").textContent = "Enter your rater id first."; return; }
    if (sentTrial === r.trial || (r.raters || []).indexOf(rater) >= 0) {
      form.hidden = true;
      $("question").textContent = "Thank you. Wait for the next face.";
      return;
    }
    if (shownTrial !== r.trial) {
      shownTrial = r.trial;
      $("question").textContent = r.emotions.length === 1
        ? "How " + B.adjective(r.emotion) + " does the robot's face look?"
        : "How much does the robot's face look like each of these?";
      const box = $("scales");
      box.innerHTML = "";
      r.emotions.forEach(function (e) { box.appendChild(scale(e)); });
      $("rating-msg").textContent = "";
      form.hidden = false;
    }
  }

  $("rating-form").addEventListener("submit", async function (ev) {
    ev.preventDefault();
    const r = live.ratings, ratings = {};
    r.emotions.forEach(function (e) {
      const c = document.querySelector('input[name="' + e + '"]:checked');
      if (c) ratings[e] = Number(c.value);
    });
    const trial = shownTrial;
    const res = await B.post("/api/ratings", { trial: trial, rater: raterOf(), ratings: ratings });
    const msg = $("rating-msg");
    if (res.ok) { sentTrial = trial; msg.textContent = "Rating for trial " + trial + " counted."; msg.className = "msg"; }
    else { msg.textContent = res.data.error; msg.className = "msg error"; if (res.data.code === "duplicate" || res.data.code === "late") sentTrial = trial; }
    render();
  });

  B.stream({ snapshot: function (s) { live = s; render(); }, live: function (l) { live = l; render(); } });
})();
