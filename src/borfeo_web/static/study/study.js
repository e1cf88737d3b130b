// The rating-study questionnaire (borfeo_web.study): consent, instructions, one face per page with seven
// 1..7 scales, attention checks; every answer is sent (and stored) before the next face is shown.
"use strict";

const state = { info: null, participant: null, next: null, sending: false };

function $(id) { return document.getElementById(id); }

function show(id) {
  for (const s of document.querySelectorAll("main > section")) s.hidden = s.id !== id;
}

function showError(msg) {
  const e = $("error");
  e.textContent = msg || "";
  e.hidden = !msg;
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
  if (!r.ok) throw new Error(data.error || ("error " + r.status));
  return data;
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

async function start() {
  showError("");
  $("start").disabled = true;
  try {
    const code = $("code").value.trim();
    const p = await api("POST", "/api/start", { participant: code || null });
    $("my-code").textContent = p.participant;
    $("resume-note").hidden = p.done === 0;
    state.participant = p.participant;
    state.pending = p;
    show("instructions-page");
  } catch (e) {
    showError(e.message);
    $("start").disabled = !$("consent-agree").checked;
  }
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
  $("consent-agree").addEventListener("change", () => { $("start").disabled = !$("consent-agree").checked; });
  $("start").addEventListener("click", start);
  $("begin").addEventListener("click", () => render(state.pending));
  $("next").addEventListener("click", next);
  $("stop").addEventListener("click", () => { $("stopped-code").textContent = state.participant; show("stopped-page"); });
  show("consent-page");
}

init();
