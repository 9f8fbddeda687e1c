// Panel D's plot (Fig. 11): reference angle, trigger points, the controller's drive (target) and reconstruction of
// one DOF, drawn on a canvas, with trigger editing by mouse:
//   click on empty space   add a trigger there (its value is the reference angle at that time)
//   drag a trigger         move it in time (value follows the reference; hold shift to set it freely); the page
//                          may move the key at that time in every DOF (its onTriggers gets the move)
//   right-click a trigger  remove it
// The first and last triggers (start and end of the clip, Algorithm 1) keep their times.
const COLORS = { ref: '#5aa9ff', tgt: '#e8c547', rec: '#4cd08a', stale: '#4cd08a88', trg: '#ff5a5a',
                 grid: '#2a2f38', text: '#8a94a3', head: '#ffffff55' };
const PAD = { l: 52, r: 14, t: 10, b: 24 };
const HIT = 8;

// Round tick values (1, 2 or 5 × 10^k apart) covering [lo, hi], about `count` of them; decimals to show them.
export function niceTicks(lo, hi, count = 5) {
  const span = Math.max(hi - lo, 1e-12), raw = span / Math.max(1, count);
  const mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map(m => m * mag).find(x => x >= raw * (1 - 1e-9));
  const ticks = [];
  for (let k = Math.ceil(lo / step - 1e-9); k * step <= hi + step * 1e-9; k++) ticks.push(Number((k * step).toPrecision(12)));
  return { ticks, step, decimals: Math.max(0, -Math.floor(Math.log10(step) + 1e-9)) };
}

// linear between the triggers, or with `ease` the eased drive's cubic segments (snnctl.motion.drive): [m_out, m_in]
// for every segment, or [m_out, m_in, m_out', m_in'] with the second pair for the falling segments
function interp(ts, vs, t, ease = null) {
  if (t <= ts[0]) return vs[0];
  for (let i = 1; i < ts.length; i++) if (t <= ts[i]) {
    const u = (t - ts[i - 1]) / (ts[i] - ts[i - 1] || 1);
    const k = ease && ease.length === 4 && vs[i] < vs[i - 1] ? 2 : 0;
    const h = ease ? (3 - 2 * u) * u * u + ease[k] * u * (1 - u) * (1 - u) - ease[k + 1] * u * u * (1 - u) : u;
    return vs[i - 1] + h * (vs[i] - vs[i - 1]);
  }
  return vs[vs.length - 1];
}

