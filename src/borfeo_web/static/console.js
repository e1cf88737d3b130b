// The live console: everything comes from /api/events (see docs/web.md).
"use strict";
(function () {
  const B = window.borfeo, $ = B.$;
  let trials = [], live = null, chart = null, emotionsFilled = false;
  let trialsChanged = true, scoresKey = null;

  // Write only what changed: every DOM write costs the browser a layout and a paint.
  function put(id, value, cls) {
    const el = $(id);
    if (el.textContent !== value) el.textContent = value;
    if (cls !== undefined && el.className !== cls) el.className = cls;
  }

  function chartData() {
    const xs = [], ys = [], best = [];
    let b = null;
    trials.slice().sort(function (a, c) { return a.index - c.index; }).forEach(function (t) {
      xs.push(t.index);
      ys.push(t.objective === null ? null : t.objective);
      if (t.objective !== null && (b === null || t.objective > b)) b = t.objective;
      best.push(b);
    });
    return [xs, ys, best];
  }

  function drawChart() {
    const data = chartData();
    const width = Math.max(300, $("chart").clientWidth || 600);
    if (!chart) {
      chart = new uPlot({
        width: width, height: 260,
        // 0..1 for the scores; a preference run's utility can leave it, and is shown whole
        scales: { x: { time: false }, y: { range: function (u, lo, hi) {
          return [lo === null ? 0 : Math.min(0, lo), hi === null ? 1 : Math.max(1, hi)]; } } },
        axes: [{ label: "trial", incrs: [1, 2, 5, 10, 20, 50, 100, 200, 500] }, { label: "objective" }],
        series: [{ label: "trial" },
                 { label: "objective", stroke: "#2f6fdf", width: 0, points: { show: true, size: 7, fill: "#2f6fdf" } },
                 { label: "best so far", stroke: "#1e8e3e", width: 2, points: { show: false } }],
      }, data, $("chart"));
      window.addEventListener("resize", function () { chart.setSize({ width: Math.max(300, $("chart").clientWidth), height: 260 }); });
    } else {
      chart.setData(data);
    }
  }

  function drawScores(t) {
    const box = $("scores");
    const key = t ? t.index + ":" + live.generation : "none";
    if (key === scoresKey) return;  // redraw only for a new trial
    scoresKey = key;
    if (!t) { box.innerHTML = '<span class="msg">no trial yet</span>'; return; }
    $("scores-title").textContent = "Scores of trial " + t.index + (t.phase ? " (" + t.phase + ")" : "") +
      (t.status === "failed" ? ": failed" + (t.failure_cause ? " (" + t.failure_cause + ")" : "") : "");
    box.innerHTML = "";
    (live ? live.emotions : Object.keys(t.scores || {})).forEach(function (e) {
      const v = (t.scores || {})[e];
      const name = document.createElement("span");
      name.textContent = e;
      if (e === t.emotion) name.className = "target";
      const bar = document.createElement("div");
      bar.className = "bar";
      const fill = document.createElement("span");
      fill.style.width = (100 * Math.max(0, Math.min(1, v || 0))).toFixed(1) + "%";
      bar.appendChild(fill);
      const num = document.createElement("span");
      num.className = "num";
      num.textContent = B.fmt(v);
      box.appendChild(name); box.appendChild(bar); box.appendChild(num);
    });
  }

  function drawBest() {
    const box = $("best");
    if (!live || !live.best.length) { box.innerHTML = '<span class="msg">none yet</span>'; return; }
    const key = live.best.map(function (b) { return b.index + ":" + (b.image || ""); }).join(",");
    if (box.dataset.key === key) return;
    box.dataset.key = key;
    box.innerHTML = "";
    live.best.forEach(function (b, n) {
      const fig = document.createElement("figure");
      if (b.image) { const img = document.createElement("img"); img.src = b.image; img.alt = "trial " + b.index; fig.appendChild(img); }
      const cap = document.createElement("figcaption");
      cap.textContent = "#" + (n + 1) + ": trial " + b.index + ", " + B.fmt(b.objective);
      fig.appendChild(cap);
      box.appendChild(fig);
    });
  }

  function drawCamera() {
    // One MJPEG stream for all frames (a request per frame costs the browser far more),
    // opened once the page has loaded (the events come only then): a stream that starts
    // before the load event keeps the page loading for good (a headless screenshot never ends).
    const img = $("camera");
    if (live && live.camera.seq && !img.dataset.streaming) {
      img.dataset.streaming = "1";
      img.onerror = function () { delete img.dataset.streaming; };  // reopened on the next event
      img.src = "/api/camera.mjpg?t=" + Date.now();
    }
    put("camera-info", live.camera.rate_hz ? "camera frames to this page: " + live.camera.rate_hz.toFixed(1) + " per second" : "");
  }

  const RULE = { confirmed: "confirmed: the best mean of its re-filmed trials", observed: "observed: the best single trial" };

  function drawRun() {
    const run = live.run, cur = live.current_trial;
    put("run-status", B.statusText(run), "status-" + run.status);
    put("run-emotion", run.emotion || "–");
    // Trials are numbered from 0, as in the trial log and the plots; the count is a count.
    const n = run.n_trials ? " of " + run.n_trials : "";
    put("run-trial", cur ? "trial " + cur.index + " (" + run.trials_done + n + " done)" : run.trials_done + n + " done");
    put("run-phase", cur ? cur.phase + (live.last_trial ? "; last trial: " + live.last_trial.phase : "") :
        run.status === "writing_report" ? "writing best.yaml, the summary and the report" : "–");
    put("run-elapsed", B.fmtTime(run.elapsed_s));
    put("run-eta", run.eta_s === null || run.eta_s === undefined ? "–" : B.fmtTime(run.eta_s) + (run.seconds_per_trial ? " (" + run.seconds_per_trial + " s per trial)" : ""));
    put("run-best", live.best.length ? B.fmt(live.best[0].objective) + " (trial " + live.best[0].index + ")" : "–");
    // What best.yaml and the report say: the confirmed pose may not be the best single trial.
    put("run-result", run.best ? B.fmt(run.best.objective) + " (trial " + run.best.index + (RULE[run.best.rule] ? "; " + RULE[run.best.rule] : "") + ")" : "–");
    $("run-report").hidden = !run.report;
    $("run-report-none").hidden = !!run.report;
    put("run-dir", run.run_dir || "–");
    put("headline", run.status === "idle" ? "no run" : (run.emotion || "?") + ", " + B.statusText({ status: run.status }));
    drawTicking();
    if (!emotionsFilled) {
      const sel = $("start-emotion");
      live.emotions.forEach(function (e) { const o = document.createElement("option"); o.value = o.textContent = e; sel.appendChild(o); });
      sel.value = "sadness";
      emotionsFilled = true;
    }
  }

  // What changes with the clock between events: the rating countdown, the error's age.
  function drawTicking() {
    if (!live) return;
    const r = live.ratings, c = live.comparison;
    function waiting(what, a) {
      return what + ": " + a.raters.length + " of " + a.min_raters + " raters" + (B.ratingNeeds(a) ? ", " + B.ratingNeeds(a) : "");
    }
    put("run-ratings", r && r.awaiting ? waiting("trial " + r.trial + " awaits ratings", r)
        : c ? waiting("trial " + c.trial + " and trial " + c.other + " await comparisons", c) : "not awaiting");
    const e = live.last_error;
    put("last-error", e ? e.source + (e.trial !== null && e.trial !== undefined ? ", trial " + e.trial : "") + ", " +
        B.fmtTime(e.age_s + B.sinceEvent()) + " ago: " + e.message : "none", e ? "long error" : "long");
  }
  setInterval(drawTicking, 500);

  function drawLinks() {
    // A run that asks which of two faces looks more <emotion> has its raters on /compare.
    const links = live.links || {}, canvas = $("rate-qr"), compares = live.run.rater_page === "/compare";
    $("compare-link").hidden = !compares;
    $("rate-link").hidden = compares;
    put("tablet-title", compares ? "The raters' tablet: comparisons" : "The rater's tablet");
    const url = compares ? links.compare : links.rate;
    if (!url || canvas.dataset.url === url) return;
    canvas.dataset.url = url;
    if (!links.reachable) {
      canvas.hidden = true;
      put("rate-url", "This console listens on this machine only, so a tablet cannot open it: start it with " +
          "web_host:=0.0.0.0 (behind a token) for a tablet on the lab's network. Raters here: " + url);
      return;
    }
    const qr = qrcode(0, "M");   // the smallest version that holds the URL
    qr.addData(url);
    qr.make();
    const cells = qr.getModuleCount(), quiet = 4, scale = Math.max(3, Math.floor(240 / (cells + 2 * quiet)));
    canvas.width = canvas.height = (cells + 2 * quiet) * scale;
    const g = canvas.getContext("2d");
    g.fillStyle = "#fff";
    g.fillRect(0, 0, canvas.width, canvas.height);
    g.fillStyle = "#000";
    for (let row = 0; row < cells; row++)
      for (let col = 0; col < cells; col++)
        if (qr.isDark(row, col)) g.fillRect((col + quiet) * scale, (row + quiet) * scale, scale, scale);
    canvas.hidden = false;
    put("rate-url", "Scan on the tablet, or open: " + url);
  }

  function render() {
    if (!live) return;
    drawRun();
    drawLinks();
    drawScores(live.last_trial);
    if (trialsChanged) { drawChart(); trialsChanged = false; }
    drawBest();
    drawCamera();
  }

  B.stream({
    snapshot: function (s) { trials = s.trials; live = s; trialsChanged = true; render(); },
    trials: function (list) {
      list.forEach(function (t) {
        const i = trials.findIndex(function (x) { return x.index === t.index; });
        if (i >= 0) trials[i] = t; else trials.push(t);
      });
      trialsChanged = true;
    },
    live: function (l) { live = l; render(); },
  });

  function say(text, bad) { const m = $("control-msg"); m.textContent = text; m.className = bad ? "msg error" : "msg"; }
  async function act(url, body) {
    const r = await B.post(url, body);
    say(r.ok ? r.data.message : r.data.error, !r.ok);
  }
  $("start-form").addEventListener("submit", function (ev) {
    ev.preventDefault();
    const f = new FormData(ev.target);
    act("/api/runs", { emotion: f.get("emotion"), n_trials: Number(f.get("n_trials")), seed: f.get("seed") === "" ? null : Number(f.get("seed")) });
  });
  $("cancel").addEventListener("click", function () { act("/api/runs/cancel", {}); });
  $("expression-form").addEventListener("submit", function (ev) {
    ev.preventDefault();
    act("/api/expression", { name: $("expression-name").value });
  });
})();
