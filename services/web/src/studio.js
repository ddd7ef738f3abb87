// effort studio: a prompt, a length, a seed and one effort control per body region in; a motion
// in 3D out, with the requested and measured effort of each region side by side. Two motions
// (A and B) play in step so that two effort levels can be compared, or a motion (generated, or
// opened from a .npy or .bvh) and its edit, or its effort transferred onto another prompt.
import * as api from './api.js';
import { parseNpy } from './npy.js';
import { Viewer, REGION_COLOURS } from './viewer.js';

const $ = (id) => document.getElementById(id);
const state = { info: null, slots: {} };  // slot -> { motion, requested, measured, label }

function setStatus(text, error = false) {
  const s = $('status');
  s.textContent = text;
  s.classList.toggle('error', error);
}

// A server started with a token refuses every call without it (401): the page asks for the token
// and says why, rather than showing a bare error. Returns whether that was the failure.
function needsToken(e) {
  const refused = /HTTP 401/.test(e.message);
  $('token').toggleAttribute('aria-invalid', refused);
  if (!refused) return false;
  const given = $('token').value.trim() !== '';
  setStatus((given ? 'the server refused this bearer token: check it and enter it again in the Bearer token field'
                   : 'this server requires a bearer token: enter it in the Bearer token field') + ` (${e.message})`, true);
  $('token').closest('details').open = true;  // the field lives in the folded Server section
  $('token').focus();
  return true;
}

const viewer = new Viewer($('viewport'), (frame, total) => {
  $('frame').textContent = String(frame);
  $('frames-total').textContent = String(total);
  const scrub = $('scrub');
  scrub.max = String(Math.max(0, total - 1));
  if (document.activeElement !== scrub) scrub.value = String(frame);
});

function regionRow(name, index) {
  const tr = document.createElement('tr');
  tr.innerHTML = `
    <td><span class="swatch" style="background:${REGION_COLOURS[index % REGION_COLOURS.length]}"></span>${name}</td>
    <td><input type="range" min="0" max="2" step="0.05" value="1" data-testid="effort-${name}" id="effort-${name}" aria-label="${name} effort scale"></td>
    <td><output id="value-${name}">1.00</output></td>
    <td><label title="hold this region still"><input type="checkbox" data-testid="still-${name}" id="still-${name}"> still</label></td>
    <td><input type="number" step="0.001" min="0" placeholder="peak" data-testid="peak-${name}" id="peak-${name}" aria-label="${name} absolute peak"></td>
    <td><input type="number" step="0.1" min="0" placeholder="coll." data-testid="collective-${name}" id="collective-${name}" aria-label="${name} absolute collective"></td>`;
  const slider = tr.querySelector('input[type=range]');
  // A slider the user has moved names its region, at 1 too (steered to its typical effort under
  // the effort term, as `effort sample --region NAME=1` is); one never moved is not named (held at
  // the reference motion under the term). Reset un-names every slider.
  slider.addEventListener('input', () => {
    $('value-' + name).textContent = Number(slider.value).toFixed(2);
    slider.dataset.named = '1';
    $('value-' + name).title = 'named: this region is asked for this scale';
    liveRegenerate();
  });
  const still = tr.querySelector('input[type=checkbox]');
  still.addEventListener('change', () => { slider.disabled = still.checked; liveRegenerate(); });
  return tr;
}

/// Beside each region's absolute fields, the range its training data holds (ModelInfo.max_effort).
function showRanges() {
  const margin = state.info.extrapolation_margin || 1.5;
  for (const m of state.info.max_effort || []) {
    const peak = $('peak-' + m.region), coll = $('collective-' + m.region);
    if (!peak || !coll) continue;
    peak.title = `training data: peak up to ${Number(m.peak).toFixed(4)} m/frame; requests up to ${(margin * m.peak).toFixed(4)} (x${margin})`;
    coll.title = `training data: collective up to ${Number(m.collective).toFixed(2)} m over 120 frames; requests up to x${margin} that`;
    peak.placeholder = `peak <=${(margin * m.peak).toFixed(3)}`;
    peak.dataset.max = String(margin * m.peak);
  }
}

