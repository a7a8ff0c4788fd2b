// The explorer: controls built from FIELDS, the state in the URL query (the scenario's TOML
// keys as parameters), debounced requests to POST /api/run (a superseded one is aborted),
// errors next to the control they concern (the last good result stays), plots and the crawler.
"use strict";

// [key, label, unit, kind, default, valid range (shown), slider [min, max, step]]
// kinds: int, num, optnum (empty: left out), p (number or inf), bool, list (comma separated),
// sel:a|b|c
const COMMON = {
  length: ["length", "L, length of one segment", "length", "num", "1", "> 0", [0.1, 5, 0.1]],
  p: ["p", "p, friction exponent", "1", "p", "100", "[0, ∞] (∞: free slip / perfect grip)", [0, 200, 1]],
  period: ["period", "T, period", "time", "num", "1", "> 0"],
  force: ["force", "F_e, external force", "μ·length²/time", "num", "0", "any"],
  mu: ["mu", "μ, friction coefficient", "force·time/length²", "num", "1", "> 0"],
};
const FIELDS = {
  gait: [
    ["segments", "N, number of segments", "1", "int", "15", "2 … 10⁶ (dense solver ≤ 1000)", [2, 200, 1]],
    COMMON.length,
    ["p", "p, friction exponent", "1", "num", "100", "[0, ∞), finite (V ∝ p − 1)", [0, 200, 1]],
    ["w", "w, control-cost weight in G = D(0) + wI", "cost·time", "num", "1", "≥ 0", [0, 10, 0.05]],
    ["a", "A, cost matrix of ∫Aε·ε", "", "sel:zero|identity|dissipation", "zero", ""],
    ["b", "B, cost matrix of ∫Bε̇·ε̇", "", "sel:dissipation|identity|zero", "dissipation", ""],
    COMMON.period,
    ["cost", "c, cost per period", "cost", "num", "1", "> 0"],
    ["direction", "direction of motion", "", "sel:right|left", "right", ""],
    ["periodic", "periodic (infinite) crawler", "", "bool", "false", "a = zero with b = dissipation or identity"],
    ["solver", "eigensolver", "", "sel:auto|structured|dense", "auto", ""],
  ],
  simulate: [
    ["segments", "N, number of segments", "1", "int", "15", "2 … 10⁴", [2, 200, 1]],
    COMMON.length, COMMON.p,
    ["amplitude", "ρ, strain amplitude", "1", "num", "0.3", "|ρ| < 1", [0, 0.9, 0.01]],
    ["phase-step", "Δφ, phase step between segments", "rad", "num", "0.6283185307179586", "any", [-3.14, 3.14, 0.01]],
    COMMON.period,
    ["periods", "K, periods simulated", "1", "int", "10", "≥ 1; K × samples ≤ 10⁶"],
    ["samples-per-period", "trajectory samples per period", "1", "int", "100", "≥ 1"],
    COMMON.force, COMMON.mu,
  ],
  wave: [
    ["shape", "profile shape", "", "sel:smooth|square|fourier", "smooth", ""],
    ["amplitude", "E₀ (δ for square), strain amplitude", "1", "num", "0.6", "|E₀| < 1", [0, 0.9, 0.01]],
    ["speed", "c, wave speed", "length/time", "num", "1.5", "≠ 0", [-5, 5, 0.1]],
    ["length", "L, length of the body", "length", "num", "1", "> 0"],
    ["wavelength", "λ, wavelength (empty: L)", "length", "optnum", "", "≥ L/127"],
    COMMON.p,
    ["xi", "ξ, extended length (square only)", "length", "optnum", "", "(0, λ)"],
    ["t-end", "final time", "time", "num", "4", "≤ 100 wave periods"],
    ["samples", "trajectory samples", "1", "int", "401", "2 … 10⁴"],
    COMMON.force, COMMON.mu,
  ],
  fang: [
    ["segments", "N, number of segments", "1", "int", "25", "2 … 200", [2, 200, 1]],
    COMMON.length, COMMON.p,
    ["amplitude", "strain amplitude", "1", "num", "0.0009765625", "> 0"],
    ["period", "T, period", "time", "num", "6.283185307179586", "> 0"],
    ["starts", "starts of the phase optimiser", "1", "int", "4", "1 … 100"],
    ["seed", "random seed", "1", "int", "0", "≥ 0"],
  ],
  optimize: [
    ["segments", "N, number of segments", "1", "int", "10", "2 …; N·K ≤ 160", [2, 40, 1]],
    COMMON.length, COMMON.p,
    ["w", "w, control-cost weight", "cost·time", "num", "1", "≥ 0"],
    ["cost", "c, dissipated energy per period", "cost", "num", "1", "> 0"],
    ["harmonics", "K, harmonics per segment", "1", "int", "3", "≥ 1; N·K ≤ 160"],
    COMMON.period,
    ["margin", "admissibility margin", "1", "num", "0.1", "(0, 1)"],
    COMMON.force, COMMON.mu,
  ],
};

