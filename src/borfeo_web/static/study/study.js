// The rating-study questionnaire (borfeo_web.study): consent, instructions, one face per page with seven
// 1..7 scales, attention checks; every answer is sent (and stored) before the next face is shown.
// The participant code is kept in localStorage, so a reload continues the same person; a new participant
// is made only when asked for ("New participant", confirmed).
// In a pairwise study (info.mode "pairwise") each page shows two faces side by side instead: "which looks more
// <emotion>?", answered by a tap on a face or a button, or the arrow keys and the space bar (about the same).
"use strict";

const state = { info: null, participant: null, next: null, sending: false };

function $(id) { return document.getElementById(id); }

function show(id) {
  for (const s of document.querySelectorAll("main > section")) s.hidden = s.id !== id;
  document.querySelector("main").classList.toggle("pairing", id === "pair-page");
}

function showError(msg) {
  const e = $("error");
  e.textContent = msg || "";
  e.hidden = !msg;
  document.querySelector("main").classList.toggle("has-error", !!msg);   // the faces shrink to keep the buttons on screen
}

async function api(method, path, body) {
  const opts = { method, headers: { "Accept": "application/json" }, credentials: "same-origin" };
  if (body !== undefined) {
    opts.headers["Content-Type"] = "application/json";
    opts.body = JSON.stringify(body);
  }
  const r = await fetch(path, opts);
  let data = null;
  try { data = await r.json(); } catch (e) { data = { error: "unexpected answer from the server (" + r.status + ")" }; }
  if (!r.ok) {
    const err = new Error(data.error || ("error " + r.status));
    err.status = r.status;
    throw err;
  }
  return data;
}

// Per study: another study served on this address has codes P01... too, for other people.
function codeKey() { return "borfeo-study:" + state.info.study_id + ":participant"; }

function keptCode() {
  try { return localStorage.getItem(codeKey()) || ""; } catch (e) { return ""; }
}

function keepCode(code) {
  try {
    if (code) localStorage.setItem(codeKey(), code); else localStorage.removeItem(codeKey());
  } catch (e) { /* storage refused (private window): the code is shown on the pages to note down */ }
}

const FIRST_TIME = "First time here? Choose New participant. Continuing an earlier session? Enter your code.";

async function describeKeptCode(code) {
  const note = $("code-note");
  if (!code) { note.textContent = FIRST_TIME; return; }
  try {
    const p = await api("GET", "/api/progress?participant=" + encodeURIComponent(code));
    note.textContent = p.finished
      ? "Participant " + code + " has finished the study. For the next person, choose New participant."
      : "This browser keeps the code " + code + " (" + p.done + " of " + p.total + " " + unitDone() + "): Start " +
        "continues with it. Someone else? Choose New participant.";
  } catch (e) {
    if (e.status !== 404) { note.textContent = "This browser keeps the code " + code + "."; return; }
    keepCode("");            // not a code of this study (its orders changed): offering it would fail
    $("code").value = "";
    note.textContent = FIRST_TIME;
  }
}

function pairwise() { return state.info && state.info.mode === "pairwise"; }

function unitDone() { return pairwise() ? "pairs answered" : "faces rated"; }

function updateConsentButtons() {
  const agreed = $("consent-agree").checked;
  $("start").disabled = !agreed || !$("code").value.trim();
  $("new-participant").disabled = !agreed || !$("new-confirm").hidden;
}

function buildScales() {
  const info = state.info;
  $("min-label").textContent = info.scale_min + " = " + info.min_label;
  $("max-label").textContent = info.scale_max + " = " + info.max_label;
  const body = $("scale-rows");
  body.innerHTML = "";
  info.emotions.forEach((emo, i) => {
    const tr = document.createElement("tr");
    tr.id = "row-" + emo;
    const q = document.createElement("td");
    q.className = "q";
    q.textContent = "How " + info.adjectives[i] + " does this face look?";
    tr.appendChild(q);
    for (let v = info.scale_min; v <= info.scale_max; v++) {
      const td = document.createElement("td");
      const label = document.createElement("label");
      label.className = "opt";
      const input = document.createElement("input");
      input.type = "radio";
      input.name = "rate-" + emo;
      input.value = String(v);
      input.id = "r-" + emo + "-" + v;
      input.addEventListener("change", onChoice);
      const num = document.createElement("span");
      num.textContent = String(v);
      label.appendChild(input);
      label.appendChild(num);
      td.appendChild(label);
      tr.appendChild(td);
    }
    body.appendChild(tr);
  });
}

