// The mograd editor's page (docs/editor.md): control curves to grab, the blendshape curves
// the server's model rebuilds from them, the face they animate, inpainting and cleaning of a
// span, undo / redo, save and a second take. Plain JavaScript, no library, nothing fetched
// from anywhere but this server.
'use strict';

const S = {
  session: null,      // /api/session
  takes: [],          // /api/take answers, by index
  take: 0,            // the take being edited
  frame: 0,
  playing: false,
  selection: null,    // {first, end} frames, end excluded
  active: null,       // the control last touched (span operations apply to it)
  ranges: {},         // control → [lo, hi] of its row, fixed while dragging
  work: null,         // controls being dragged: {name: Float32Array}
  inflight: false, pending: null,
  candidates: null,   // {first, end, seed, candidates: [[C][n]]}
  candidate: 0,
  keys: {},           // take → its keyframes (frames, sorted), for keyframes guidance
  stats: { edits: 0, previews: 0, last: null, history: [] },
};
window.mogradEditor = S;  // for the browser test and the benchmark

const $ = (id) => document.getElementById(id);

function status(text, error) {
  const el = $('status');
  el.textContent = text;
  el.classList.toggle('error', !!error);
}

function busy(text) {
  $('progress').hidden = !text;
  $('progress-text').textContent = text || '';
}

async function api(path, body) {
  const res = await fetch(path, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body || {}) });
  const data = await res.json().catch(() => ({ error: `${res.status} ${res.statusText}` }));
  if (!res.ok) throw new Error(data.error || `${res.status} ${res.statusText}`);
  return data;
}

async function guarded(label, f) {
  try {
    if (label) busy(label);
    await f();
  } catch (e) {
    status(e.message, true);
  } finally {
    if (label) busy(null);
  }
}

const cur = () => S.takes[S.take];
const frames = () => cur().frames;

// --- geometry of the curve canvases -----------------------------------------------------
const LEFT = 150;
function frameToX(canvas, f) { return LEFT + (f / Math.max(1, frames() - 1)) * (canvas.width - LEFT - 8); }
function xToFrame(canvas, x) {
  const f = Math.round(((x - LEFT) / (canvas.width - LEFT - 8)) * (frames() - 1));
  return Math.min(frames() - 1, Math.max(0, f));
}

// The other take whose curves are drawn beside the edited one's (read-only), or null.
function besideTake() {
  if (!$('overlay-other').checked) return null;
  return S.takes.find((o, i) => o && i !== S.take) || null;
}
const BESIDE = '#9c27b0';  // the other take's curves (purple: no other curve is)

function controlRange(name) {
  if (!S.ranges[name]) {
    const t = cur(), other = besideTake();
    let lo = Infinity, hi = -Infinity;
    const curves = [t.original.controls[name], t.current.controls[name]];
    if (other) curves.push(other.current.controls[name].slice(0, frames()));
    for (const v of curves) for (const x of v) { lo = Math.min(lo, x); hi = Math.max(hi, x); }
    const c = S.session.controls.find((c) => c.name === name);
    lo = Math.min(lo, c.min); hi = Math.max(hi, c.max);
    const pad = Math.max(0.1, (hi - lo) * 0.25);
    S.ranges[name] = [lo - pad, hi + pad];
  }
  return S.ranges[name];
}

function controlRows(canvas) {
  const names = S.session.controls.map((c) => c.name);
  const h = canvas.height / names.length;
  return names.map((name, i) => ({ name, top: i * h, height: h }));
}

function valueToY(row, v, range) { return row.top + row.height - 3 - ((v - range[0]) / (range[1] - range[0])) * (row.height - 6); }
function yToValue(row, y, range) { return range[0] + ((row.top + row.height - 3 - y) / (row.height - 6)) * (range[1] - range[0]); }