const $ = id => document.getElementById(id);
const fieldsOf = () => FIELDS[$("ctl-command").value];
let timer = null, inflight = null, anim = null;
let last = null; // the last good result: {scenario, text, result}

function build(values) {
  const box = $("fields");
  box.textContent = "";
  for (const [key, label, unit, kind, def, hint, slider] of fieldsOf()) {
    const div = document.createElement("div");
    div.className = "field"; div.id = "f-" + key;
    const lab = document.createElement("label");
    lab.htmlFor = "ctl-" + key;
    lab.textContent = `${key}: ${label}` + (unit ? ` [${unit}]` : "");
    div.appendChild(lab);
    const v = values[key] !== undefined ? values[key] : def;
    let input;
    if (kind.startsWith("sel:")) {
      input = document.createElement("select");
      for (const o of kind.slice(4).split("|")) {
        const opt = document.createElement("option"); opt.value = o; opt.textContent = o;
        input.appendChild(opt);
      }
      if (![...input.options].some(o => o.value === v)) {
        const opt = document.createElement("option"); opt.value = v; opt.textContent = v;
        input.appendChild(opt);
      }
      input.value = v;
    } else if (kind === "bool") {
      input = document.createElement("input"); input.type = "checkbox";
      input.checked = v === "true" || v === "1";
    } else {
      input = document.createElement("input"); input.type = "text"; input.value = v;
      input.inputMode = "decimal";
    }
    input.id = "ctl-" + key; input.name = key; input.dataset.kind = kind;
    input.addEventListener("input", () => { syncSlider(key); schedule(); });
    input.addEventListener("change", schedule);
    div.appendChild(input);
    if (kind === "p") {
      const inf = document.createElement("button");
      inf.type = "button"; inf.textContent = "∞"; inf.title = "p = ∞ (perfect grip / free slip)";
      inf.addEventListener("click", () => { input.value = "inf"; syncSlider(key); schedule(); });
      div.appendChild(inf);
    }
    if (slider) {
      const r = document.createElement("input");
      r.type = "range"; r.id = "slider-" + key;
      [r.min, r.max, r.step] = slider.map(String);
      r.addEventListener("input", () => { input.value = r.value; schedule(); });
      div.appendChild(r);
    }
    const h = document.createElement("div"); h.className = "hint";
    h.textContent = hint ? "valid: " + hint : ""; div.appendChild(h);
    const e = document.createElement("div"); e.className = "err"; e.id = "err-" + key;
    div.appendChild(e);
    box.appendChild(div);
    syncSlider(key);
  }
}

function syncSlider(key) {
  const r = $("slider-" + key), i = $("ctl-" + key);
  if (r && i && Number.isFinite(Number(i.value)) && i.value.trim() !== "") r.value = i.value;
}

// the control values as strings (what the URL holds)
function values() {
  const out = { command: $("ctl-command").value };
  for (const [key, , , kind] of fieldsOf()) {
    const i = $("ctl-" + key);
    out[key] = kind === "bool" ? String(i.checked) : i.value.trim();
  }
  return out;
}

const NUMBER = /^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/;
// the scenario as JSON with the TOML keys (strings that are not numbers go as strings, so the
// library names what is wrong with them)
function scenario() {
  const v = values(), s = { command: v.command };
  for (const [key, , , kind] of fieldsOf()) {
    const t = v[key];
    if (kind === "bool") s[key] = t === "true";
    else if (kind.startsWith("sel:")) s[key] = t;
    else if (t === "") { if (kind !== "optnum") s[key] = t; }
    else if (kind === "list") s[key] = t.split(",").map(x => NUMBER.test(x.trim()) ? Number(x) : x.trim());
    else if (kind === "p" && /^\+?inf(inity)?$/i.test(t)) s[key] = "inf";
    else s[key] = NUMBER.test(t) ? Number(t) : t;
  }
  return s;
}

function writeURL() {
  const q = new URLSearchParams(values());
  history.replaceState(null, "", "?" + q.toString());
}

function schedule() {
  clearTimeout(timer);
  timer = setTimeout(update, 150);
}

function clearErrors() {
  document.querySelectorAll(".field.invalid").forEach(f => f.classList.remove("invalid"));
  document.querySelectorAll(".err").forEach(e => e.textContent = "");
}

