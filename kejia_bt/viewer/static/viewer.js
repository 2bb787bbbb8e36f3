// The KeJia-BT episode viewer: reads an episode record (kejia_bt/episode/episode.schema.json,
// version 1), line by line, from the page itself, from /episode.json or live from a WebSocket,
// and draws, for the tick the scrubber is at: the tree coloured by status (a replan's new
// subtree marked, the one it replaced greyed), the plan as a table, the belief beside the
// percept, the camera frame and the events. No library, no network beyond the page's own server.
(function () {
  "use strict";
  const $ = (id) => document.getElementById(id);
  const M = {
    header: null, nodes: new Map(), shapes: [], ticks: [], times: [], status: [], percept: [], belief: [],
    events: [], plans: [], frames: [], hist: new Map(), firstShape: null, done: null, lastChildren: new Map(),
  };
  let curStatus = new Map(), curPercept = new Set(), curBelief = new Map(), pending = [];
  let followLive = true, current = -1, playing = null, dirty = false;

  // --- the model ---------------------------------------------------------------------------
  function ingest(line) {
    switch (line.event) {
      case "Run": M.header = line; showMeta(); break;
      case "Tree": {
        for (const n of line.nodes) M.nodes.set(n.id, Object.assign({ born: line.tick }, n));
        const children = new Map();
        for (const [k, v] of Object.entries(line.children)) { children.set(Number(k), v); M.lastChildren.set(Number(k), v); }
        const shape = { tick: line.tick, root: line.root, children };
        if (!M.firstShape) M.firstShape = shape;
        M.shapes.push(shape);
        break;
      }
      case "Tick": {
        const i = M.ticks.length;
        const ids = Object.keys(line.nodes);
        if (ids.length) {
          curStatus = new Map(curStatus);
          for (const k of ids) {
            const id = Number(k), v = line.nodes[k], before = curStatus.get(id);
            curStatus.set(id, v);
            if (!before || before[0] !== v[0]) {
              if (!M.hist.has(id)) M.hist.set(id, []);
              M.hist.get(id).push([i, v[0]]);
            }
          }
        }
        if (line.percepts && line.percepts.length) {
          curPercept = new Set(curPercept);
          for (const [, add, remove] of line.percepts) {
            for (const f of remove) curPercept.delete(f);
            for (const f of add) curPercept.add(f);
          }
        }
        if (line.belief) {
          curBelief = new Map(curBelief);
          for (const [k, d] of Object.entries(line.belief)) {
            const s = new Set(curBelief.get(Number(k)) || []);
            for (const f of d.remove) s.delete(f);
            for (const f of d.add) s.add(f);
            curBelief.set(Number(k), s);
          }
        }
        M.ticks.push(line.tick); M.times.push(line.time);
        M.status.push(curStatus); M.percept.push(curPercept); M.belief.push(curBelief);
        break;
      }
      case "Plan": M.plans.push(line); break;
      case "Frame": M.frames.push(line); break;
      default:
        M.events.push(line);
        if (line.event === "Done") M.done = line;
    }
  }

  function indexOfTick(tick) {  // the last tick index whose tick <= tick
    let lo = 0, hi = M.ticks.length - 1, best = 0;
    while (lo <= hi) {
      const mid = (lo + hi) >> 1;
      if (M.ticks[mid] <= tick) { best = mid; lo = mid + 1; } else hi = mid - 1;
    }
    return best;
  }
  function lastBefore(list, tick) {
    let found = null;
    for (const x of list) { if (x.tick <= tick) found = x; else break; }
    return found;
  }
  function everChildren(id) {  // every child a node had, in order of appearance, with when it left
    const seen = new Map();
    for (const shape of M.shapes) {
      for (const c of shape.children.get(id) || []) if (!seen.has(c)) seen.set(c, { id: c, from: shape.tick, gone: null });
      for (const [c, info] of seen) if (info.gone === null && !(shape.children.get(id) || []).includes(c)) info.gone = shape.tick;
    }
    return [...seen.values()];
  }
  function subtreesOf(planId) {  // the subtrees the plan node's plans grafted, in order (not the placeholder)
    const initial = new Set(M.firstShape ? (M.firstShape.children.get(planId) || []) : []);
    return everChildren(planId).filter((c) => !initial.has(c.id)).map((c) => c.id);
  }

  // --- drawing -----------------------------------------------------------------------------
  function el(tag, attrs, ...kids) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "class") e.className = v; else if (k === "text") e.textContent = v; else e.setAttribute(k, v);
    }
    for (const k of kids) if (k != null) e.append(k);
    return e;
  }
  function fl(f, cls) { return el("span", { class: "fl" + (cls ? " " + cls : ""), text: f }); }

  function showMeta() {
    const h = M.header;
    $("meta").textContent = `${h.tree} · world ${h.world}` + (h.scenario ? ` · ${h.scenario}` : "") +
      (h.seed != null ? ` · seed ${h.seed}` : "");
  }

  function drawTree(i) {
    const T = M.ticks[i], status = M.status[i];
    const shape = lastBefore(M.shapes, T);
    const box = $("treeview");
    box.replaceChildren();
    if (!shape) return;
    const draw = (id, path) => {
      const n = M.nodes.get(id);
      if (!n) return null;
      const [st, fb] = status.get(id) || ["INVALID", ""];
      const p = path ? path + "/" + n.name : n.name;
      const row = el("div", { class: "node", "data-node-id": String(id), "data-status": st, "data-path": p, "data-type": n.type },
        el("span", { class: "st", text: st === "INVALID" ? "idle" : st.toLowerCase() }),
        el("span", { class: "ty", text: n.type }), el("span", { class: "nm", text: n.name }),
        fb ? el("span", { class: "fb", text: fb }) : null);
      const wrap = el("div", { class: "subtree" }, row);
      // a replaced subtree is no longer in the current shape: its nodes keep the children they had
      const kids = shape.children.has(id) ? shape.children.get(id) : (M.lastChildren.get(id) || []);
      const box2 = el("div", { class: "children" });
      if (n.type === "Plan") {
        for (const c of everChildren(id)) {
          if (c.from > T) continue;
          const sub = draw(c.id, p);
          if (!sub) continue;
          if (c.gone !== null && c.gone <= T) {
            sub.classList.add("replaced");
            sub.dataset.replacedAt = String(c.gone);
            const d = el("details", { class: "subtree replaced", "data-replaced-at": String(c.gone) },
              el("summary", { text: `${M.nodes.get(c.id).name}: replaced at tick ${c.gone}` }), sub);
            box2.append(d);
            continue;
          }
          if (c.from > 0 && T - c.from <= 20) {
            sub.classList.add("fresh");
            sub.dataset.graftedAt = String(c.from);
            sub.insertBefore(el("span", { class: "badge", text: `grafted at tick ${c.from}` }), sub.children[1] || null);
          }
          box2.append(sub);
        }
      } else {
        for (const c of kids) { const sub = draw(c, p); if (sub) box2.append(sub); }
      }
      if (box2.children.length) wrap.append(box2);
      return wrap;
    };
    const top = draw(shape.root, "");
    if (top) box.append(top);
  }

  function planInForce(T) {
    let plan = null;
    for (const p of M.plans) if (p.tick <= T) plan = p;
    return plan;
  }

  function drawPlan(i) {
    const T = M.ticks[i];
    const body = $("plan").querySelector("tbody");
    body.replaceChildren();
    const plan = planInForce(T);
    if (!plan) { $("plantitle").textContent = "Plan: none yet"; return; }
    const ofNode = M.plans.filter((p) => p.node === plan.node);
    const k = ofNode.indexOf(plan);
    const subtree = subtreesOf(plan.node)[k];
    $("plantitle").textContent = `Plan ${k + 1} of ${plan.name} (${plan.reason}, made at tick ${plan.tick}): ${plan.steps.length} steps`;
    const obs = new Set(plan.observable);
    const guards = new Map();
    const shape = lastBefore(M.shapes, Math.max(T, plan.tick));
    const seq = subtree != null ? (shape && shape.children.get(subtree)) || everChildren(subtree).map((c) => c.id) : [];
    for (const g of seq) { const n = M.nodes.get(g); if (n && n.step != null) guards.set(n.step, g); }
    const state = new Set(plan.initial);
    for (const s of plan.steps) {
      const predicted = [...s.add.filter((f) => obs.has(f)).map((f) => ["+", f]), ...s.remove.filter((f) => obs.has(f)).map((f) => ["-", f])];
      for (const f of s.remove) state.delete(f);
      for (const f of s.add) state.add(f);
      const g = guards.get(s.index);
      const [st] = (g != null && M.status[i].get(g)) || ["INVALID"];
      let start = null, end = null;
      for (const [j, v] of (g != null && M.hist.get(g)) || []) {
        if (j > i) break;
        if (start === null && v !== "INVALID") start = j;
        if (start !== null && (v === "SUCCESS" || v === "FAILURE")) { end = j; break; }
      }
      const at = end !== null ? end : i;
      const seen = M.percept[at];
      const observed = start === null ? [] : predicted.map(([sign, f]) => {
        const ok = sign === "+" ? seen.has(f) : !seen.has(f);
        return fl(sign + f, ok ? "ok" : end !== null ? "bad" : "");  // a running step's effects may be half-done
      });
      const dur = start === null ? "" : ((M.times[end !== null ? end : i] - M.times[start]).toFixed(2) + " s" + (end === null ? " …" : ""));
      body.append(el("tr", { "data-step": String(s.index), "data-action": s.action, "data-status": st },
        el("td", { class: "num", text: String(s.index) }), el("td", { text: s.action }),
        el("td", { class: "status", text: st === "INVALID" ? (start === null ? "pending" : "idle") : st.toLowerCase() }),
        el("td", { class: "num", text: start === null ? "" : `${M.times[start].toFixed(2)} s` }),
        el("td", { class: "num", text: dur }),
        el("td", {}, ...predicted.map(([sign, f]) => fl(sign + f, sign === "-" ? "removed" : ""))),
        el("td", {}, ...observed)));
    }
  }

  function drawState(i) {
    const T = M.ticks[i];
    const plan = planInForce(T);
    const percept = M.percept[i];
    const believed = plan ? (M.belief[i].get(plan.node) || new Set(plan.initial)) : new Set();
    const obs = plan ? new Set(plan.observable) : null;
    const shown = (s) => [...s].filter((f) => !obs || obs.has(f)).sort();
    const b = $("belief"), p = $("percept");
    b.replaceChildren(...shown(believed).map((f) => fl(f, percept.has(f) ? "" : "diff")));
    p.replaceChildren(...shown(percept).map((f) => fl(f, believed.has(f) ? "" : "diff")));
    const conflict = lastBefore(M.events.filter((e) => e.event === "ConflictDetected"), T);
    $("conflict").textContent = conflict ? `last conflict (tick ${conflict.tick}, ${conflict.kind}) at ${String(conflict.step).padStart(2, "0")} ${conflict.action}: ` +
      `expected ${conflict.expected.join(", ") || "-"}; observed ${conflict.unexpected.join(", ") || "-"}` : "";
  }

  function drawFrame(i) {
    const f = lastBefore(M.frames, M.ticks[i]);
    const box = $("frameview");
    if (!f) { if (M.frames.length) box.replaceChildren(el("span", { class: "none", text: "no frame yet" })); return; }
    let img = box.querySelector("img");
    if (!img) { img = el("img", { alt: "camera" }); box.replaceChildren(img, el("div", { class: "cap" })); }
    if (img.dataset.tick !== String(f.tick)) {
      img.src = `data:${f.mime};base64,${f.data}`;
      img.dataset.tick = String(f.tick);
      box.querySelector(".cap").textContent = `tick ${f.tick}, t = ${f.time.toFixed(2)} s`;
    }
  }

  function describe(e) {
    switch (e.event) {
      case "PlanMade": return `plan (${e.reason}): ${e.actions.join(" ")}`;
      case "ConflictDetected": return `${e.kind} at ${String(e.step).padStart(2, "0")} ${e.action}: expected ${e.expected.join(", ") || "-"}; observed ${e.unexpected.join(", ") || "-"}${e.reason ? "; " + e.reason : ""}`;
      case "Replanned": return `replanned: ${e.steps} steps, ${(e.latency_s * 1000).toFixed(1)} ms from detection to the new tree's first tick`;
      case "Disturbance": return `person: ${e.say} (${[...e.added.map((f) => "+" + f), ...e.removed.map((f) => "-" + f)].join(" ")})`;
      case "BeliefUpdated": return `belief corrected at ${e.action}: ${[...e.expected.map((f) => "-" + f), ...e.unexpected.map((f) => "+" + f)].join(" ")}`;
      case "StepStarted": return `start ${String(e.step).padStart(2, "0")} ${e.action}`;
      case "StepFinished": return `${e.status.toLowerCase()} ${String(e.step).padStart(2, "0")} ${e.action}`;
      case "NoPlanFound": return `${e.status}: ${e.explanation}`;
      case "Done": return `done: ${e.outcome} (${e.reason}); ${e.replans} replans`;
      case "Dialogue": return `asked: ${e.question} answered: ${e.answer}`;
      default: return e.event;
    }
  }

  function drawEvents(i) {
    const T = M.ticks[i];
    const list = $("eventlist");
    const upto = M.events.filter((e) => e.tick <= T);
    list.replaceChildren(...upto.slice(-60).map((e) => el("li", { class: e.event + (e.tick === T ? " now" : ""), "data-tick": String(e.tick) },
      el("span", { class: "t", text: `${e.time.toFixed(2)} s #${e.tick}` }), describe(e))));
    list.parentElement.scrollTop = list.parentElement.scrollHeight;
  }

  function drawMarkers() {
    const box = $("markers");
    box.replaceChildren();
    const n = Math.max(1, M.ticks.length - 1);
    const kinds = { ConflictDetected: "conflict", Disturbance: "disturbance", BeliefUpdated: "belief", Done: "done" };
    for (const e of M.events) {
      let kind = kinds[e.event];
      if (e.event === "PlanMade" && e.reason !== "initial") kind = "replan";
      if (!kind) continue;
      const m = el("div", { class: "marker " + kind, "data-tick": String(e.tick), title: `tick ${e.tick}: ${describe(e)}` });
      m.style.left = (100 * indexOfTick(e.tick) / n) + "%";
      m.addEventListener("click", () => setIndex(indexOfTick(e.tick)));
      box.append(m);
    }
  }

  function setIndex(i) {
    if (!M.ticks.length) return;
    i = Math.max(0, Math.min(M.ticks.length - 1, i));
    current = i;
    $("scrubber").value = String(i);
    followLive = i === M.ticks.length - 1;
    $("tickinfo").textContent = `tick ${M.ticks[i]} · ${M.times[i].toFixed(2)} s of ${M.times[M.times.length - 1].toFixed(2)} s`;
    document.body.dataset.tick = String(M.ticks[i]);
    drawTree(i); drawPlan(i); drawState(i); drawFrame(i); drawEvents(i);
  }

  function refresh() {
    const s = $("scrubber");
    s.max = String(Math.max(0, M.ticks.length - 1));
    drawMarkers();
    setIndex(followLive || current < 0 ? M.ticks.length - 1 : current);
  }

  // --- wiring ------------------------------------------------------------------------------
  $("scrubber").addEventListener("input", (e) => setIndex(Number(e.target.value)));
  $("play").addEventListener("click", () => {
    if (playing) { clearInterval(playing); playing = null; $("play").textContent = "play"; return; }
    if (current >= M.ticks.length - 1) setIndex(0);
    $("play").textContent = "pause";
    const dt = (M.header && M.header.dt) || 0.05;
    playing = setInterval(() => {
      if (current >= M.ticks.length - 1) { clearInterval(playing); playing = null; $("play").textContent = "play"; return; }
      setIndex(current + 1);
    }, Math.max(10, dt * 1000));
  });
  document.addEventListener("keydown", (e) => {
    if (e.target.tagName === "INPUT" && e.target.type !== "range") return;
    if (e.key === "ArrowRight") setIndex(current + 1); else if (e.key === "ArrowLeft") setIndex(current - 1);
  });

  function loaded(lines) {
    for (const l of lines) ingest(l);
    refresh();
    document.body.dataset.ready = "1";
  }

  const source = window.KEJIA_SOURCE || { mode: "embedded" };
  if (source.mode === "embedded") {
    loaded(JSON.parse($("episode-data").textContent));
  } else if (source.mode === "fetch") {
    fetch(source.url).then((r) => r.json()).then(loaded).catch((err) => { $("live").textContent = "cannot load the record: " + err; });
  } else if (source.mode === "live") {
    $("live").textContent = "● live";
    const ws = new WebSocket(`ws://${location.host}${source.url}`);
    ws.onmessage = (msg) => {
      for (const l of JSON.parse(msg.data)) ingest(l);
      if (!dirty) { dirty = true; requestAnimationFrame(() => { dirty = false; refresh(); document.body.dataset.ready = "1"; }); }
      if (M.done) $("live").textContent = "run finished";
    };
    ws.onclose = () => { if (!M.done) $("live").textContent = "disconnected"; };
  }
  window.kejia = { model: M, setIndex, setTick: (t) => setIndex(indexOfTick(t)), ingest, refresh };
})();