function line(ctx, canvas, values, toY, style, from, to) {
  ctx.strokeStyle = style.color; ctx.lineWidth = style.width || 1; ctx.setLineDash(style.dash || []);
  ctx.beginPath();
  const a = from || 0, b = to || values.length;
  for (let f = a; f < b; ++f) {
    const x = frameToX(canvas, f), y = toY(values[f - (style.offset || 0)]);
    if (f === a) ctx.moveTo(x, y); else ctx.lineTo(x, y);
  }
  ctx.stroke();
  ctx.setLineDash([]);
}

function drawSpanAndCursor(ctx, canvas) {
  if (S.selection) {
    ctx.fillStyle = 'rgba(255, 200, 60, 0.25)';
    const x0 = frameToX(canvas, S.selection.first), x1 = frameToX(canvas, S.selection.end - 1);
    ctx.fillRect(x0, 0, Math.max(2, x1 - x0), canvas.height);
  }
  // Keyframes: a diamond at the top and a dotted line down through the curves.
  for (const f of keys()) {
    const x = frameToX(canvas, f);
    ctx.strokeStyle = '#ff8f00'; ctx.setLineDash([2, 3]); ctx.beginPath(); ctx.moveTo(x, 0); ctx.lineTo(x, canvas.height); ctx.stroke(); ctx.setLineDash([]);
    ctx.fillStyle = '#ff8f00'; ctx.beginPath(); ctx.moveTo(x, 0); ctx.lineTo(x + 5, 6); ctx.lineTo(x, 12); ctx.lineTo(x - 5, 6); ctx.closePath(); ctx.fill();
  }
  ctx.strokeStyle = '#d33'; ctx.beginPath();
  const x = frameToX(canvas, S.frame); ctx.moveTo(x, 0); ctx.lineTo(x, canvas.height); ctx.stroke();
}

function drawControls() {
  const canvas = $('controls-canvas'), ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  drawSpanAndCursor(ctx, canvas);
  const t = cur(), other = besideTake();
  ctx.font = '11px system-ui';
  for (const row of controlRows(canvas)) {
    const range = controlRange(row.name);
    ctx.fillStyle = row.name === S.active ? '#b40' : '#333';
    ctx.fillText(row.name, 4, row.top + row.height / 2 + 4);
    ctx.strokeStyle = '#eee'; ctx.beginPath(); ctx.moveTo(LEFT, row.top + row.height); ctx.lineTo(canvas.width, row.top + row.height); ctx.stroke();
    const toY = (v) => valueToY(row, v, range);
    line(ctx, canvas, t.original.controls[row.name], toY, { color: '#aaa' });
    if (other) line(ctx, canvas, other.current.controls[row.name], toY, { color: BESIDE }, 0, Math.min(frames(), other.frames));
    const values = (S.work && S.work[row.name]) || t.current.controls[row.name];
    line(ctx, canvas, values, toY, { color: '#1565c0', width: 1.5 });
  }
}

function drawWeights() {
  const canvas = $('weights-canvas'), ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  drawSpanAndCursor(ctx, canvas);
  const t = cur(), other = besideTake(), names = S.session.channels, h = canvas.height / names.length;
  ctx.font = '9px system-ui';
  names.forEach((name, c) => {
    const top = c * h;
    // Each row scaled to its own curves (at least 0..0.1), so that small weights show.
    let hi = 0.1;
    for (const v of [t.original.weights[c], t.current.weights[c], ...(other ? [other.current.weights[c]] : [])]) for (const x of v) hi = Math.max(hi, x);
    hi = Math.min(1, hi);
    const toY = (v) => top + h - 1 - Math.min(1, Math.max(0, v / hi)) * (h - 2);
    ctx.fillStyle = '#444'; ctx.fillText(name, 4, top + h - 3);
    line(ctx, canvas, t.original.weights[c], toY, { color: '#bbb' });
    if (other) line(ctx, canvas, other.current.weights[c], toY, { color: BESIDE }, 0, Math.min(frames(), other.frames));
    line(ctx, canvas, t.current.weights[c], toY, { color: '#2e7d32', width: 1.2 });
    if (S.candidates && S.candidates.take === S.take) {
      const { first, end } = S.candidates;
      S.candidates.candidates.forEach((cand, k) => {
        line(ctx, canvas, cand[c], toY, { color: k === S.candidate ? '#e65100' : 'rgba(230, 81, 0, 0.35)', dash: [3, 2], offset: first }, first, end);
      });
    }
  });
}

