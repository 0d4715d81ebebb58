// esec viewer: replay + ESEC matrix growing in sync + class belief. Needs player.js.
(function () {
  "use strict";

  function el(tag, attrs, text) {
    const e = document.createElement(tag);
    for (const k in (attrs || {})) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  }

  // Number of columns that have started by time t.
  function shownColumns(starts, t) {
    let n = 0;
    while (n < starts.length && starts[n] <= t + 1e-9) n++;
    return n;
  }

  function buildMatrix(table, chain) {
    const head = el("thead");
    const hr = el("tr");
    hr.appendChild(el("th", { class: "block" }, ""));
    hr.appendChild(el("th", { class: "pair" }, ""));
    chain.columns.forEach(function (_, c) {
      hr.appendChild(el("th", { class: "col", "data-col": String(c) }, String(c + 1)));
    });
    head.appendChild(hr);
    table.appendChild(head);
    const body = el("tbody");
    chain.rows.forEach(function (row, r) {
      const tr = el("tr", { class: r % 10 === 0 ? "first-of-block" : "" });
      tr.appendChild(el("th", { class: "block" }, r % 10 === 0 ? row.block : ""));
      tr.appendChild(el("th", { class: "pair", title: row.key }, row.pair));
      chain.columns.forEach(function (col, c) {
        tr.appendChild(el("td", { "data-col": String(c), class: "sym sym-" + col[r] }, col[r]));
      });
      body.appendChild(tr);
    });
    table.appendChild(body);
  }

  function updateMatrix(table, n) {
    table.querySelectorAll("[data-col]").forEach(function (cell) {
      const c = Number(cell.getAttribute("data-col"));
      cell.hidden = c >= n;
      cell.classList.toggle("current", c === n - 1);
    });
  }

  function buildBelief(svg, belief, duration) {
    const W = 720, H = 180, pad = 30, legend = 110;  // legend: class names on the right
    svg.setAttribute("viewBox", "0 0 " + W + " " + H);
    const x = function (t) {
      return pad + (W - pad - legend) * (duration > 0 ? t / duration : 0);
    };
    const y = function (s) { return H - pad - (H - 2 * pad) * s / 100; };
    const ns = "http://www.w3.org/2000/svg";
    const mk = function (tag, attrs) {
      const e = document.createElementNS(ns, tag);
      for (const k in attrs) e.setAttribute(k, attrs[k]);
      svg.appendChild(e);
      return e;
    };
    mk("line", { x1: pad, y1: y(0), x2: W - legend, y2: y(0), class: "axis" });
    [0, 50, 100].forEach(function (v) {
      mk("text", { x: 2, y: y(v) + 4, "font-size": 10, fill: "#666" }).textContent = v + "%";
    });
    mk("line", { x1: pad, y1: y(0), x2: pad, y2: y(100), class: "axis" });
    const palette = ["#4477aa", "#ee6677", "#228833", "#ccbb44", "#66ccee", "#aa3377",
                     "#bbbbbb", "#000000", "#994455", "#997700"];
    const lines = belief.classes.map(function (cls, k) {
      const path = mk("polyline", { fill: "none", stroke: palette[k % palette.length],
                                    "stroke-width": 2, class: "belief-line" });
      const t = mk("text", { x: W - legend + 8, y: 14 + 13 * k, fill: palette[k % palette.length],
                             "font-size": 10 });
      t.textContent = cls;
      return path;
    });
    const d = belief.decision;
    const mark = mk("line", { x1: x(d.time), x2: x(d.time), y1: y(0), y2: y(100),
                              class: "decision", visibility: "hidden" });
    const now = mk("line", { x1: pad, x2: pad, y1: y(0), y2: y(100), class: "now" });
    return function update(t) {
      const pts = belief.points.filter(function (p) { return p.time <= t + 1e-9; });
      lines.forEach(function (line, k) {
        line.setAttribute("points", pts.map(function (p, i) {
          const end = i + 1 < pts.length ? pts[i + 1].time : t;
          return x(p.time) + "," + y(p.scores[k]) + " " + x(end) + "," + y(p.scores[k]);
        }).join(" "));
      });
      now.setAttribute("x1", x(t)); now.setAttribute("x2", x(t));
      const decided = t + 1e-9 >= d.time;
      mark.setAttribute("visibility", decided ? "visible" : "hidden");
      return decided;
    };
  }

  function start(THREE, data) {
    const scene = data.scene;
    const chain = data.chain;
    const stage = document.getElementById("stage");
    const player = window.EsecPlayer.create(THREE, stage, scene, { labels: true });
    const play = document.getElementById("play");
    const scrub = document.getElementById("scrub");
    const speed = document.getElementById("speed");
    const clock = document.getElementById("clock");
    const table = document.getElementById("matrix");
    const status = document.getElementById("decision");
    scrub.max = String(scene.duration);
    buildMatrix(table, chain);
    document.getElementById("roles").textContent = ["H", "1", "2", "3", "G"]
      .filter(function (k) { return chain.roles[k]; })
      .map(function (k) { return k + " = " + chain.roles[k]; }).join(",  ");
    const updateBelief = data.belief
      ? buildBelief(document.getElementById("belief"), data.belief, scene.duration) : null;
    if (!data.belief) document.getElementById("belief-box").hidden = true;

    let t = 0, playing = false, last = null;
    function show(time) {
      t = Math.max(0, Math.min(scene.duration, time));
      player.setTime(t);
      const n = shownColumns(chain.start_times, t);
      updateMatrix(table, n);
      scrub.value = String(t);
      clock.textContent = t.toFixed(2) + " / " + scene.duration.toFixed(2) + " s";
      if (updateBelief) {
        const decided = updateBelief(t);
        const d = data.belief.decision;
        status.textContent = decided
          ? "decided: " + d.label + " at column " + d.column + " (" + d.time.toFixed(2) +
            " s, " + d.method + ")" + (data.belief.truth ? "; true action: " + data.belief.truth : "")
          : "undecided";
      }
      return n;
    }
    function tick(now) {
      if (!playing) { last = null; return; }
      if (last !== null) show(t + (now - last) / 1000 * Number(speed.value));
      last = now;
      if (t >= scene.duration) { playing = false; play.textContent = "Play"; return; }
      requestAnimationFrame(tick);
    }
    play.addEventListener("click", function () {
      playing = !playing;
      play.textContent = playing ? "Pause" : "Play";
      if (playing) { if (t >= scene.duration) show(0); requestAnimationFrame(tick); }
    });
    scrub.addEventListener("input", function () { show(Number(scrub.value)); });
    show(0);
    window.esecViewer = {
      seek: show,
      columns: function () { return table.querySelectorAll("thead th.col:not([hidden])").length; },
      totalColumns: chain.columns.length,
      canvas: player.canvas,
      playing: function () { return playing; },
      time: function () { return t; },
    };
    document.body.setAttribute("data-ready", "1");
  }

  window.EsecViewer = { start: start, shownColumns: shownColumns };
})();
