
(function () {
  "use strict";
  var TYPES = ["Beat", "Imagistic", "No-Gesture"];
  var MIN_SPAN = 0.1;
  function $(id) { return document.getElementById(id); }
  function param(name) {
    var m = new RegExp("[?&]" + name + "=([^&#]*)").exec(window.location.search);
    return m ? decodeURIComponent(m[1].replace(/\+/g, " ")) : "";
  }
  function round3(x) { return Math.round(x * 1000) / 1000; }
  var data = {clip: "", duration: 0, words: [], video: "", audio: ""};
  var state = {spans: [], active: -1, pending: null, drag: null};

  function showError(msg) { var e = $("load-error"); e.textContent = msg; e.hidden = false; }
  function load() {
    var clip = $("hit-clip-id").value.trim();
    if (clip.indexOf("${") === 0) { showError("This is the HIT template: MTurk fills in each clip's values."); return false; }
    data.clip = clip;
    data.video = $("hit-video-url").value.trim();
    data.audio = $("hit-audio-url").value.trim();
    try {
      var raw = JSON.parse($("hit-transcript").value.trim() || "[]");
      data.words = raw.map(function (w, i) { return {i: i, text: String(w[0]), start: +w[1], end: +w[2]}; });
    } catch (err) { showError("The transcript could not be read (" + err.message + ")."); return false; }
    data.duration = parseFloat($("hit-duration").value);
    if (!(data.duration > 0)) {
      data.duration = data.words.length ? data.words[data.words.length - 1].end : 10;
    }
    return true;
  }

  // -- media clock: the video (or the audio) when it plays, else a virtual clock, so the page also works
  //    without media (local preview, tests).
  var video, audio, virtual = {t: 0, playing: false, t0: 0, wall0: 0};
  function mediaOk(el) { return el && el.getAttribute("src") && !el.error && el.readyState > 0; }
  function master() { return mediaOk(video) ? video : (mediaOk(audio) ? audio : null); }
  function now() {
    var m = master();
    if (m) return m.currentTime;
    if (virtual.playing) {
      virtual.t = Math.min(data.duration, virtual.t0 + (performance.now() - virtual.wall0) / 1000);
      if (virtual.t >= data.duration) virtual.playing = false;
    }
    return virtual.t;
  }
  function seek(t) {
    t = Math.max(0, Math.min(data.duration, t));
    var m = master();
    if (m) { m.currentTime = t; if (m === video && mediaOk(audio) && audio !== m) audio.currentTime = t; }
    virtual.t = t; virtual.t0 = t; virtual.wall0 = performance.now();
    draw();
  }
  function togglePlay() {
    var m = master();
    if (m) { if (m.paused) m.play(); else m.pause(); return; }
    if (virtual.playing) { now(); virtual.playing = false; }
    else { virtual.playing = true; virtual.t0 = virtual.t >= data.duration ? 0 : virtual.t; virtual.wall0 = performance.now(); }
  }
  function setupMedia() {
    video = $("video"); audio = $("audio");
    if (data.video) { video.setAttribute("src", data.video); } else { video.hidden = true; }
    var separate = data.audio && data.audio !== data.video;
    if (separate) {
      audio.setAttribute("src", data.audio);
      // The video's own soundtrack is muted only when a separate audio track plays along with it.
      video.muted = !!data.video;
      video.addEventListener("play", function () { if (mediaOk(audio)) { audio.currentTime = video.currentTime; audio.play(); } });
      video.addEventListener("pause", function () { audio.pause(); });
      video.addEventListener("seeked", function () { if (mediaOk(audio)) audio.currentTime = video.currentTime; });
    }
    video.addEventListener("error", function () {
      video.hidden = true;
      if (separate) { audio.controls = true; }
      $("hint").textContent = "The video could not be loaded; the timeline still works with the audio.";
    });
  }

  // -- geometry
  function band() { return $("tl-spans").getBoundingClientRect(); }
  function xToTime(clientX) { var r = band(); return Math.max(0, Math.min(data.duration, (clientX - r.left) / r.width * data.duration)); }
  function pct(t) { return (100 * t / data.duration) + "%"; }

  // -- spans
  function clipToFree(a, b, anchor, skip) {
    state.spans.forEach(function (s, i) {
      if (i === skip || s.end <= a || s.start >= b) return;
      if (s.start <= anchor) a = Math.max(a, s.end); else b = Math.min(b, s.start);
    });
    return [a, b];
  }
  function addSpan(a, b, anchor) {
    var lo = Math.max(0, Math.min(a, b)), hi = Math.min(data.duration, Math.max(a, b));
    var ab = clipToFree(lo, hi, anchor === undefined ? lo : anchor, -1);
    if (ab[1] - ab[0] < MIN_SPAN) { message("That span overlaps another one; spans may touch but not overlap."); return -1; }
    state.spans.push({start: ab[0], end: ab[1], type: null, words: []});
    state.spans.sort(function (x, y) { return x.start - y.start; });
    var idx = -1;
    state.spans.forEach(function (s, i) { if (s.start === ab[0] && s.end === ab[1]) idx = i; });
    select(idx);
    return idx;
  }
  function select(i) { state.active = i; render(); }
  function setType(i, t) {
    if (i < 0 || i >= state.spans.length) return;
    state.spans[i].type = t;
    if (t !== "Imagistic") state.spans[i].words = [];
    render();
  }
  function removeSpan(i) {
    if (i < 0 || i >= state.spans.length) return;
    state.spans.splice(i, 1);
    state.active = Math.min(state.active, state.spans.length - 1);
    render();
  }
  function toggleWord(wi) {
    var s = state.spans[state.active];
    if (!s) { message("Select a span first (click it on the timeline or in the table)."); return; }
    if (s.type !== "Imagistic") { message("Representative words belong to Imagistic spans: set the span's type first."); return; }
    var k = s.words.indexOf(wi);
    if (k >= 0) s.words.splice(k, 1); else { s.words.push(wi); s.words.sort(function (a, b) { return a - b; }); }
    message("");
    render();
  }
  function overlaps() {
    var bad = {}, order = state.spans.map(function (s, i) { return i; }).sort(function (a, b) { return state.spans[a].start - state.spans[b].start; });
    for (var k = 1; k < order.length; k++) {
      if (state.spans[order[k]].start < state.spans[order[k - 1]].end - 1e-6) { bad[order[k]] = true; bad[order[k - 1]] = true; }
    }
    return bad;
  }

  // -- rendering (words only ever through textContent)
  function el(tag, cls, text) { var e = document.createElement(tag); if (cls) e.className = cls; if (text !== undefined) e.textContent = text; return e; }
  function renderStatic() {
    var ticks = $("tl-ticks"), step = data.duration > 30 ? 5 : 1;
    for (var t = 0; t <= data.duration + 1e-9; t += step) { var s = el("span", "", t.toFixed(0)); s.style.left = pct(t); ticks.appendChild(s); }
    var row = $("tl-words"), tr = $("transcript");
    data.words.forEach(function (w) {
      var b = el("div", "tw", w.text); b.style.left = pct(w.start); b.style.width = pct(Math.max(0.05, w.end - w.start));
      b.title = w.text; b.id = "tw-" + w.i;
      b.addEventListener("mousedown", function (ev) { ev.stopPropagation(); seek(w.start); });
      row.appendChild(b);
      var s = el("span", "word", w.text); s.id = "word-" + w.i; s.setAttribute("data-i", String(w.i));
      s.addEventListener("click", function () { toggleWord(w.i); });
      s.addEventListener("dblclick", function () { seek(w.start); });
      tr.appendChild(s); tr.appendChild(document.createTextNode(" "));
    });
  }
  function render() {
    var box = $("tl-spans"), bad = overlaps();
    Array.prototype.slice.call(box.querySelectorAll(".span-box")).forEach(function (n) { n.remove(); });
    state.spans.forEach(function (s, i) {
      var b = el("div", "span-box t-" + (s.type || "none") + (i === state.active ? " active" : "") + (bad[i] ? " bad" : ""),
                 (i + 1) + " " + (s.type || "?"));
      b.id = "span-box-" + i; b.style.left = pct(s.start); b.style.width = pct(s.end - s.start);
      b.setAttribute("data-i", String(i));
      ["start", "end"].forEach(function (edge) {
        var h = el("div", "handle h-" + edge); h.setAttribute("data-i", String(i)); h.setAttribute("data-edge", edge); b.appendChild(h);
      });
      box.appendChild(b);
    });
    var rows = $("span-rows"); rows.textContent = "";
    state.spans.forEach(function (s, i) {
      var tr = el("tr", "span-row" + (i === state.active ? " active" : "")); tr.id = "span-row-" + i;
      tr.addEventListener("click", function (ev) { if (ev.target.tagName !== "INPUT" && ev.target.tagName !== "BUTTON") select(i); });
      tr.appendChild(el("td", "", String(i + 1)));
      ["start", "end"].forEach(function (edge) {
        var td = el("td"), inp = el("input"); inp.type = "number"; inp.step = "0.01"; inp.min = "0"; inp.max = String(data.duration);
        inp.id = "span-" + edge + "-" + i; inp.value = s[edge].toFixed(2);
        inp.addEventListener("change", function () {
          var v = parseFloat(inp.value);
          if (isFinite(v)) { s[edge] = Math.max(0, Math.min(data.duration, v)); if (s.end < s.start) { var t = s.start; s.start = s.end; s.end = t; } }
          state.active = i; render();
        });
        td.appendChild(inp); tr.appendChild(td);
      });
      var tdt = el("td");
      TYPES.forEach(function (t, k) {
        var lab = el("label"), r = el("input"); r.type = "radio"; r.name = "type-" + i; r.value = t; r.id = "type-" + i + "-" + t;
        r.checked = s.type === t;
        r.addEventListener("change", function () { state.active = i; setType(i, t); });
        lab.appendChild(r); lab.appendChild(document.createTextNode(" " + t + " ")); tdt.appendChild(lab);
      });
      tr.appendChild(tdt);
      var tdw = el("td"); tdw.id = "span-words-" + i;
      if (s.type === "Imagistic") {
        if (!s.words.length) tdw.appendChild(el("i", "", "click words in the transcript"));
        s.words.forEach(function (wi) {
          var c = el("span", "picked-word", data.words[wi] ? data.words[wi].text : String(wi)); c.title = "remove";
          c.addEventListener("click", function (ev) { ev.stopPropagation(); state.active = i; toggleWord(wi); });
          tdw.appendChild(c);
        });
      }
      tr.appendChild(tdw);
      var tdd = el("td"), del = el("button", "", "Delete"); del.type = "button"; del.id = "span-del-" + i;
      del.addEventListener("click", function () { removeSpan(i); });
      tdd.appendChild(del); tr.appendChild(tdd);
      rows.appendChild(tr);
    });
    var act = state.spans[state.active];
    data.words.forEach(function (w) {
      var s = $("word-" + w.i);
      s.className = "word" + (act && w.end > act.start && w.start < act.end ? " in-span" : "") +
        (act && act.type === "Imagistic" && act.words.indexOf(w.i) >= 0 ? " picked" : "");
    });
    draw();
  }
  function draw() {
    var t = now();
    $("playhead").style.left = pct(t);
    $("clock").textContent = t.toFixed(2) + " / " + data.duration.toFixed(2) + " s";
    var p = $("pending");
    if (state.pending !== null) { p.style.display = "block"; p.style.left = pct(state.pending); } else { p.style.display = "none"; }
  }
  function tick() { draw(); window.requestAnimationFrame(tick); }
  function message(text) { $("messages").textContent = text; }

  // -- mouse on the timeline
  function onDown(ev) {
    if (ev.button !== 0) return;
    var t = xToTime(ev.clientX), target = ev.target;
    if (target.classList.contains("handle")) {
      var i = +target.getAttribute("data-i");
      state.drag = {mode: "resize", i: i, edge: target.getAttribute("data-edge")}; select(i);
    } else if (target.classList.contains("span-box")) {
      select(+target.getAttribute("data-i")); state.drag = {mode: "seek", t0: t, x0: ev.clientX};
    } else {
      state.drag = {mode: "new", t0: t, x0: ev.clientX};
    }
    ev.preventDefault();
  }
  function onMove(ev) {
    var d = state.drag; if (!d) return;
    var t = xToTime(ev.clientX);
    if (d.mode === "new") {
      var g = $("ghost"); g.style.display = "block";
      g.style.left = pct(Math.min(d.t0, t)); g.style.width = pct(Math.abs(t - d.t0));
    } else if (d.mode === "resize") {
      var s = state.spans[d.i];
      if (d.edge === "start") s.start = Math.min(t, s.end - MIN_SPAN); else s.end = Math.max(t, s.start + MIN_SPAN);
      var ab = clipToFree(s.start, s.end, d.edge === "start" ? s.end : s.start, d.i);
      s.start = Math.max(0, ab[0]); s.end = Math.min(data.duration, ab[1]);
      render();
    }
  }
  function onUp(ev) {
    var d = state.drag; if (!d) return;
    state.drag = null; $("ghost").style.display = "none";
    var t = xToTime(ev.clientX);
    if (d.mode === "new") {
      if (Math.abs(ev.clientX - d.x0) < 4) { seek(t); return; }
      addSpan(d.t0, t, d.t0);
    } else if (d.mode === "seek" && Math.abs(ev.clientX - d.x0) < 4) { seek(t); }
  }

  // -- keyboard
  function onKey(ev) {
    var tag = (ev.target && ev.target.tagName) || "";
    if (tag === "INPUT" || tag === "TEXTAREA" || ev.ctrlKey || ev.metaKey || ev.altKey) return;
    var k = ev.key;
    if (k === " ") { togglePlay(); ev.preventDefault(); }
    else if (k === "s" || k === "S") { markStart(); }
    else if (k === "e" || k === "E") { markEnd(); }
    else if (k === "1" || k === "2" || k === "3") { setType(state.active, TYPES[+k - 1]); }
    else if (k === "Delete" || k === "Backspace") { removeSpan(state.active); ev.preventDefault(); }
    else if (k === "ArrowLeft") { seek(now() - 0.5); } else if (k === "ArrowRight") { seek(now() + 0.5); }
  }
  function markStart() { state.pending = now(); draw(); }
  function markEnd() {
    if (state.pending === null) { message("Press S (Mark start) first."); return; }
    var a = state.pending; state.pending = null; addSpan(a, now(), a); draw();
  }

  // -- answer
  function answer() {
    var spans = state.spans.slice().sort(function (x, y) { return x.start - y.start; });
    return {spans: spans.map(function (s) {
              return {start: round3(s.start), end: round3(s.end), type: s.type,
                      words: s.type === "Imagistic" ? s.words.slice() : []};
            }),
            comment: $("comment").value, clip_id: data.clip};
  }
  function problems() {
    var out = [];
    if (!state.spans.length) out.push("Mark at least one span (use No-Gesture where the speaker does not gesture).");
    state.spans.forEach(function (s, i) {
      if (!s.type) out.push("Span " + (i + 1) + " has no type.");
      if (s.type === "Imagistic" && !s.words.length) out.push("Span " + (i + 1) + " is Imagistic: click its representative word(s) in the transcript.");
      if (s.end - s.start < MIN_SPAN) out.push("Span " + (i + 1) + " is too short.");
    });
    if (Object.keys(overlaps()).length) out.push("Some spans overlap (outlined in red); adjust them so they only touch.");
    return out;
  }
  function onSubmit(ev) {
    var errs = problems();
    if (errs.length) { ev.preventDefault(); message(errs.join("\n")); return; }
    submitAnswer(ev, "annotation", answer());
  }
__SUBMIT_JS__
  function init() {
    if (!load()) { $("submit-btn").disabled = true; return; }
    if (param("assignmentId") === "ASSIGNMENT_ID_NOT_AVAILABLE") {
      var b = $("banner"); b.hidden = false; b.textContent = "Preview: accept the HIT to start marking gestures.";
    }
    setupMedia(); renderStatic(); render();
    $("tl-spans").addEventListener("mousedown", onDown);
    document.addEventListener("mousemove", onMove);
    document.addEventListener("mouseup", onUp);
    document.addEventListener("keydown", onKey);
    $("play-btn").addEventListener("click", togglePlay);
    $("mark-start-btn").addEventListener("click", markStart);
    $("mark-end-btn").addEventListener("click", markEnd);
    $("hit-form").addEventListener("submit", onSubmit);
    window.tgtPage = {state: state, data: data, answer: answer, problems: problems, seek: seek, now: now};
    tick();
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", init); else init();
})();