function setAllScales(v) {
  for (const r of state.info.regions) {
    $('effort-' + r).value = String(v);
    $('value-' + r).textContent = Number(v).toFixed(2);
    $('still-' + r).checked = false;
    $('effort-' + r).disabled = false;
    delete $('effort-' + r).dataset.named;
    $('value-' + r).title = '';
    $('peak-' + r).value = '';
    $('collective-' + r).value = '';
  }
}

/// The GenerateRequest the controls describe.
function request() {
  if (!state.info) throw new Error('the model has not answered yet (see the line above); wait, or reload the page');
  // The seed goes as a string: proto3 JSON reads a uint64 from one exactly, past 2^53 too, and
  // the server names it if it is not a number.
  const q = { prompt: $('prompt').value, frames: Number($('frames').value), seed: $('seed').value.trim() || '0' };
  if ($('steps').value !== '') q.steps = Number($('steps').value);
  if ($('scale').value !== '' && Number($('scale').value) !== 1) q.scale = Number($('scale').value);
  q.regions = {};
  for (const r of state.info.regions) {
    const peak = $('peak-' + r).value, coll = $('collective-' + r).value;
    if ($('still-' + r).checked) q.regions[r] = { scale: 0 };
    else if (peak !== '' || coll !== '') {
      // A field left empty is not sent: it keeps the overall scale, and an explicit 0 holds that metric still.
      const absolute = {};
      if (peak !== '') absolute.peak = Number(peak);
      if (coll !== '') absolute.collective = Number(coll);
      q.regions[r] = { absolute };
    } else if ($('effort-' + r).dataset.named || Number($('effort-' + r).value) !== 1) q.regions[r] = { scale: Number($('effort-' + r).value) };
  }
  return q;
}

// The server names the prompt's words the run's text encoder does not know (read as one unknown
// token each, so the motion cannot follow them); the page says so under the prompt.
function showUnknownWords(words) {
  const box = $('unknown-words');
  box.hidden = !words || words.length === 0;
  if (box.hidden) return;
  box.innerHTML = '';
  box.append('The model does not know ');
  words.forEach((w, i) => {
    if (i) box.append(', ');
    const m = document.createElement('mark');
    m.textContent = w;
    box.append(m);
  });
  box.append(': it reads each as one unknown token. See the words it knows below.');
  $('vocabulary-box').open = true;
}

/// The run's known words (ModelInfo.vocabulary), each a button that adds it to the prompt.
function showVocabulary(words) {
  $('vocabulary-box').hidden = !words || words.length === 0;
  const list = $('vocabulary');
  list.innerHTML = '';
  $('vocabulary-count').textContent = words && words.length ? `(${words.length})` : '';
  for (const w of words || []) {
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = w;
    b.addEventListener('click', () => {
      const p = $('prompt');
      p.value = p.value.replace(/\s*$/, '') + ' ' + w;
      p.focus();
    });
    list.appendChild(b);
  }
}

function describe(q) {
  const parts = Object.entries(q.regions).map(([r, t]) => ('scale' in t ? `${r} x${t.scale}` : `${r} abs`));
  return `"${q.prompt}"${q.frames !== undefined ? `, ${q.frames} frames` : ""}, seed ${q.seed}${q.scale ? `, x${q.scale}` : ''}${parts.length ? ', ' + parts.join(', ') : ''}`;
}

function peakRatios(measured) {
  const base = Object.fromEntries(state.info.baseline.map((b) => [b.region, b.peak]));
  return state.info.regions.map((r) => {
    const m = measured.find((e) => e.region === r);
    return m && base[r] > 0 ? m.peak / base[r] : 1;
  });
}