// --- the face ---------------------------------------------------------------------------
// neutral + Σ w_c Δ_c + Σ_k w_a w_b Δ^corr_k, as train/face/rig.h.
function facePositions(weights, frame, candidate) {
  const face = S.session.face, n = face.neutral.length;
  const pos = face.neutral.map((p) => [p[0], p[1]]);
  const w = face.channels.map((name) => {
    const c = S.session.channels.indexOf(name);
    if (c < 0) return 0;
    return candidate ? candidate(c, weights[c][frame]) : weights[c][frame];
  });
  const move = (weight, d) => {
    if (!weight) return;
    for (let v = 0; v < n; ++v) { pos[v][0] += weight * d[v][0]; pos[v][1] += weight * d[v][1]; }
  };
  face.deltas.forEach((d, fc) => move(w[fc], d));
  (face.correctives || []).forEach((k) => move(w[k.a] * w[k.b], k.deltas));
  const at = {};
  face.landmarks.forEach((name, v) => { at[name] = pos[v]; });
  return at;
}

function drawFace(canvas, weights, frame, candidate) {
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const p = facePositions(weights, frame, candidate);
  const scale = canvas.width / 15, cx = canvas.width / 2, cy = canvas.height * 0.45;
  const X = (q) => cx + q[0] * scale, Y = (q) => cy - q[1] * scale;
  const has = (...names) => names.every((n) => p[n]);
  // A curve from a through m to b (m on the curve: the quadratic's control point is 2m − (a+b)/2).
  const through = (a, m, b, start) => {
    if (start) ctx.moveTo(X(a), Y(a));
    ctx.quadraticCurveTo(2 * X(m) - (X(a) + X(b)) / 2, 2 * Y(m) - (Y(a) + Y(b)) / 2, X(b), Y(b));
  };
  ctx.lineWidth = 2; ctx.strokeStyle = '#555';
  if (has('chin', 'cheek_left', 'cheek_right')) {
    const rx = (Math.abs(p.cheek_left[0]) + 1.6) * scale, top = cy - 7.0 * scale, bottom = Y(p.chin) + 0.6 * scale;
    ctx.beginPath(); ctx.ellipse(cx, (top + bottom) / 2, rx, (bottom - top) / 2, 0, 0, 2 * Math.PI); ctx.stroke();
  }
  for (const side of ['left', 'right']) {
    if (has(`brow_inner_${side}`, `brow_outer_${side}`)) {
      ctx.strokeStyle = '#5d4037'; ctx.lineWidth = 4; ctx.beginPath();
      ctx.moveTo(X(p[`brow_inner_${side}`]), Y(p[`brow_inner_${side}`])); ctx.lineTo(X(p[`brow_outer_${side}`]), Y(p[`brow_outer_${side}`])); ctx.stroke();
    }
    if (has(`upper_eyelid_${side}`, `lower_eyelid_${side}`)) {
      const u = p[`upper_eyelid_${side}`], l = p[`lower_eyelid_${side}`];
      const n = S.session.face.neutral[S.session.face.landmarks.indexOf(`upper_eyelid_${side}`)];
      const ln = S.session.face.neutral[S.session.face.landmarks.indexOf(`lower_eyelid_${side}`)];
      const midY = (n[1] + ln[1]) / 2, inner = [n[0] - Math.sign(n[0]) * 1.2, midY], outer = [n[0] + Math.sign(n[0]) * 1.2, midY];
      ctx.strokeStyle = '#333'; ctx.lineWidth = 1.5; ctx.fillStyle = '#fff';
      ctx.beginPath(); through(inner, u, outer, true); through(outer, l, inner); ctx.closePath(); ctx.fill(); ctx.stroke();
      const gap = u[1] - l[1];
      if (gap > 0.08) { ctx.fillStyle = '#3e2723'; ctx.beginPath(); ctx.arc(X([n[0], (u[1] + l[1]) / 2]), Y([0, (u[1] + l[1]) / 2]), Math.min(0.35, gap / 2) * scale, 0, 2 * Math.PI); ctx.fill(); }
    }
  }
  if (has('nose_bridge')) {
    const b = p.nose_bridge; ctx.strokeStyle = '#777'; ctx.lineWidth = 1.5; ctx.beginPath();
    ctx.moveTo(X(b), Y(b)); ctx.lineTo(X([b[0] + 0.5, b[1] - 4.4]), Y([0, b[1] - 4.4])); ctx.lineTo(X([b[0] - 0.4, b[1] - 4.6]), Y([0, b[1] - 4.6])); ctx.stroke();
  }
  const L = 'mouth_corner_left', R = 'mouth_corner_right';
  if (has(L, R, 'upper_lip_outer_mid', 'lower_lip_outer_mid')) {
    ctx.fillStyle = '#d98c8c'; ctx.strokeStyle = '#8d3b3b'; ctx.lineWidth = 1.5; ctx.beginPath();
    through(p[R], p.upper_lip_outer_mid, p[L], true); through(p[L], p.lower_lip_outer_mid, p[R]); ctx.closePath(); ctx.fill(); ctx.stroke();
  }
  if (has(L, R, 'upper_lip_inner_mid', 'lower_lip_inner_mid', 'upper_lip_inner_left', 'upper_lip_inner_right', 'lower_lip_inner_left', 'lower_lip_inner_right')) {
    ctx.fillStyle = '#3b1010'; ctx.beginPath();
    ctx.moveTo(X(p[R]), Y(p[R]));
    for (const n of ['upper_lip_inner_right', 'upper_lip_inner_mid', 'upper_lip_inner_left', L, 'lower_lip_inner_left', 'lower_lip_inner_mid', 'lower_lip_inner_right']) ctx.lineTo(X(p[n]), Y(p[n]));
    ctx.closePath(); ctx.fill();
  }
}