function showError(err) {
  const f = err.option && $("f-" + err.option);
  // the API's message is `run`'s; its `<inline>:LINE:COL:` locates the key in the TOML text
  const msg = String(err.error).replace(/^<inline>:\d+(:\d+)?: /, "") + (err.cap !== undefined ? ` (cap ${err.cap})` : "");
  if (f) { f.classList.add("invalid"); $("err-" + err.option).textContent = msg; }
  else $("general-error").textContent = (err.option ? `${err.option}: ` : "") + msg;
}

async function post(body, signal) {
  const r = await fetch("/api/run", {
    method: "POST", headers: { "content-type": "application/json" },
    body: JSON.stringify(body), signal,
  });
  return { ok: r.ok, status: r.status, text: await r.text() };
}

async function update() {
  writeURL();
  if (inflight) inflight.abort();
  const ctl = new AbortController(); inflight = ctl;
  const body = scenario();
  $("status").textContent = "computing…";
  const t0 = performance.now();
  let r;
  try { r = await post(body, ctl.signal); }
  catch (e) { if (e.name !== "AbortError") { $("status").textContent = "request failed: " + e; } return; }
  if (ctl !== inflight) return;
  clearErrors();
  if (!r.ok) {
    let err;
    try { err = JSON.parse(r.text); } catch (_) { err = { error: r.text, option: null }; }
    showError(err);
    $("status").textContent = `HTTP ${r.status}` + (last ? ": the last good result is shown" : "");
    document.body.dataset.state = "error";
    return;
  }
  const ms = performance.now() - t0;
  last = { scenario: body, text: r.text, result: JSON.parse(r.text) };
  render(last.result);
  $("status").textContent = `${body.command}: answered in ${ms.toFixed(0)} ms`;
  document.body.dataset.state = "ok";
  document.body.dataset.rendered = String(Number(document.body.dataset.rendered || 0) + 1);
  crawl(last, ctl.signal);
}

function num(v) { return typeof v === "number" ? String(v) : (v === undefined ? "–" : String(v)); }

function render(res) {
  $("eigenvalue").textContent = num(res.eigenvalue);
  $("predicted").textContent = res.command === "gait" ? num(res.displacement_per_period) : "–";
  $("nonlinear").textContent = res.command === "gait" ? num(res.nonlinear_displacement_per_period ?? res.nonlinear_note)
    : num(res.displacement_per_period);
  $("direction").textContent = num(res.direction);
  const tab = $("summary"); tab.textContent = "";
  for (const [k, v] of Object.entries(res)) {
    if (typeof v === "object" && v !== null) continue;
    const tr = tab.insertRow(); tr.insertCell().textContent = k; tr.insertCell().textContent = num(v);
  }
  if (res.command === "gait" && Array.isArray(res.moduli)) {
    const n = res.moduli.map((_, i) => i + 1);
    Plot.dotsAndLine($("plot-moduli"), n, res.moduli, n.map(() => res.ipd.rho), "segment n");
    const wrap = x => Math.atan2(Math.sin(x), Math.cos(x));
    Plot.dotsAndLine($("plot-phases"), n, res.phases, n.map(k => wrap(k * res.ipd.step + res.ipd.theta0)), "segment n");
    const N = res.moduli.length, cols = Math.min(N, 400), rows = 60;
    const field = [];
    for (let i = 0; i < rows; i++) {
      const t = res.period * i / (rows - 1), row = [];
      for (let c = 0; c < cols; c++) {
        const j = Math.floor(c * N / cols);
        row.push(res.moduli[j] * Math.sin(2 * Math.PI * res.harmonic * t / res.period + res.phases[j]));
      }
      field.push(row);
    }
    Plot.heatmap($("plot-field"), field, "segment n");
  } else {
    for (const id of ["plot-moduli", "plot-phases", "plot-field"])
      Plot.clear($(id), res.command === "gait" ? "per-segment arrays left out" : `no gait plot for ${res.command}`);
  }
}