function show(slot, entry) {
  state.slots[slot] = entry;
  viewer.show(slot, entry.motion, peakRatios(entry.measured));
  $('caption-' + slot).textContent = `${slot}: ${entry.label}`;
  fillTable();
  updateDownloads();
}

function fillTable() {
  const body = $('measured').querySelector('tbody');
  body.innerHTML = '';
  // A requested value says how it was asked for (the JSON names the enum, e.g. ASKED_HELD):
  // scale, absolute, still, held at the reference motion, or the overall scale. The label is
  // shown by CSS from data-asked, so the cell's text stays the number.
  const cell = (list, region, key, digits) => {
    const e = list && list.find((x) => x.region === region);
    if (!e) return '<td>-</td>';
    const as = e[key + '_asked'];
    const how = as && as !== 'ASKED_UNSPECIFIED' ? String(as).replace('ASKED_', '').toLowerCase() : '';
    return `<td${how ? ` data-asked="${how}" title="asked: ${how}"` : ''}>${Number(e[key] || 0).toFixed(digits)}</td>`;
  };
  for (const r of state.info.regions) {
    const tr = document.createElement('tr');
    tr.dataset.region = r;
    let html = `<td>${r}</td>`;
    for (const slot of ['A', 'B']) {
      const s = state.slots[slot];
      html += cell(s && s.requested, r, 'peak', 4) + cell(s && s.requested, r, 'collective', 2);
      html += cell(s && s.measured, r, 'peak', 4) + cell(s && s.measured, r, 'collective', 2);
    }
    tr.innerHTML = html;
    body.appendChild(tr);
  }
}

function updateDownloads() {
  const has = !!state.slots[$('slot').value];
  for (const f of ['npy', 'bvh', 'gif']) $('download-' + f).disabled = !has;
  for (const b of ['edit', 'transfer']) $(b).disabled = !state.slots.A;
}

const READ_AS = ' (as the model reads it)';

/// Motion A edited by the controls into B; A becomes the input as the model reads it (on its
/// skeleton, at the origin, on the edit's frames), so that the two play in step and in one frame.
async function editA() {
  const a = state.slots.A;
  if (!a) throw new Error('motion A is empty: generate or open a motion first');
  const q = request();
  delete q.frames;  // an edit has A's own length
  const strength = Number($('strength').value);
  const keep = $('keep-unnamed').checked;
  const asked = `${describe(q)}, strength ${strength}${keep ? ', the rest kept' : ''}`;
  setStatus(`editing A: ${asked} ...`);
  progress(0, 1);
  const t0 = performance.now();
  // Each edit starts from the motion as it was opened or generated: A shown as the model reads it
  // is on the edit's frames, and editing that again would shorten it by a frame each time.
  const source = a.source || a.motion;
  const r = await api.editStream({ motion: source, request: q, strength, keep_unnamed: keep }, stepStatus('editing A'));
  show('A', { motion: r.input, requested: null, measured: r.input_effort, source,
              label: a.label.endsWith(READ_AS) ? a.label : a.label + READ_AS });
  showUnknownWords(r.result.unknown_words);
  const what = `edit of A: ${asked}`;
  show('B', { motion: r.result.motion, requested: r.result.requested, measured: r.result.measured, label: what });
  setStatus(`B: ${what}, ${r.result.motion.frames} frames in ${((performance.now() - t0) / 1000).toFixed(1)} s; the regions not named ` +
            `are ${(100 * r.untouched_distance_m).toFixed(1)} cm from A on average (the VAE alone: ${(100 * r.reconstruction_distance_m).toFixed(1)} cm); ` +
            `feet slide ${(1000 * (r.foot_skate || 0)).toFixed(2)} mm/frame (the VAE alone: ${(1000 * (r.reconstruction_foot_skate || 0)).toFixed(2)})`);
}