function candidateAt(frame) {
  const c = S.candidates;
  if (!c || c.take !== S.take || frame < c.first || frame >= c.end) return null;
  return (channel) => c.candidates[S.candidate][channel][frame - c.first];
}

function drawFaces() {
  const t = cur();
  drawFace($('face-original'), t.original.weights, S.frame);
  drawFace($('face-edited'), t.current.weights, S.frame, candidateAt(S.frame));
  const other = S.takes.find((o, i) => o && i !== S.take);
  if (other) drawFace($('second-canvas'), other.current.weights, Math.min(S.frame, other.frames - 1));
  $('frame-text').textContent = `frame ${S.frame} / ${frames() - 1}`;
  $('scrub').value = S.frame;
}

function redraw() {
  drawControls();
  drawWeights();
  drawFaces();
  $('undo').disabled = !cur().undo;
  $('redo').disabled = !cur().redo;
  $('span-text').textContent = S.selection ? `${S.selection.first}:${S.selection.end}` : 'none';
  $('keys-text').textContent = keys().length ? `keys ${keys().join(', ')}` : 'no keys';
}

// --- editing ----------------------------------------------------------------------------
function takeCurrent(answer) {
  const t = cur();
  if (answer.current) t.current = answer.current;
  if (answer.undo !== undefined) { t.undo = answer.undo; t.redo = answer.redo; }
}

// Sends the curves being dragged (a preview), at most one request in flight; the last
// state wins. `final` commits them as one undo step.
function sendEdit(curves, final) {
  S.pending = { curves, final };
  if (!S.inflight) pump();
}