export function createPlot(canvas, { onTriggers }) {
  const ctx = canvas.getContext('2d');
  let d = null;            // the DofDetail from the API
  let trig = null;         // [{t, v}] being edited
  let playhead = 0;
  let drag = null;         // {i, moved}
  let yr = [0, 1];
  let ticksDrawn = null;   // what the axes show, for tests

  const W = () => canvas.clientWidth, Hh = () => canvas.clientHeight;
  const duration = () => d.times[d.times.length - 1];
  const X = t => PAD.l + (t / (duration() || 1)) * (W() - PAD.l - PAD.r);
  const Y = v => PAD.t + (1 - (v - yr[0]) / (yr[1] - yr[0])) * (Hh() - PAD.t - PAD.b);
  const T = x => Math.min(duration(), Math.max(0, (x - PAD.l) / (W() - PAD.l - PAD.r) * duration()));
  const V = y => yr[0] + (1 - (y - PAD.t) / (Hh() - PAD.t - PAD.b)) * (yr[1] - yr[0]);

  function staircase(t) {  // value of the next trigger at or after t
    for (const p of trig) if (p.t >= t - 1e-12) return p.v;
    return trig[trig.length - 1].v;
  }

  function draw() {
    const dpr = window.devicePixelRatio || 1;
    if (canvas.width !== Math.round(W() * dpr) || canvas.height !== Math.round(Hh() * dpr)) {
      canvas.width = Math.round(W() * dpr); canvas.height = Math.round(Hh() * dpr);
    }
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W(), Hh());
    if (!d) return;
    const all = [...d.reference, ...trig.map(p => p.v), ...(d.plot_theta || [])];
    let lo = Math.min(...all), hi = Math.max(...all);
    const m = Math.max((hi - lo) * 0.08, 1e-3); yr = [lo - m, hi + m];
    // grid and axes (degrees on the axis, radians in the data)
    ctx.font = '11px ui-monospace, monospace'; ctx.fillStyle = COLORS.text; ctx.strokeStyle = COLORS.grid; ctx.lineWidth = 1;
    const deg = 180 / Math.PI, yt = niceTicks(yr[0] * deg, yr[1] * deg, Math.max(2, Math.floor((Hh() - PAD.t - PAD.b) / 28)));
    ctx.textAlign = 'right';
    for (const v of yt.ticks) {
      ctx.beginPath(); ctx.moveTo(PAD.l, Y(v / deg)); ctx.lineTo(W() - PAD.r, Y(v / deg)); ctx.stroke();
      ctx.fillText(`${v.toFixed(yt.decimals)}°`, PAD.l - 6, Y(v / deg) + 4);
    }
    const xt = niceTicks(0, duration(), Math.max(2, Math.floor((W() - PAD.l - PAD.r) / 70)));
    const xLabels = [];
    for (const t of xt.ticks) {
      const text = `${t.toFixed(xt.decimals)} s`, w = ctx.measureText(text).width;
      // centred under the tick, but kept inside the canvas (the last label is never cut off)
      const left = Math.min(W() - 2 - w, Math.max(2, X(t) - w / 2));
      ctx.textAlign = 'left'; ctx.fillText(text, left, Hh() - 6);
      ctx.beginPath(); ctx.moveTo(X(t), Hh() - PAD.b); ctx.lineTo(X(t), Hh() - PAD.b + 4); ctx.stroke();
      xLabels.push({ t, text, left, right: left + w });
    }
    ctx.textAlign = 'left';
    ticksDrawn = { x: xLabels, y: yt.ticks, width: W() };
    const line = (ts, vs, color, width = 2, dash = []) => {
      ctx.strokeStyle = color; ctx.lineWidth = width; ctx.setLineDash(dash); ctx.beginPath();
      ts.forEach((t, i) => (i ? ctx.lineTo(X(t), Y(vs[i])) : ctx.moveTo(X(t), Y(vs[i]))));
      ctx.stroke(); ctx.setLineDash([]);
    };
    if (d.drive && d.drive !== 'staircase') {
      // the controller's drive (an interpolant through the triggers, read `lead` s ahead): the server's
      // samples; while triggers are being edited, a dashed preview through them (eased with the DOF's ease)
      const same = trig.length === d.trigger_times.length &&
        trig.every((p, i) => p.t === d.trigger_times[i] && p.v === d.trigger_values[i]);
      if (same) line(d.times, d.target, COLORS.tgt, 2);
      else {
        const ts = trig.map(p => p.t), vs = trig.map(p => p.v);
        const ease = d.drive === 'ease' ? d.ease : null;
        line(d.times, d.times.map(t => interp(ts, vs, t + (d.lead || 0), ease)), COLORS.tgt, 2, [4, 3]);
      }
    } else {
      // target staircase: constant at the next trigger's value on (s_k, s_k+1]
      ctx.strokeStyle = COLORS.tgt; ctx.lineWidth = 2; ctx.beginPath();
      ctx.moveTo(X(trig[0].t), Y(trig[0].v));
      for (let k = 1; k < trig.length; k++) {
        ctx.lineTo(X(trig[k - 1].t), Y(trig[k].v)); ctx.lineTo(X(trig[k].t), Y(trig[k].v));
      }
      ctx.stroke();
    }
    line(d.times, d.reference, COLORS.ref, 2);
    // the reconstruction always follows the keys (a key move re-simulates the controller); a lighter line
    // while the controller was fitted on other keys (stale: Retrain refits it)
    if (d.plot_t) line(d.plot_t, d.plot_theta, d.stale ? COLORS.stale : COLORS.rec, 2);
    ctx.fillStyle = COLORS.trg;
    for (const p of trig) { ctx.beginPath(); ctx.arc(X(p.t), Y(p.v), 5, 0, 2 * Math.PI); ctx.fill(); }
    ctx.strokeStyle = COLORS.head; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(X(playhead), PAD.t); ctx.lineTo(X(playhead), Hh() - PAD.b); ctx.stroke();
  }

  function hit(ev) {
    const r = canvas.getBoundingClientRect(), x = ev.clientX - r.left, y = ev.clientY - r.top;
    let best = -1, bd = HIT;
    trig.forEach((p, i) => { const dd = Math.hypot(X(p.t) - x, Y(p.v) - y); if (dd < bd) { bd = dd; best = i; } });
    return { i: best, x, y };
  }
  const commit = (move = null) => onTriggers(trig.map(p => p.t), trig.map(p => p.v), move);

  canvas.addEventListener('pointerdown', ev => {
    if (!d || ev.button !== 0) return;
    const h = hit(ev);
    if (h.i >= 0) {
      drag = { i: h.i, moved: false, from: trig[h.i].t }; canvas.setPointerCapture(ev.pointerId); return;
    }
    const t = T(h.x);
    if (t <= 0 || t >= duration()) return;
    trig.push({ t, v: interp(d.times, d.reference, t) });
    trig.sort((a, b) => a.t - b.t);
    draw(); commit();
  });
  canvas.addEventListener('pointermove', ev => {
    if (!drag) return;
    const h = hit(ev), p = trig[drag.i];
    const endpoint = drag.i === 0 || drag.i === trig.length - 1;
    if (!endpoint) {
      const lo = trig[drag.i - 1].t + 1e-3, hi = trig[drag.i + 1].t - 1e-3;
      p.t = Math.min(hi, Math.max(lo, T(h.x)));
    }
    p.v = ev.shiftKey ? V(h.y) : interp(d.times, d.reference, p.t);
    drag.moved = true; draw();
  });
  canvas.addEventListener('pointerup', () => {
    if (drag && drag.moved) commit({ from: drag.from, to: trig[drag.i].t, value: trig[drag.i].v });
    drag = null;
  });
  canvas.addEventListener('contextmenu', ev => {
    ev.preventDefault();
    if (!d) return;
    const h = hit(ev);
    if (h.i > 0 && h.i < trig.length - 1) { trig.splice(h.i, 1); draw(); commit(); }
  });
  new ResizeObserver(draw).observe(canvas);

  return {
    setData(detail) { d = detail; trig = detail.trigger_times.map((t, i) => ({ t, v: detail.trigger_values[i] })); draw(); },
    setPlayhead(t) { playhead = t; if (d && !drag) draw(); },
    triggers: () => trig && trig.map(p => ({ ...p })),
    // positions in client pixels, for tests and keyboard-free automation
    clientPoint(t, v) { const r = canvas.getBoundingClientRect(); return { x: r.left + X(t), y: r.top + Y(v) }; },
    staircase,
    ticks: () => ticksDrawn,
  };
}