function chosen() {
  const out = {};
  for (const emo of state.info.emotions) {
    const c = document.querySelector('input[name="rate-' + emo + '"]:checked');
    if (c) out[emo] = parseInt(c.value, 10);
  }
  return out;
}

function onChoice(ev) {
  const row = ev.target.closest("tr");
  if (row) row.classList.add("answered");
  $("next").disabled = state.sending || Object.keys(chosen()).length !== state.info.emotions.length;
}

function render(progress) {
  state.participant = progress.participant;
  state.next = progress.next;
  if (!progress.next) { show("done-page"); return; }
  const n = progress.next;
  if (n.kind === "pair") { renderPair(progress); return; }
  for (const input of document.querySelectorAll("#scales input")) input.checked = false;
  for (const row of document.querySelectorAll("#scale-rows tr")) row.classList.remove("answered");
  $("next").disabled = true;
  const img = $("face-img");
  img.src = n.image;
  img.dataset.stimulus = n.stimulus;
  img.dataset.kind = n.kind;
  const note = $("attention-note");
  if (n.kind === "attention") {
    note.textContent = "Attention check: for this face, please choose " + n.expected + " on the scale \u201chow " +
      n.rated_question + "\u201d, and any value on the others.";
    note.hidden = false;
  } else {
    note.hidden = true;
  }
  const shown = Math.min(progress.done + (n.kind === "stimulus" ? 1 : 0), progress.total);
  $("progress-text").textContent = "Face " + shown + " of " + progress.total;
  $("progress-bar").max = progress.total;
  $("progress-bar").value = progress.done;
  show("face-page");
  window.scrollTo(0, 0);
}

// -- pairwise pages ------------------------------------------------------------------------------------------

function renderPair(progress) {
  const n = progress.next;
  const pair = $("pair");
  pair.dataset.ready = "0";          // answers count only once both photos of this pair are shown
  pair.dataset.position = String(n.position);
  let loaded = 0;
  const onLoad = () => { loaded += 1; if (loaded === 2) pair.dataset.ready = "1"; };
  for (const [side, img, stim] of [["left", n.image_a, n.stimulus_a], ["right", n.image_b, n.stimulus_b]]) {
    const el = $("img-" + side);
    el.onload = onLoad;
    el.onerror = onLoad;
    el.dataset.stimulus = stim;
    el.src = img;
    $("pick-" + side).classList.remove("chosen");
  }
  $("pair-question").textContent = "Which face looks more " + n.question + "?";
  const shown = Math.min(progress.done + 1, progress.total);
  $("pair-progress-text").textContent = "Pair " + shown + " of " + progress.total;
  $("pair-progress-bar").max = progress.total;
  $("pair-progress-bar").value = progress.done;
  setPairButtons(true);
  show("pair-page");
  window.scrollTo(0, 0);
}

function setPairButtons(enabled) {
  for (const id of ["pick-left", "pick-right", "choose-left", "choose-tie", "choose-right"]) $(id).disabled = !enabled;
}

async function choose(choice) {
  const n = state.next;
  if (state.sending || !n || n.kind !== "pair" || $("pair").dataset.ready !== "1") return;
  state.sending = true;
  // A button keeps the focus after a tap: the space bar would then press it on the next pair too.
  if (document.activeElement && document.activeElement.blur) document.activeElement.blur();
  setPairButtons(false);
  if (choice !== "tie") $("pick-" + choice).classList.add("chosen");
  showError("");
  try {
    const p = await api("POST", "/api/answer", { participant: state.participant, position: n.position,
                                                 stimulus_a: n.stimulus_a, stimulus_b: n.stimulus_b, choice });
    render(p);
  } catch (e) {
    showError(e.message + " \u2014 your earlier answers are saved." +
              (e.status === 409 ? " This is the pair that is next for you." : ""));
    if (e.status === 409) {
      // This page was out of date (answered in another tab, or before a reload): show the pair that is next.
      try {
        render(await api("GET", "/api/progress?participant=" + encodeURIComponent(state.participant)));
      } catch (e2) { setPairButtons(true); }
    } else {
      setPairButtons(true);
    }
  } finally {
    state.sending = false;
  }
}