async function pump() {
  while (S.pending) {
    const { curves, final } = S.pending;
    S.pending = null;
    S.inflight = true;
    const started = performance.now();
    try {
      const body = { take: S.take, first: 0, curves: {}, preview: !final };
      for (const [name, values] of Object.entries(curves)) body.curves[name] = Array.from(values);
      const answer = await api('/api/edit', body);
      const answered = performance.now();
      takeCurrent(answer);
      if (final && !S.pending) S.work = null;
      redraw();
      const drawn = performance.now();
      const sample = { round_trip_ms: answered - started, redraw_ms: drawn - answered, total_ms: drawn - started,
                       server_ms: answer.server_ms, model_ms: answer.model_ms, final };
      S.stats.last = sample; S.stats.history.push(sample);
      if (final) S.stats.edits += 1; else S.stats.previews += 1;
      status(`edit → redraw ${sample.total_ms.toFixed(1)} ms (model ${answer.model_ms.toFixed(1)} ms)`);
    } catch (e) {
      // The page may show a preview the server never kept: take the server's state again.
      S.work = null;
      status(e.message, true);
      try { Object.assign(cur(), await api('/api/take', { take: S.take })); } catch (_) { /* the message above stands */ }
      redraw();
    } finally {
      S.inflight = false;
    }
  }
}

function commitCurve(name, values) {
  S.active = name;
  S.work = { [name]: values };
  sendEdit(S.work, true);
}

function currentCurve(name) { return Float32Array.from(cur().current.controls[name]); }

function tool() { return document.querySelector('input[name=tool]:checked').value; }

function weightAt(i, f, falloff) {
  const sel = S.selection;
  if (sel && f >= sel.first && f < sel.end) {
    // Inside the span fully, easing out over `falloff` frames on both sides.
    if (i >= sel.first && i < sel.end) return 1;
    const d = i < sel.first ? sel.first - i : i - sel.end + 1;
    return d >= falloff ? 0 : 0.5 * (1 + Math.cos((Math.PI * d) / falloff));
  }
  const s = falloff / 2;
  return Math.exp(-((i - f) * (i - f)) / (2 * s * s));
}

function setupControlCanvas() {
  const canvas = $('controls-canvas');
  let drag = null;
  const locate = (e) => {
    const r = canvas.getBoundingClientRect();
    const x = ((e.clientX - r.left) * canvas.width) / r.width, y = ((e.clientY - r.top) * canvas.height) / r.height;
    const row = controlRows(canvas).find((row) => y >= row.top && y < row.top + row.height);
    return { x, y, row, frame: xToFrame(canvas, x) };
  };
  canvas.addEventListener('mousedown', (e) => {
    const at = locate(e);
    if (!at.row || at.x < LEFT) return;
    const range = controlRange(at.row.name);
    drag = { ...at, range, base: currentCurve(at.row.name), mode: tool(), last: at.frame };
    S.active = at.row.name;
    if (drag.mode === 'select') S.selection = { first: at.frame, end: at.frame + 1 };
    else S.work = { [at.row.name]: Float32Array.from(drag.base) };
    if (drag.mode === 'draw') drawStroke(drag, at);
    redraw();
    e.preventDefault();
  });
  // A stroke sets the curve to the mouse's height, joining the frames it skipped linearly.
  const drawStroke = (d, at) => {
    const values = S.work[d.row.name], v = yToValue(d.row, at.y, d.range);
    const from = d.last, v0 = from === at.frame ? v : values[from];
    const step = at.frame >= from ? 1 : -1;
    for (let f = from; f !== at.frame + step; f += step) values[f] = from === at.frame ? v : v0 + ((v - v0) * (f - from)) / (at.frame - from);
    d.last = at.frame;
  };
  window.addEventListener('mousemove', (e) => {
    if (!drag) return;
    const at = locate(e);
    if (drag.mode === 'select') {
      S.selection = { first: Math.min(drag.frame, at.frame), end: Math.max(drag.frame, at.frame) + 1 };
      redraw();
      return;
    }
    if (drag.mode === 'draw') drawStroke(drag, at);
    else {
      const delta = yToValue(drag.row, at.y, drag.range) - yToValue(drag.row, drag.y, drag.range);
      const falloff = Math.max(1, Number($('falloff').value) || 12), values = S.work[drag.row.name];
      for (let i = 0; i < values.length; ++i) values[i] = drag.base[i] + delta * weightAt(i, drag.frame, falloff);
    }
    drawControls();
    sendEdit(S.work, false);
  });
  window.addEventListener('mouseup', () => {
    if (!drag) return;
    const d = drag;
    drag = null;
    if (d.mode === 'select') {
      if (S.selection.end - S.selection.first < 2) S.selection = null;
      setKeys(keys().filter(inSpan));  // keyframes guide the span they are in
      redraw();
      return;
    }
    sendEdit(S.work, true);
  });
}

