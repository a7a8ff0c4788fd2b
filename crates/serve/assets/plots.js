// Hand-written canvas plots for the explorer (no library): a dot + line plot with axes, a
// diverging heat map and the strain colour scale. Everything draws from numbers the API gave.
"use strict";
const Plot = (() => {
  const M = { l: 52, r: 10, t: 10, b: 28 };

  function range(values) {
    let lo = Infinity, hi = -Infinity;
    for (const v of values) if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    if (!Number.isFinite(lo)) return [0, 1];
    if (lo === hi) { const d = Math.abs(lo) * 0.1 || 1; return [lo - d, hi + d]; }
    const pad = (hi - lo) * 0.05;
    return [lo - pad, hi + pad];
  }

  function fmt(v) {
    const a = Math.abs(v);
    return (a !== 0 && (a < 1e-3 || a >= 1e4)) ? v.toExponential(1) : String(+v.toPrecision(3));
  }

  // round tick positions in [lo, hi]: multiples of 1, 2, 2.5 or 5 × 10^k, about six of
  // them; each with a label that has just the decimals its step needs
  function ticks(lo, hi) {
    const raw = (hi - lo) / 6;
    if (!(raw > 0) || !Number.isFinite(raw)) return [{ v: lo, label: fmt(lo) }];
    const e = Math.floor(Math.log10(raw));
    const mag = Math.pow(10, e);
    const m = [1, 2, 2.5, 5, 10].find(m => m * mag >= raw * (1 - 1e-12));
    const step = m * mag;
    // decimals of the step (2.5 × 10^e needs one more than 10^e)
    const dec = Math.max(0, -e + (m === 2.5 ? 1 : 0));
    const big = Math.max(Math.abs(lo), Math.abs(hi));
    const sci = big >= 1e5 || big < 1e-3;
    const out = [];
    for (let k = Math.ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * step; k++) {
      const v = k * step;
      const label = k === 0 ? "0" : sci ? v.toExponential(Math.min(12, Math.max(1, Math.ceil(Math.log10(big / step)))))
        : v.toFixed(Math.min(dec, 20));
      out.push({ v, label });
    }
    return out;
  }

  function frame(canvas, xr, yr, xlabel) {
    const ctx = canvas.getContext("2d");
    const W = canvas.width, H = canvas.height;
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
    const px = x => M.l + (x - xr[0]) / (xr[1] - xr[0]) * (W - M.l - M.r);
    const py = y => H - M.b - (y - yr[0]) / (yr[1] - yr[0]) * (H - M.t - M.b);
    ctx.strokeStyle = "#888"; ctx.lineWidth = 1;
    ctx.strokeRect(M.l, M.t, W - M.l - M.r, H - M.t - M.b);
    ctx.fillStyle = "#333"; ctx.font = "11px sans-serif";
    ctx.textAlign = "right";
    for (const t of ticks(yr[0], yr[1])) ctx.fillText(t.label, M.l - 4, py(t.v) + 4);
    ctx.textAlign = "center";
    for (const t of ticks(xr[0], xr[1])) ctx.fillText(t.label, px(t.v), H - M.b + 13);
    if (xlabel) { ctx.textAlign = "center"; ctx.fillText(xlabel, (M.l + W - M.r) / 2, H - 3); }
    return { ctx, px, py };
  }

  // dots (xs, ys) and an optional line (xs, line) over them
  function dotsAndLine(canvas, xs, ys, line, xlabel) {
    const xr = range(xs), yr = range(ys.concat(line || []));
    const { ctx, px, py } = frame(canvas, xr, yr, xlabel);
    if (line) {
      ctx.strokeStyle = "#e76f51"; ctx.lineWidth = 2; ctx.beginPath();
      xs.forEach((x, i) => i ? ctx.lineTo(px(x), py(line[i])) : ctx.moveTo(px(x), py(line[i])));
      ctx.stroke();
    }
    ctx.fillStyle = "#264653";
    const r = xs.length > 200 ? 1.2 : 3;
    xs.forEach((x, i) => { ctx.beginPath(); ctx.arc(px(x), py(ys[i]), r, 0, 2 * Math.PI); ctx.fill(); });
  }

  // diverging colour of v in [-m, m]: blue (contracted) – white – red (extended)
  function colour(v, m) {
    const s = m > 0 ? Math.max(-1, Math.min(1, v / m)) : 0;
    const a = Math.abs(s);
    const [r, g, b] = s >= 0 ? [255, 255 - 180 * a, 255 - 200 * a] : [255 - 200 * a, 255 - 150 * a, 255];
    return `rgb(${r | 0},${g | 0},${b | 0})`;
  }

  // values[i][j]: row i (time, down), column j (segment, across)
  function heatmap(canvas, values, xlabel) {
    const ctx = canvas.getContext("2d");
    const W = canvas.width, H = canvas.height;
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
    let m = 0;
    for (const row of values) for (const v of row) m = Math.max(m, Math.abs(v));
    const rows = values.length, cols = values[0] ? values[0].length : 0;
    const w = (W - M.l - M.r) / Math.max(cols, 1), h = (H - M.t - M.b) / Math.max(rows, 1);
    for (let i = 0; i < rows; i++) for (let j = 0; j < cols; j++) {
      ctx.fillStyle = colour(values[i][j], m);
      ctx.fillRect(M.l + j * w, M.t + i * h, Math.ceil(w), Math.ceil(h));
    }
    ctx.strokeStyle = "#888"; ctx.strokeRect(M.l, M.t, W - M.l - M.r, H - M.t - M.b);
    ctx.fillStyle = "#333"; ctx.font = "11px sans-serif"; ctx.textAlign = "right";
    ctx.fillText("t = 0", M.l - 4, M.t + 10); ctx.fillText("t = T", M.l - 4, H - M.b);
    ctx.textAlign = "center";
    ctx.fillText(xlabel + `   |ε| ≤ ${fmt(m)}`, (M.l + W - M.r) / 2, H - 8);
    return m;
  }

  function clear(canvas, text) {
    const ctx = canvas.getContext("2d");
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, canvas.width, canvas.height);
    ctx.fillStyle = "#777"; ctx.font = "12px sans-serif"; ctx.textAlign = "center";
    ctx.fillText(text, canvas.width / 2, canvas.height / 2);
  }

  return { dotsAndLine, heatmap, colour, clear, range, ticks };
})();
