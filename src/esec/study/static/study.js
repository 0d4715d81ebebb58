// esec study: the participant's page. The server holds all state; this page asks it where
// the participant is, plays that scene and sends each answer back before going on.
(function () {
  "use strict";
  const pid = JSON.parse(document.getElementById("pid").textContent);
  const $ = function (id) { return document.getElementById(id); };
  const PAUSE_MS = 1000;  // thesis ch. 5: scenes follow each other with a 1 s interval
  let THREE = null, player = null, raf = null;

  function phase(name) { document.body.setAttribute("data-phase", name); }

  async function api(path, body) {
    const init = body === undefined ? {} : {
      method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body),
    };
    const res = await fetch("/api/p/" + encodeURIComponent(pid) + path, init);
    const data = await res.json();
    if (!res.ok) throw new Error(data.error || String(res.status));
    return data;
  }

  async function scene(sid) {
    const res = await fetch("/api/scenes/" + sid.split("/").map(encodeURIComponent).join("/"));
    if (!res.ok) throw new Error("scene " + sid + ": " + res.status);
    return res.json();
  }

  function stop() { if (raf !== null) cancelAnimationFrame(raf); raf = null; }

  // Plays from t = 0 in real time. The clock starts once the first frame has been drawn
  // (the first draw compiles shaders and can take a while); onStart gets that time.
  function play(data, onStart) {
    let t0 = null;
    function step(now) {
      if (t0 === null) {
        player.setTime(0);
        t0 = performance.now();
        if (onStart) onStart(t0);
      } else {
        player.setTime(Math.min(Math.max(0, now - t0) / 1000, data.duration));
      }
      raf = requestAnimationFrame(step);
    }
    raf = requestAnimationFrame(step);
  }

  function actionList(state, highlight, onPick) {
    const ul = $("actions");
    ul.innerHTML = "";
    state.actions.forEach(function (a) {
      const li = document.createElement("li");
      li.setAttribute("data-action", a.label);
      if (onPick) {
        const b = document.createElement("button");
        b.type = "button";
        b.textContent = a.name;
        b.setAttribute("data-action", a.label);
        b.addEventListener("click", function () { onPick(a.label); });
        li.appendChild(b);
      } else {
        li.textContent = a.name;
      }
      if (highlight && a.label === highlight) li.className = "highlight";
      ul.appendChild(li);
    });
  }

  function fail(err) {
    phase("error");
    $("message").textContent = "Something went wrong: " + err.message + " (reload the page to go on)";
  }

  async function show(state) {
    phase("loading");  // until the scene's first frame is drawn
    stop();
    window.onkeydown = null;
    if (player) { player.dispose(); player = null; }
    $("progress").textContent = "training " + state.training_done + "/" + state.training_total +
      " · test " + state.trials_done + "/" + state.trials_total;
    $("next").hidden = true;
    if (state.stage === "done") {
      actionList(state, null, null);
      $("message").textContent = "Done. Thank you!";
      phase("done");
      return;
    }
    const data = await scene(state.scene);
    player = window.EsecPlayer.create(THREE, $("stage"), data, { labels: false });
    if (state.stage === "training") {
      const name = state.actions.find(function (a) { return a.label === state.action; }).name;
      actionList(state, state.action, null);
      $("message").textContent = "Training " + (state.position + 1) + " of " +
        state.training_total + ": this is " + name + ". Press Next when you have seen it.";
      $("next").hidden = false;
      $("next").onclick = function () {
        $("next").hidden = true;
        api("/training", { position: state.position }).then(show).catch(fail);
      };
      play(data, function () { phase("training"); });
      return;
    }
    actionList(state, null, null);
    $("message").textContent = "Press any key as soon as you know which action this is.";
    let start = null;
    window.onkeydown = function (ev) {
      if (start === null || ev.repeat) return;
      const seconds = (ev.timeStamp - start) / 1000;
      window.onkeydown = null;
      stop();
      player.hideAll();  // thesis ch. 5: all cubes vanish at the key press
      $("message").textContent = "Which action was it?";
      phase("choose");
      actionList(state, null, function (label) {
        phase("saving");
        api("/trials", { position: state.position, guess: label, time: seconds })
          .then(function (next) {
            phase("pause");
            $("message").textContent = "";
            setTimeout(function () { show(next).catch(fail); }, PAUSE_MS);
          }).catch(fail);
      });
    };
    play(data, function (now) { start = now; phase("test"); });
  }

  // For scripted checks: how many objects are drawn right now.
  window.esecStudy = { visibleObjects: function () { return player ? player.visibleCount() : 0; } };

  import("/static/three.module.js").then(function (mod) {
    THREE = mod;
    return api("/state");
  }).then(show).catch(fail);
})();