// The blendshape curves are not edited by the mouse: a click there puts the playhead on a
// frame, a double click also sets or removes a keyframe at it.
function setupWeightsCanvas() {
  const canvas = $('weights-canvas');
  const frameAt = (e) => { const r = canvas.getBoundingClientRect(); return xToFrame(canvas, ((e.clientX - r.left) * canvas.width) / r.width); };
  canvas.addEventListener('click', (e) => setFrame(frameAt(e)));
  canvas.addEventListener('dblclick', (e) => { setFrame(frameAt(e)); toggleKey(); });
}

function spanOp(op) {
  if (!S.selection) { status('select a span first (Select tool, drag across the curves)', true); return; }
  if (!S.active) { status('click a control curve first: span operations apply to it', true); return; }
  const name = S.active, values = currentCurve(name), { first, end } = S.selection;
  const original = cur().original.controls[name];
  if (op === 'scale') { const k = Number($('scale-value').value); for (let f = first; f < end; ++f) values[f] *= k; }
  if (op === 'offset') { const k = Number($('offset-value').value); for (let f = first; f < end; ++f) values[f] += k; }
  if (op === 'reset') for (let f = first; f < end; ++f) values[f] = original[f];
  if (op === 'smooth') {
    for (let pass = 0; pass < 3; ++pass) {
      const src = Float32Array.from(values);
      for (let f = first; f < end; ++f) {
        let s = 0, n = 0;
        for (let k = -2; k <= 2; ++k) if (f + k >= 0 && f + k < src.length) { s += src[f + k]; n += 1; }
        values[f] = s / n;
      }
    }
  }
  commitCurve(name, values);
}

async function history(path) {
  await guarded(null, async () => {
    const answer = await api(path, { take: S.take });
    S.work = null;
    takeCurrent(answer);
    redraw();
    status(`${path.slice(5)}: ${answer.changed === false ? 'nothing to ' + path.slice(5) : 'done'}`);
  });
}

// --- inpainting and cleaning ------------------------------------------------------------
// Keyframes are frames of the selected span whose current pose a keyframes-guided fill keeps
// (the GAN generates the frames between them). K sets or removes one at the playhead.
function keys() { return (S.keys[S.take] || []).filter(inSpan); }  // none without a span
function setKeys(list) { S.keys[S.take] = [...new Set(list)].sort((a, b) => a - b); }
function inSpan(f) { return !!S.selection && f >= S.selection.first && f < S.selection.end; }

function toggleKey() {
  if (!inSpan(S.frame)) {
    status(S.selection ? `frame ${S.frame} is outside the span ${S.selection.first}:${S.selection.end}: keyframes go inside it`
                       : 'select a span first (S, then drag across the curves), then set keyframes in it', true);
    return;
  }
  const had = keys().includes(S.frame);
  setKeys(had ? keys().filter((f) => f !== S.frame) : [...keys(), S.frame]);
  redraw();
  status(`${had ? 'removed the keyframe at' : 'keyframe at'} frame ${S.frame} (${keys().length} in the span)`);
}

function clearKeys() { setKeys([]); redraw(); status('keyframes cleared'); }