function onKey(ev) {
  if ($("pair-page").hidden || ev.altKey || ev.ctrlKey || ev.metaKey) return;
  const choice = { ArrowLeft: "left", ArrowRight: "right", ArrowDown: "tie", " ": "tie" }[ev.key];
  if (!choice) return;
  ev.preventDefault();               // the space bar would scroll, or press a focused button a second time
  choose(choice);
}

async function start(body) {
  showError("");
  $("start").disabled = true;
  $("new-participant").disabled = true;
  try {
    const p = await api("POST", "/api/start", body);
    keepCode(p.participant);
    $("code").value = p.participant;
    $("my-code").textContent = p.participant;
    $("resume-note").hidden = p.done === 0;
    state.participant = p.participant;
    state.pending = p;
    show("instructions-page");
  } catch (e) {
    showError(e.message);
    updateConsentButtons();
  }
}

function askNewParticipant() {
  const code = $("code").value.trim();
  $("new-confirm-text").textContent = code
    ? "Start as a new participant? The answers given under " + code + " stay with " + code + "; you get a new " +
      "code, and this browser keeps it instead. Choose this only if you have not taken part before."
    : "Start as a new participant? You get a new code; this browser keeps it, so a reload continues where you are.";
  $("new-confirm").hidden = false;
  updateConsentButtons();
}

function answerNewParticipant(yes) {
  $("new-confirm").hidden = true;
  updateConsentButtons();
  if (yes) start({ new: true });
}

async function next() {
  if (state.sending || !state.next) return;
  const ratings = chosen();
  if (Object.keys(ratings).length !== state.info.emotions.length) return;
  state.sending = true;
  $("next").disabled = true;
  showError("");
  try {
    const p = await api("POST", "/api/answer", { participant: state.participant, stimulus: state.next.stimulus,
                                                 kind: state.next.kind, ratings });
    render(p);
  } catch (e) {
    showError(e.message + " \u2014 your earlier answers are saved.");
    $("next").disabled = false;
  } finally {
    state.sending = false;
  }
}

async function init() {
  try {
    state.info = await api("GET", "/api/study");
  } catch (e) {
    showError("The study cannot be loaded: " + e.message);
    return;
  }
  document.title = state.info.title;
  $("title").textContent = state.info.title;
  $("consent-text").textContent = state.info.consent;
  $("instructions-text").textContent = state.info.instructions;
  buildScales();
  $("consent-agree").addEventListener("change", updateConsentButtons);
  $("code").addEventListener("input", updateConsentButtons);
  $("start").addEventListener("click", () => start({ participant: $("code").value.trim() }));
  $("new-participant").addEventListener("click", askNewParticipant);
  $("new-yes").addEventListener("click", () => answerNewParticipant(true));
  $("new-cancel").addEventListener("click", () => answerNewParticipant(false));
  $("begin").addEventListener("click", () => render(state.pending));
  $("next").addEventListener("click", next);
  $("stop").addEventListener("click", () => { $("stopped-code").textContent = state.participant; show("stopped-page"); });
  $("pair-stop").addEventListener("click", () => { $("stopped-code").textContent = state.participant; show("stopped-page"); });
  for (const side of ["left", "right"]) {
    $("pick-" + side).addEventListener("click", () => choose(side));
    $("choose-" + side).addEventListener("click", () => choose(side));
  }
  $("choose-tie").addEventListener("click", () => choose("tie"));
  document.addEventListener("keydown", onKey);
  document.addEventListener("keyup", (ev) => { if (!$("pair-page").hidden && ev.key === " ") ev.preventDefault(); });
  if (pairwise()) {
    document.querySelector("main").classList.add("wide");
    $("done-text").textContent = "You have answered every pair. Your answers are saved; you can close this page.";
  }
  const kept = keptCode();
  $("code").value = kept;          // a real value, not a placeholder that looks filled in
  await describeKeptCode(kept);
  updateConsentButtons();
  show("consent-page");
}

init();