/// The prompt's content with A's effort, region by region, into B.
async function transferA() {
  const a = state.slots.A;
  if (!a) throw new Error('motion A is empty: generate or open a motion first');
  const q = request();
  delete q.regions;  // every region is named by the transfer
  delete q.scale;
  const relative = $('transfer-relative').checked;
  const body = { source: a.motion, request: q, relative };
  if (relative) body.source_prompt = $('source-prompt').value.trim();
  const what = `${relative ? 'relative ' : ''}transfer of A's effort onto "${q.prompt}"`;
  setStatus(what + ' ...');
  const t0 = performance.now();
  const r = await api.transfer(body);
  showUnknownWords(r.result.unknown_words);
  show('B', { motion: r.result.motion, requested: r.result.requested, measured: r.result.measured, label: what });
  setStatus(`B: ${what}, ${r.result.motion.frames} frames in ${((performance.now() - t0) / 1000).toFixed(1)} s`);
}

// The DDIM steps of the call under way, from its server-sent events; `data-steps` counts the
// step events the last call gave.
function progress(step, steps) {
  const p = $('progress');
  p.max = Math.max(1, steps);
  p.value = step;
  p.dataset.steps = String(step === 0 ? 0 : Number(p.dataset.steps || 0) + 1);
}

function stepStatus(text) {
  return (step, steps) => {
    progress(step, steps);
    setStatus(`${text}: step ${step} / ${steps}`);
  };
}

async function generateInto(slot, q) {
  setStatus(`generating ${slot}: ${describe(q)} ...`);
  progress(0, 1);
  const t0 = performance.now();
  const r = await api.generateStream(q, stepStatus(`generating ${slot}`));
  showUnknownWords(r.unknown_words);
  show(slot, { motion: r.motion, requested: r.requested, measured: r.measured, label: describe(q) });
  setStatus(`${slot}: ${r.motion.frames} frames in ${((performance.now() - t0) / 1000).toFixed(1)} s (compute ${Number(r.seconds).toFixed(1)} s, batch ${r.batch_size})`);
}

// A few-step student (ModelInfo.sampler "consistency") answers while the user drags: each move of
// a control regenerates the shown slot with the same seed at the fewest steps that keep its
// quality (debounced; while one is under way only the latest move waits for it). Refine samples
// the same request at the run's most steps.
const live = { timer: null, running: false, waiting: false, ms: 60 };

function isStudent() { return state.info && state.info.sampler === 'consistency'; }
function liveSteps() { return state.info.default_steps; }

function liveRegenerate() {
  if (!isStudent() || !$('live').checked) return;
  clearTimeout(live.timer);
  live.timer = setTimeout(runLive, live.ms);
}

async function runLive() {
  if (live.running) { live.waiting = true; return; }
  live.running = true;
  const slot = $('slot').value;
  try {
    const q = request();
    q.steps = liveSteps();
    const t0 = performance.now();
    const r = await api.generate(q);
    showUnknownWords(r.unknown_words);
    show(slot, { motion: r.motion, requested: r.requested, measured: r.measured, label: describe(q) });
    const ms = performance.now() - t0;
    $('status').dataset.live = String(Number($('status').dataset.live || 0) + 1);
    setStatus(`${slot} (live, ${q.steps} steps): ${r.motion.frames} frames in ${ms.toFixed(0)} ms`);
  } catch (e) {
    if (!needsToken(e)) setStatus(e.message, true);
  } finally {
    live.running = false;
    if (live.waiting) { live.waiting = false; runLive(); }
  }
}

async function guarded(button, body) {
  const buttons = [$('generate'), $('compare'), $('refine'), $('edit'), $('transfer')];
  buttons.forEach((b) => (b.disabled = true));
  try {
    await body();
  } catch (e) {
    if (!needsToken(e)) setStatus(e.message, true);
  } finally {
    buttons.forEach((b) => (b.disabled = false));
    updateDownloads();  // edit and transfer need a motion A
  }
}