async function fill() {
  if (!S.selection) { status('select the span to fill first', true); return; }
  const guide = $('guide').value;
  if (guide === 'keyframes' && !keys().length) {
    status('keyframes guidance: put the playhead on a frame of the span and press K (Key) for each keyframe', true);
    return;
  }
  await guarded(`filling ${S.selection.first}:${S.selection.end}…`, async () => {
    const body = { take: S.take, ...S.selection, guide, seed: Number($('fill-seed').value),
                   count: Number($('fill-count').value), keyframes: guide === 'keyframes' ? keys() : [] };
    const answer = await api('/api/fill', body);
    S.candidates = { ...answer, take: S.take, guide: body.guide, keyframes: body.keyframes };
    S.candidate = 0;
    const box = $('candidates');
    box.textContent = '';
    answer.candidates.forEach((_, k) => {
      const label = document.createElement('label');
      label.innerHTML = `<input type="radio" name="candidate" value="${k}" ${k === 0 ? 'checked' : ''}> ${k + 1}`;
      label.querySelector('input').addEventListener('change', () => { S.candidate = k; redraw(); });
      box.appendChild(label);
    });
    $('fill-apply').disabled = false;
    redraw();
    const by = guide === 'keyframes' ? ` through keyframes ${body.keyframes.join(', ')}` : guide === 'none' ? '' : ` guided by ${guide}`;
    status(`${answer.candidates.length} fill(s) drawn${by}; pick one and Keep`);
  });
}

async function keepFill() {
  const c = S.candidates;
  if (!c) return;
  await guarded('keeping the fill…', async () => {
    const answer = await api('/api/fill/apply', { take: c.take, first: c.first, end: c.end, guide: c.guide,
                                                  seed: c.seed + S.candidate, keyframes: c.keyframes });
    S.candidates = null; $('candidates').textContent = ''; $('fill-apply').disabled = true;
    S.ranges = {};
    takeCurrent(answer);
    redraw();
    status('fill kept (undo takes it back)');
  });
}

async function clean(whole) {
  if (!whole && !S.selection) { status('select the span to clean first', true); return; }
  const span = whole ? { first: 0, end: frames() } : S.selection;
  await guarded('cleaning…', async () => {
    takeCurrent(await api('/api/clean', { take: S.take, ...span }));
    S.ranges = {};
    redraw();
    status(`cleaned ${span.first}:${span.end}`);
  });
}

// --- files, takes -------------------------------------------------------------------------
async function save() {
  await guarded('saving…', async () => {
    const answer = await api('/api/save', { take: S.take, path: $('save-path').value, format: $('save-format').value });
    status(`saved ${answer.saved}`);
  });
}

// The take's file read again (changed on disk, say): it becomes the original, and the
// current state as one undo step, so that Ctrl+Z brings back the edits it replaced.
async function reload() {
  await guarded('reloading…', async () => {
    const answer = await api('/api/reload', { take: S.take });
    Object.assign(cur(), answer);
    S.work = null; S.candidates = null; $('candidates').textContent = ''; $('fill-apply').disabled = true;
    S.ranges = {};
    redraw();
    status(`reloaded ${answer.name} from disk (Ctrl+Z undoes the reload)`);
  });
}

async function openSecond() {
  await guarded('opening…', async () => {
    const answer = await api('/api/open', { path: $('open-path').value });
    S.takes[answer.take] = answer;
    $('second-take').hidden = false;
    $('overlay-label').hidden = false;
    describeBeside();
    addTakeChoice(answer.take, answer.name);
    S.ranges = {};
    redraw();
    status(`opened ${answer.name} (${answer.frames} frames) as take ${answer.take + 1}`);
    noteMissing(answer);
  });
}

// A CSV lacking some of the model's channels is read with them at 0: say which.
function noteMissing(take) {
  const m = take.missing_channels || [];
  if (m.length) status(`note: ${take.name} has no column for ${m.length} channel(s) (${m.slice(0, 4).join(', ')}${m.length > 4 ? ', …' : ''}); they read as 0`, true);
}

function addTakeChoice(index, name) {
  let select = $('take-select');
  if (!select) {
    select = document.createElement('select');
    select.id = 'take-select';
    select.addEventListener('change', () => {
      S.take = Number(select.value); S.selection = null; S.ranges = {}; S.candidates = null; S.frame = Math.min(S.frame, frames() - 1);
      $('scrub').max = frames() - 1;
      describeBeside();
      describeTake();
      redraw();
    });
    $('take-name').before(select);
    select.appendChild(new Option(S.takes[0].name, 0));
  }
  select.appendChild(new Option(name, index));
}