// The crawler from the nonlinear simulation (eq. 11) of the shown gait: x0(t) from simulate's
// trajectory, the nodes x_k = x0 + L Σ_{n≤k} (1 + ε_n(t)) (eq. 9).
async function crawl(good, signal) {
  if (anim) cancelAnimationFrame(anim);
  const res = good.result, s = good.scenario, canvas = $("crawler");
  let N, L = Number(s.length), T, strain, sim;
  if (res.command === "gait" && Array.isArray(res.moduli) && !res.periodic && res.harmonic === 1 && res.moduli.length <= 1000) {
    N = res.moduli.length; T = res.period;
    strain = (n, t) => res.moduli[n] * Math.sin(2 * Math.PI * t / T + res.phases[n]);
    sim = { command: "simulate", segments: N, length: s.length, p: s.p, amplitudes: res.moduli, phases: res.phases, period: T, periods: 3, "samples-per-period": 60, format: "csv" };
  } else if (res.command === "simulate" && typeof s.amplitude === "number" && s.segments <= 1000) {
    N = s.segments; T = Number(s.period);
    strain = (n, t) => s.amplitude * Math.sin(2 * Math.PI * t / T + (n + 1) * s["phase-step"]);
    sim = Object.assign({}, s, { periods: Math.min(3, s.periods), "samples-per-period": 60, format: "csv" });
  } else {
    Plot.clear(canvas, "no animation for this view (gait: finite crawler, N ≤ 1000; simulate: N ≤ 1000)");
    return;
  }
  let r;
  try { r = await post(sim, signal); } catch (_) { return; }
  if (!r.ok) { Plot.clear(canvas, "the simulation failed: " + r.text.slice(0, 80)); return; }
  const lines = r.text.trim().split("\n"), head = lines[0].split(",");
  const it = head.indexOf("t"), ix = head.indexOf("x0");
  const frames = lines.slice(1).map(l => l.split(",").map(Number)).map(c => [c[it], c[ix]]);
  let m = 0;
  for (let n = 0; n < N; n++) for (let k = 0; k < 8; k++) m = Math.max(m, Math.abs(strain(n, T * k / 8)));
  const x0s = frames.map(f => f[1]);
  const lo = Math.min(...x0s), span = N * L * (1 + m) + (Math.max(...x0s) - lo);
  const ctx = canvas.getContext("2d"), W = canvas.width, H = canvas.height;
  const start = performance.now();
  const draw = now => {
    const f = frames[Math.floor((now - start) / 40) % frames.length];
    const [t, x0] = f;
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
    const px = x => 10 + (x - lo) / span * (W - 20);
    let x = x0;
    for (let n = 0; n < N; n++) {
      const e = strain(n, t), next = x + L * (1 + e);
      ctx.fillStyle = Plot.colour(e, m);
      const h = 30 / Math.sqrt(1 + e);
      ctx.fillRect(px(x), H / 2 - h / 2, Math.max(px(next) - px(x) - 0.5, 0.5), h);
      if (N <= 200) { ctx.strokeStyle = "#888"; ctx.strokeRect(px(x), H / 2 - h / 2, Math.max(px(next) - px(x) - 0.5, 0.5), h); }
      x = next;
    }
    ctx.fillStyle = "#333"; ctx.font = "11px sans-serif"; ctx.textAlign = "left";
    ctx.fillText(`t = ${t.toFixed(2)}   x0 = ${x0.toPrecision(6)}`, 10, 14);
    anim = requestAnimationFrame(draw);
  };
  anim = requestAnimationFrame(draw);
}

function download(name, type, text) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name; document.body.appendChild(a); a.click(); a.remove();
}

function toml(s) {
  const val = v => Array.isArray(v) ? "[" + v.map(val).join(", ") + "]"
    : typeof v === "string" ? JSON.stringify(v) : String(v);
  return Object.entries(s).map(([k, v]) => `${k} = ${val(v)}`).join("\n") + "\n";
}

function init() {
  const q = new URLSearchParams(location.search), v = {};
  for (const [k, val] of q) v[k] = val;
  if (v.command && FIELDS[v.command]) $("ctl-command").value = v.command;
  else if (v.command) $("general-error").textContent = `command: unknown command \`${v.command}\` in the URL; allowed: ${Object.keys(FIELDS).join(", ")}`;
  build(v);
  const known = new Set(["command", ...fieldsOf().map(f => f[0])]);
  const extra = Object.keys(v).filter(k => !known.has(k));
  if (extra.length) $("general-error").textContent += ` (URL parameters not used here: ${extra.join(", ")})`;
  $("ctl-command").addEventListener("change", () => { build({}); update(); });
  $("dl-toml").addEventListener("click", () => download("scenario.toml", "application/toml", toml(scenario())));
  $("dl-json").addEventListener("click", () => last && download("result.json", "application/json", last.text));
  $("dl-csv").addEventListener("click", async () => {
    if (!last) return;
    const r = await post(Object.assign({}, last.scenario, { format: "csv" }));
    if (r.ok) download("result.csv", "text/csv", r.text); else showError(JSON.parse(r.text));
  });
  update();
}
init();