async function download(format) {
  const slot = $('slot').value, s = state.slots[slot];
  if (!s) return;
  try {
    const blob = await api.exportFile(s.motion, format);
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = `motion_${slot}.${format}`;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
  } catch (e) {
    if (!needsToken(e)) setStatus(e.message, true);
  }
}

async function openMotion(file) {
  const slot = $('slot').value;
  try {
    const bvh = /\.bvh$/i.test(file.name);
    let motion = bvh ? null : parseNpy(await file.arrayBuffer(), file.name);
    if (bvh || motion.features) motion = await api.importMotion(file, bvh ? 'bvh' : 'npy');
    const measured = (await api.effort(motion)).regions;
    show(slot, { motion, requested: null, measured, label: file.name });
    setStatus(`${slot}: ${file.name}, ${motion.frames} frames`);
  } catch (e) {
    if (!needsToken(e)) setStatus(e.message, true);
  }
}

function wire() {
  $('generate').addEventListener('click', () => guarded($('generate'), async () => generateInto($('slot').value, request())));
  $('compare').addEventListener('click', () =>
    guarded($('compare'), async () => {
      setAllScales(0.7);
      await generateInto('A', request());
      setAllScales(1.3);
      await generateInto('B', request());
    }));
  $('reset').addEventListener('click', () => { setAllScales(1); liveRegenerate(); });
  $('refine').addEventListener('click', () =>
    guarded($('refine'), async () => {
      const q = request();
      q.steps = state.info.max_steps;
      await generateInto($('slot').value, q);
    }));
  $('slot').addEventListener('change', updateDownloads);
  for (const f of ['npy', 'bvh', 'gif']) $('download-' + f).addEventListener('click', () => download(f));
  $('edit').addEventListener('click', () => guarded($('edit'), editA));
  $('transfer').addEventListener('click', () => guarded($('transfer'), transferA));
  $('load-motion').addEventListener('change', async (e) => {
    const file = e.target.files[0];
    if (file) await openMotion(file);
    e.target.value = '';  // the same file can be opened again
  });
  $('token').addEventListener('change', (e) => { api.setToken(e.target.value); start(); });
  $('play').addEventListener('click', () => {
    viewer.playing = !viewer.playing;
    $('play').textContent = viewer.playing ? 'Pause' : 'Play';
  });
  $('scrub').addEventListener('input', (e) => viewer.setFrame(Number(e.target.value)));
  $('speed').addEventListener('change', (e) => { viewer.speed = Number(e.target.value); });
  $('follow').addEventListener('change', (e) => { viewer.follow = e.target.checked; });
}

let retry = null;
async function start() {
  clearTimeout(retry);
  try {
    const info = await api.info();
    state.info = info;
    const sampler = info.sampler === 'consistency' ? `a few-step student: ${info.default_steps} of at most ${info.max_steps} steps`
                                                   : `DDIM ${info.default_steps} steps`;
    $('model').textContent = `${info.name} (${info.conditioning}), frames ${info.min_frames}..${info.max_frames} in steps of ${info.frame_multiple}, ${sampler}`;
    $('live-box').hidden = $('refine').hidden = info.sampler !== 'consistency';
    const body = $('regions').querySelector('tbody');
    body.innerHTML = '';
    info.regions.forEach((r, i) => body.appendChild(regionRow(r, i)));
    showRanges();
    showVocabulary(info.vocabulary);
    viewer.setSkeleton(info.skeleton, info.regions.length);
    fillTable();
    $('token').removeAttribute('aria-invalid');
    setStatus('ready');
  } catch (e) {
    $('model').textContent = 'no model';
    // A server still loading its model (503) or not reachable yet is asked again.
    const again = /HTTP 503|cannot reach/.test(e.message);
    if (needsToken(e)) return;
    setStatus(e.message + (again ? '\nasking again in 2 s ...' : ''), true);
    if (again) retry = setTimeout(start, 2000);
  }
}

wire();
start();