// The take shown beside the edited one (its face, and its curves in purple): the first other.
function describeBeside() {
  const other = S.takes.find((o, i) => o && i !== S.take);
  $('second-name').textContent = $('overlay-name').textContent = other ? other.name : '';
}

function describeTake() { $('take-name').textContent = `${cur().name} · ${frames()} frames · ${S.session.method}`; }

// --- playback ------------------------------------------------------------------------------
let lastTick = 0;
function tick(now) {
  if (!S.playing) return;
  const fps = cur().fps || 30;
  if (now - lastTick >= 1000 / fps) {
    lastTick = now;
    S.frame = (S.frame + 1) % frames();
    drawFaces();
    drawControls();
  }
  requestAnimationFrame(tick);
}
function togglePlay() {
  S.playing = !S.playing;
  $('play').textContent = S.playing ? 'Pause' : 'Play';
  if (S.playing) requestAnimationFrame(tick);
}
function setFrame(f) { S.frame = Math.min(frames() - 1, Math.max(0, f)); drawFaces(); drawControls(); drawWeights(); }

function setupKeys() {
  document.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'INPUT' && e.target.type !== 'radio' && e.target.type !== 'range') return;
    const k = e.key.toLowerCase(), mod = e.ctrlKey || e.metaKey;
    if (mod && k === 'z' && !e.shiftKey) history('/api/undo');
    else if (mod && (k === 'y' || (k === 'z' && e.shiftKey))) history('/api/redo');
    else if (k === ' ') togglePlay();
    else if (k === 'arrowleft') setFrame(S.frame - 1);
    else if (k === 'arrowright') setFrame(S.frame + 1);
    else if (!mod && k === 'k') toggleKey();
    else if (!mod && (k === 'd' || k === 'p' || k === 's')) document.querySelector(`input[name=tool][value=${{ d: 'drag', p: 'draw', s: 'select' }[k]}]`).checked = true;
    else return;
    e.preventDefault();
  });
}

async function start() {
  await guarded('loading…', async () => {
    S.session = await api('/api/session');
    S.takes = [await api('/api/take', { take: 0 })];
    for (let t = 1; t < S.session.takes; ++t) S.takes[t] = await api('/api/take', { take: t });
    // The page reopened on a server with takes opened beside: show them as Open beside does.
    for (let t = 1; t < S.takes.length; ++t) addTakeChoice(t, S.takes[t].name);
    $('second-take').hidden = $('overlay-label').hidden = S.takes.length < 2;
    describeBeside();
    describeTake();
    $('scrub').max = frames() - 1;
    const guide = $('guide');
    for (const g of S.session.guides) guide.appendChild(new Option(g, g));
    $('fill').disabled = !S.session.guides.length;
    $('clean-span').disabled = $('clean-take').disabled = !S.session.cleaner;
    if (!S.session.guides.length) guide.appendChild(new Option('no GAN loaded (--gan)', ''));
    setupControlCanvas();
    setupWeightsCanvas();
    setupKeys();
    $('undo').onclick = () => history('/api/undo');
    $('redo').onclick = () => history('/api/redo');
    $('reset').onclick = () => history('/api/reset');
    $('span-scale').onclick = () => spanOp('scale');
    $('span-offset').onclick = () => spanOp('offset');
    $('span-smooth').onclick = () => spanOp('smooth');
    $('span-reset').onclick = () => spanOp('reset');
    $('fill').onclick = fill;
    $('fill-apply').onclick = keepFill;
    $('clean-span').onclick = () => clean(false);
    $('clean-take').onclick = () => clean(true);
    $('save').onclick = save;
    $('reload').onclick = reload;
    $('key').onclick = toggleKey;
    $('clear-keys').onclick = clearKeys;
    $('overlay-other').onchange = () => { S.ranges = {}; redraw(); };
    $('open').onclick = openSecond;
    $('play').onclick = togglePlay;
    $('scrub').oninput = () => setFrame(Number($('scrub').value));
    redraw();
    status('ready');
    noteMissing(cur());
  });
}

start();
