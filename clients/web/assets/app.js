// oldex console: one page over oldex-web's JSON API and event stream (docs/web.md).
'use strict';

const $ = (s) => document.querySelector(s);
const state = {
  session: null, events: [], eventKeys: new Set(), contexts: [], chain: null, robots: [],
  source: null, selected: null, showAllEvents: false, lastIteration: 0,
};
// What the browser test reads: when the first render ended and when each event arrived.
window.oldexConsole = {
  firstRenderMs: null, sinceNavigationMs: null, eventArrivals: [], reconnects: 0, ready: false,
  contextFrames: 0, repeatedFrames: 0,  // context events on the stream, and those the page had
};

function esc(s) {
  return String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' }[c]));
}
const kindName = (k) => String(k || '').replace('EVENT_KIND_', '').toLowerCase();
const chainState = (s) => String(s || '').replace('CHAIN_STATE_', '').toLowerCase();
const token = () => $('#token').value.trim();
const enc = encodeURIComponent;

async function api(path, options = {}) {
  const headers = Object.assign({}, options.headers || {});
  if (options.write) {
    if (!token()) throw new Error('paste a token to start or stop a chain (read-only without one)');
    headers.Authorization = 'Bearer ' + token();
  }
  const res = await fetch(path, { method: options.method || 'GET', body: options.body, headers });
  const text = await res.text();
  let body = null;
  try { body = text ? JSON.parse(text) : null; } catch (e) { body = null; }
  if (!res.ok) throw new Error(body && body.message ? `${body.code}: ${body.message}` : `${res.status} ${text}`);
  return body;
}

// keepFocus re-renders with `render` and gives the focus back to the element of `container`
// that had it (found again by its data-context or data-session), so a re-render on a live
// event does not throw a keyboard user out.
function keepFocus(container, render) {
  const active = document.activeElement;
  const key = active && container.contains(active) ? (active.dataset.context ?? active.dataset.session) : undefined;
  render();
  if (key === undefined) return;
  const again = container.querySelector(`[data-context="${CSS.escape(String(key))}"], [data-session="${CSS.escape(String(key))}"]`);
  if (again) again.focus();
}

function banner(text, ok) {
  const b = $('#banner');
  b.hidden = !text;
  b.textContent = text || '';
  b.className = ok ? 'ok' : '';
}

function serverPill(connected, text) {
  const p = $('#server-status');
  p.textContent = text;
  p.className = 'pill ' + (connected ? 'ok' : 'down');
}

// ---- sessions ----
async function loadSessions() {
  try {
    const r = await api('/api/sessions');
    serverPill(true, 'server connected');
    const ul = $('#sessions');
    keepFocus(ul, () => renderSessions(ul, r.sessions));
  } catch (e) {
    serverPill(false, 'server unreachable');
  }
}

function renderSessions(ul, sessions) {
  ul.innerHTML = '';
  for (const s of sessions) {
    const li = document.createElement('li');
    const b = document.createElement('button');
    b.innerHTML = `${esc(s.name)}<small>${s.iterations_ended} iterations · ${s.contexts} contexts · ${s.sequences} sequences</small>`;
    b.setAttribute('aria-current', String(s.name === state.session));
    b.dataset.session = s.name;
    b.onclick = () => selectSession(s.name);
    li.appendChild(b);
    ul.appendChild(li);
  }
  if (!sessions.length) ul.innerHTML = '<li class="note">no sessions yet</li>';
}

async function selectSession(name) {
  const t0 = performance.now();
  state.session = name;
  state.events = []; state.eventKeys = new Set(); state.selected = null; state.lastIteration = 0;
  state.chain = null;
  delete $('#chain-robots').dataset.edited;
  loadRobots();
  history.replaceState(null, '', '#' + enc(name));
  $('#session-title').textContent = 'Session ' + name;
  $('#tabs').hidden = false;
  showTab(currentTab());
  document.querySelectorAll('#sessions button').forEach((b) => b.setAttribute('aria-current', String(b.dataset.session === name)));
  try {
    await reloadSession();
    // Rendered once the browser has laid out and painted it: after the next frame.
    await new Promise((resolve) => requestAnimationFrame(() => setTimeout(resolve, 0)));
    window.oldexConsole.firstRenderMs = performance.now() - t0;
    window.oldexConsole.sinceNavigationMs = performance.now();
    window.oldexConsole.ready = true;
  } catch (e) {
    banner(e.message);
  }
  watch();
}

async function reloadSession() {
  const name = state.session;
  // A session that never ran a chain answers NOT_FOUND for it.
  const [events, contexts, chain] = await Promise.all([
    api(`/api/sessions/${enc(name)}/events`), api(`/api/sessions/${enc(name)}/contexts`),
    api(`/api/sessions/${enc(name)}/chain`).catch(() => null)]);
  if (name !== state.session) return;
  for (const e of events.events) addEvent(e, false);
  state.contexts = contexts.contexts;
  state.chain = chain;
  renderTimeline(); renderEvents(); renderContexts(); renderChain();
}

// ---- live events ----
function eventKey(c) { return [c.iteration, c.kind, c.from_context, c.to_context].join('/'); }

function addEvent(e, live) {
  if (!e.context) return false;
  const key = eventKey(e.context);
  if (state.eventKeys.has(key)) return false;
  state.eventKeys.add(key);
  state.events.push(e.context);
  state.lastIteration = Math.max(state.lastIteration, e.context.iteration);
  if (live) window.oldexConsole.eventArrivals.push({ key, at: Date.now(), kind: kindName(e.context.kind) });
  return true;
}

let refreshTimer = null;
function refreshContextsSoon() {
  clearTimeout(refreshTimer);
  refreshTimer = setTimeout(async () => {
    try {
      const r = await api(`/api/sessions/${enc(state.session)}/contexts`);
      if (JSON.stringify(r.contexts) === JSON.stringify(state.contexts)) return;  // nothing new
      state.contexts = r.contexts;
      renderTimeline(); renderContexts();
    } catch (e) { /* the status frame says why */ }
  }, 250);
}

function watch() {
  if (state.source) state.source.close();
  const name = state.session;
  const src = new EventSource(`/api/sessions/${enc(name)}/watch?from=${state.lastIteration}`);
  state.source = src;
  src.addEventListener('context', (m) => {
    window.oldexConsole.contextFrames++;
    if (addEvent(JSON.parse(m.data), true)) {
      renderTimeline(); renderEvents(); refreshContextsSoon();
    } else {
      window.oldexConsole.repeatedFrames++;
    }
  });
  src.addEventListener('chain', (m) => {
    const c = JSON.parse(m.data).chain;
    // Progress carries only the latest repetition's summary: keep the ones this chain had
    // (another chain, from its first iteration, starts afresh).
    const same = state.chain && state.chain.first_iteration === c.first_iteration;
    const byRepetition = new Map(same ? (state.chain.done || []).map((d) => [d.repetition, d]) : []);
    for (const d of c.done) byRepetition.set(d.repetition, d);
    c.done = [...byRepetition.values()];
    state.chain = c;
    renderChain();
    refreshContextsSoon();  // the current context's span grows with the chain
  });
  src.addEventListener('status', async (m) => {
    const s = JSON.parse(m.data);
    if (!s.connected) {
      serverPill(false, 'server unreachable');
      banner(`oldex-server at ${s.server} is unreachable (${s.message}); reconnecting…`);
    } else {
      serverPill(true, 'server connected');
      if (s.reconnected) {
        window.oldexConsole.reconnects++;
        banner(`reconnected to oldex-server at ${s.server}`, true);
        try { await reloadSession(); } catch (e) { banner(e.message); }
      }
    }
  });
  src.onerror = () => { serverPill(false, 'console unreachable'); };
  src.onopen = () => { loadSessions(); };
}

// ---- timeline ----
// Attribute names <joint>_<NN> grouped by joint: "theta3_01…15" for a run of frames.
function compact(names) {
  const byJoint = new Map(), other = [];
  for (const n of names) {
    const m = /^(.*)_(\d\d)$/.exec(n);
    if (!m) { other.push(n); continue; }
    if (!byJoint.has(m[1])) byJoint.set(m[1], []);
    byJoint.get(m[1]).push(Number(m[2]));
  }
  const out = [];
  for (const [joint, frames] of byJoint) {
    frames.sort((a, b) => a - b);
    const run = frames.length > 2 && frames[frames.length - 1] - frames[0] === frames.length - 1;
    const two = (f) => String(f).padStart(2, '0');
    out.push(run ? `${joint}_${two(frames[0])}…${two(frames[frames.length - 1])}` : frames.map((f) => `${joint}_${two(f)}`).join(', '));
  }
  return out.concat(other).join(', ');
}

function describeEvent(c) {
  const parts = [];
  if (c.removed_attributes.length) parts.push('lost ' + compact(c.removed_attributes));
  if (c.added_attributes.length) parts.push('gained ' + compact(c.added_attributes));
  const oldT = new Set(c.old_tests), newT = new Set(c.new_tests);
  const gone = c.old_tests.filter((t) => !newT.has(t)), came = c.new_tests.filter((t) => !oldT.has(t));
  if (came.length) parts.push('now tests ' + compact(came));
  if (gone.length) parts.push('no longer tests ' + compact(gone));
  const ev = c.evidence;
  if (ev && ev.before) {
    const rate = (x) => x && Number(x.examples) ? (100 * Number(x.errors) / Number(x.examples)).toFixed(1) + '%' : '—';
    parts.push(`error ${rate(ev.before)} → ${rate(ev.after)} (p=${Number(ev.p_value).toExponential(1)} < ${Number(ev.threshold).toExponential(1)})`);
    const from = state.contexts.find((x) => x.id === c.from_context);
    if (from && from.tolerance) parts.push(`context ${from.id} had absorbed error rises of up to ${(100 * from.tolerance).toFixed(1)} points`);
  }
  return parts.join('; ');
}

// One lane per context (a recurring context's spans share its lane), coloured by the reason it
// was opened; events are marks under the lanes.
function renderTimeline() {
  const el = $('#timeline');
  keepFocus(el, () => drawTimeline(el));
}

function drawTimeline(el) {
  const contexts = state.contexts;
  let last = state.lastIteration;
  for (const c of contexts) for (const s of c.spans) last = Math.max(last, s.last_iteration);
  if (!contexts.length) { el.innerHTML = '<p class="note">no contexts yet: the session has not ended an iteration</p>'; return; }
  const lane = Math.max(4, Math.min(26, Math.floor(260 / contexts.length)));
  const labelled = lane >= 12;
  const W = Math.max(el.clientWidth || 800, 320), left = labelled ? 34 : 8, right = 8, top = 6;
  const lanesH = lane * contexts.length, H = top + lanesH + 44;
  const x = (it) => left + ((it - 1) / Math.max(last, 1)) * (W - left - right);
  const parts = [`<svg viewBox="0 0 ${W} ${H}" height="${H}" role="img" aria-label="${contexts.length} contexts over ${last} iterations">`];
  contexts.forEach((c, row) => {
    const reason = kindName(c.reason), y = top + row * lane;
    parts.push(`<g class="band${state.selected === c.id ? ' selected' : ''}" tabindex="0" role="button" data-context="${c.id}" aria-label="context ${c.id} (${reason}), iterations ${spansText(c)}">` +
      `<title>context ${c.id} (${reason}), iterations ${spansText(c)}</title>`);
    if (labelled) parts.push(`<text x="4" y="${y + lane - 4}" font-size="11" fill="#5b6775">${c.id}</text>`);
    for (const s of c.spans) {
      const x0 = x(s.first_iteration), w = Math.max(x(s.last_iteration + 1) - x0, 1.5);
      parts.push(`<rect x="${x0.toFixed(1)}" y="${y + 1}" width="${w.toFixed(1)}" height="${lane - 2}" fill="var(--${reason})"></rect>`);
    }
    parts.push('</g>');
  });
  const my = top + lanesH + 4;
  for (const e of state.events) {
    const k = kindName(e.kind), cx = x(e.iteration).toFixed(1);
    parts.push(`<path d="M${cx} ${my} l-4 8 h8 z" fill="var(--${k})" class="mark mark-${k}"><title>iteration ${e.iteration}: ${k} ${e.from_context}→${e.to_context} ${esc(describeEvent(e))}</title></path>`);
  }
  // Ticks every `step` iterations, about ten of them, the last iteration always shown.
  const step = Math.max(1, Math.ceil(last / 10));
  const ticks = [];
  for (let it = 1; it <= last; it += step) ticks.push(it);
  if (ticks[ticks.length - 1] !== last) {
    if (ticks.length > 1 && last - ticks[ticks.length - 1] < step) ticks.pop();
    ticks.push(last);
  }
  ticks.forEach((it, i) => {
    const anchor = i === 0 ? 'start' : i === ticks.length - 1 ? 'end' : 'middle';
    parts.push(`<text x="${x(it)}" y="${my + 28}" font-size="11" fill="#5b6775" text-anchor="${anchor}">${it}</text>`);
  });
  parts.push('</svg>');
  el.innerHTML = parts.join('');
}

function renderEvents() {
  const body = $('#events tbody');
  const events = state.events.slice().reverse();
  const shown = state.showAllEvents ? events : events.slice(0, 200);
  $('#event-count').textContent = `(${events.length})`;
  $('#events-all').hidden = state.showAllEvents || events.length <= 200;
  body.innerHTML = shown.map((e) => {
    const k = kindName(e.kind);
    return `<tr data-kind="${k}"><td>${e.iteration}</td><td><span class="kind k-${k}">${k}</span></td>` +
      `<td>${e.from_context} → ${e.to_context}</td><td>${esc(describeEvent(e))}</td></tr>`;
  }).join('');
}

// ---- contexts and trees ----
const spansText = (c) => c.spans.map((s) => s.first_iteration === s.last_iteration ? s.first_iteration : `${s.first_iteration}–${s.last_iteration}`).join(', ');
const errorText = (e) => e && Number(e.examples) ? `${(100 * Number(e.errors) / Number(e.examples)).toFixed(1)}% of ${e.examples}` : '—';

function renderContexts() {
  keepFocus($('#contexts'), drawContexts);
}

function drawContexts() {
  const body = $('#contexts tbody');
  body.innerHTML = state.contexts.map((c) => `<tr tabindex="0" data-context="${c.id}" class="${state.selected === c.id ? 'selected' : ''}">` +
    `<td>${c.id}${c.current ? ' (current)' : ''}</td><td><span class="kind k-${kindName(c.reason)}">${kindName(c.reason)}</span></td>` +
    `<td>${c.derived_from}</td><td>${esc(c.configuration.join(', '))}</td><td>${spansText(c)}</td><td>${c.instances}</td>` +
    `<td>${c.tests}</td><td>${errorText(c.settled_errors)}</td><td>${c.tolerance ? (100 * c.tolerance).toFixed(1) + '%' : '—'}</td></tr>`).join('');
  const options = state.contexts.map((c) => `<option value="${c.id}">context ${c.id}</option>`).join('');
  for (const id of ['#cmp-a', '#cmp-b']) {
    const sel = $(id), keep = sel.value;
    sel.innerHTML = options;
    if (keep) sel.value = keep;
  }
  const choice = $('#classify-choice'), kept = choice.value;
  choice.innerHTML = '<option value="">of the configuration</option><option value="best">most confident</option>' + options;
  choice.value = kept;
}

function treeCard(c, against) {
  const url = `/api/sessions/${enc(state.session)}/contexts/${c.id}/tree.svg` + (against >= 0 ? `?against=${against}` : '');
  return `<div class="tree" data-context="${c.id}"><h3>Context ${c.id} <span class="kind k-${kindName(c.reason)}">${kindName(c.reason)}</span></h3>` +
    `<p class="facts">${c.tests} tests · ${c.instances} instances · iterations ${spansText(c)} · joints ${esc(c.configuration.join(', '))}` +
    `${against >= 0 ? ` · <span class="changed">red: tested here, not in context ${against}</span>` : ''}</p>` +
    `<a href="${url}" target="_blank" title="open the picture on its own"><img alt="decision tree of context ${c.id}" src="${url}"></a></div>`;
}

function attachTreeFallback(el) {
  el.querySelectorAll('.tree img').forEach((img) => {
    img.addEventListener('error', async () => {
      // No picture (Graphviz missing, a tree too large): say why and show the text.
      const id = img.closest('.tree').dataset.context;
      const why = document.createElement('p');
      why.className = 'error';
      const pre = document.createElement('pre');
      try {
        const answer = await fetch(img.src).then((r) => r.text());
        try { why.textContent = JSON.parse(answer).message; } catch (e) { why.textContent = 'no picture'; }
        pre.textContent = await fetch(`/api/sessions/${enc(state.session)}/contexts/${id}/tree.txt`).then((r) => r.text());
      } catch (e) {
        why.textContent = 'the console cannot be reached: ' + e.message;
      }
      img.closest('a').replaceWith(why, pre);
    }, { once: true });
  });
}

function selectContext(id) {
  state.selected = id;
  const c = state.contexts.find((x) => x.id === id);
  if (!c) return;
  showTab('contexts');
  renderContexts(); renderTimeline();
  const el = $('#context-detail');
  el.innerHTML = `<div class="trees">${treeCard(c, c.derived_from)}</div>` +
    `<p class="facts">tested: ${esc(c.tested_attributes.join(', ') || 'nothing (one leaf)')}</p>`;
  attachTreeFallback(el);
  $('#cmp-a').value = String(id);
}

async function compare() {
  const a = Number($('#cmp-a').value), b = Number($('#cmp-b').value);
  const ca = state.contexts.find((x) => x.id === a), cb = state.contexts.find((x) => x.id === b);
  if (!ca || !cb) return;
  const el = $('#context-detail');
  try {
    const d = await api(`/api/sessions/${enc(state.session)}/diff?a=${a}&b=${b}`);
    el.innerHTML = `<p>only in ${a}: <b class="changed">${esc(d.only_in_a.join(', ') || '—')}</b> · only in ${b}: <b class="changed">${esc(d.only_in_b.join(', ') || '—')}</b> · both: ${esc(d.in_both.join(', ') || '—')}</p>` +
      `<div class="trees">${treeCard(ca, b)}${treeCard(cb, a)}</div>`;
    attachTreeFallback(el);
  } catch (e) { el.innerHTML = `<p class="error">${esc(e.message)}</p>`; }
}

// ---- robots ----
function ago(ms) {
  const t = Number(ms);
  if (!t) return '—';
  const s = Math.max(0, Math.round((Date.now() - t) / 1000));
  return s < 60 ? `${s} s ago` : s < 3600 ? `${Math.round(s / 60)} min ago` : new Date(t).toLocaleString();
}

async function loadRobots() {
  try {
    const r = await api('/api/robots');
    state.robots = r.robots;
    $('#robots tbody').innerHTML = r.robots.map((x) => `<tr data-robot="${esc(x.robot_id)}"><td>${esc(x.robot_id)}</td><td>${esc(x.session)}</td>` +
      `<td>${x.virtual_body ? 'virtual' : 'real'}</td><td>${esc(x.joint_names.join(', '))}</td>` +
      `<td class="damage">${x.lost_joints.length ? 'lost ' + esc(x.lost_joints.join(', ')) : 'none'}</td><td>${esc(x.state)}</td>` +
      `<td>${ago(x.connected_unix_ms)}</td><td>${x.observations}</td><td>${ago(x.last_observation_unix_ms)}</td></tr>`).join('') ||
      '<tr><td colspan="9" class="note">no robots connected</td></tr>';
    const input = $('#chain-robots');
    if (!input.dataset.edited && state.session) {
      input.value = r.robots.filter((x) => x.session === state.session).map((x) => x.robot_id).sort().join(',');
    }
  } catch (e) { /* the pill says the server is unreachable */ }
}

// ---- chain ----
function renderChain() {
  const c = state.chain;
  const progress = $('#chain-progress');
  const plots = [$('#chain-plot'), $('#timeline-chain')];
  const show = (html) => plots.forEach((p) => { p.innerHTML = html; });
  if (!c || !c.state) { progress.innerHTML = '<p class="note">no chain has run on this session</p>'; show(''); return; }
  progress.innerHTML = `<p id="chain-state" data-state="${chainState(c.state)}"><b>${chainState(c.state)}</b> · repetition ${c.repetition} · ${esc(c.behavior || '')} · ${esc(c.message || '')}</p>`;
  const done = (c.done || []).slice().sort((a, b) => a.repetition - b.repetition);
  if (!done.length) { show(''); return; }
  const W = 640, H = 220, l = 44, r = 12, t = 12, b = 32;
  const maxRep = Math.max(...done.map((d) => d.repetition), 2);
  const maxErr = Math.max(...done.map((d) => d.max_abs_error_deg), 1);
  const x = (rep) => l + ((rep - 1) / (maxRep - 1)) * (W - l - r);
  const y = (v) => H - b - (v / maxErr) * (H - t - b);
  const line = (f) => done.map((d, i) => `${i ? 'L' : 'M'}${x(d.repetition).toFixed(1)} ${y(f(d)).toFixed(1)}`).join(' ');
  show(`<h3>Chain: ${chainState(c.state)}, repetition ${c.repetition}</h3><svg viewBox="0 0 ${W} ${H}" role="img" aria-label="error per repetition">` +
    `<line x1="${l}" y1="${H - b}" x2="${W - r}" y2="${H - b}" stroke="#999"/><line x1="${l}" y1="${t}" x2="${l}" y2="${H - b}" stroke="#999"/>` +
    `<path d="${line((d) => d.max_abs_error_deg)}" fill="none" stroke="var(--drift)" stroke-width="2"/>` +
    `<path d="${line((d) => d.mean_abs_error_deg)}" fill="none" stroke="var(--start)" stroke-width="2"/>` +
    done.map((d) => `<circle cx="${x(d.repetition)}" cy="${y(d.mean_abs_error_deg)}" r="3" fill="var(--start)"><title>repetition ${d.repetition}: mean ${d.mean_abs_error_deg.toFixed(2)}°, max ${d.max_abs_error_deg.toFixed(2)}° (${esc(d.teacher)} → ${esc(d.student)}, joints ${esc(d.joint_names.join(','))})</title></circle>`).join('') +
    `<text x="${l}" y="${H - 8}" font-size="11">repetition 1</text><text x="${W - r}" y="${H - 8}" font-size="11" text-anchor="end">${maxRep}</text>` +
    `<text x="4" y="${t + 10}" font-size="11">${maxErr.toFixed(1)}°</text><text x="${l - 6}" y="${H - b + 4}" font-size="11" text-anchor="end">0°</text>` +
    `<text x="${W - r}" y="${t + 10}" font-size="11" text-anchor="end"><tspan fill="var(--start)">mean</tspan> / <tspan fill="var(--drift)">max</tspan> |error| per repetition</text></svg>`);
}

function parseDamage(text) {
  return text.split(',').map((s) => s.trim()).filter(Boolean).map((s) => {
    const m = /^([^:@\s]+):([^:@\s]+)@(\d+)$/.exec(s);
    if (!m) throw new Error(`damage "${s}": write robot:joint@repetition, e.g. r2:theta3@10`);
    return { robot_id: m[1], joint: m[2], repetition: Number(m[3]) };
  });
}

async function startChain(ev) {
  ev.preventDefault();
  const note = $('#chain-note');
  try {
    const list = (s) => s.split(',').map((x) => x.trim()).filter(Boolean);
    const request = {
      robots: list($('#chain-robots').value), behaviors: list($('#chain-behaviors').value),
      repetitions: Number($('#chain-reps').value) || 0, frames_per_second: Number($('#chain-fps').value) || 0,
      damage: parseDamage($('#chain-damage').value), repair: $('#chain-repair').checked,
    };
    state.chain = await api(`/api/sessions/${enc(state.session)}/chain`, { method: 'POST', write: true, body: JSON.stringify(request), headers: { 'Content-Type': 'application/json' } });
    note.textContent = 'chain started';
    note.className = 'note';
    renderChain();
  } catch (e) { note.textContent = e.message; note.className = 'error'; }
}

async function stopChain() {
  const note = $('#chain-note');
  try {
    state.chain = await api(`/api/sessions/${enc(state.session)}/chain/stop`, { method: 'POST', write: true });
    note.textContent = 'chain stopped';
    renderChain();
  } catch (e) { note.textContent = e.message; note.className = 'error'; }
}

function updateWriteControls() {
  const has = Boolean(token());
  $('#chain-start').disabled = !has;
  $('#chain-stop').disabled = !has;
  if (!has) $('#chain-note').textContent = 'read-only: paste a token above to start or stop a chain';
  else if ($('#chain-note').textContent.startsWith('read-only')) $('#chain-note').textContent = '';
}

// ---- classify ----
async function classify() {
  const choice = $('#classify-choice').value;
  const q = choice === 'best' ? '?choice=best' : choice ? `?context=${enc(choice)}` : '';
  try {
    const r = await api(`/api/sessions/${enc(state.session)}/classify${q}`, { method: 'POST', body: $('#classify-text').value, headers: { 'Content-Type': 'text/csv' } });
    $('#classify-summary').textContent = r.labelled ? `${r.correct} of ${r.labelled} labelled sequences classified as expected (${(100 * r.correct / r.labelled).toFixed(1)}%)` : `${r.sequences.length} sequences classified`;
    $('#classify-summary').className = '';
    $('#classified tbody').innerHTML = r.sequences.map((s) => {
      if (s.error) return `<tr><td>${esc(s.where)}</td><td>${esc(s.expected)}</td><td colspan="3" class="error">${esc(s.error)}</td></tr>`;
      const a = s.answer, score = a.scores.find((x) => x.label === a.label);
      const wrong = s.expected && s.expected !== a.label ? ' class="error"' : '';
      return `<tr><td>${esc(s.where)}</td><td>${esc(s.expected)}</td><td${wrong}>${esc(a.label)}</td>` +
        `<td>${score ? (100 * score.probability).toFixed(1) + '%' : '—'}</td><td>${a.context}</td></tr>`;
    }).join('');
  } catch (e) { $('#classify-summary').textContent = e.message; $('#classify-summary').className = 'error'; }
}

// ---- tabs ----
function currentTab() {
  const sel = document.querySelector('[role=tab][aria-selected=true]');
  return sel ? sel.dataset.tab : 'timeline';
}

function showTab(name) {
  document.querySelectorAll('[role=tab]').forEach((t) => {
    const on = t.dataset.tab === name;
    t.setAttribute('aria-selected', String(on));
    t.tabIndex = on ? 0 : -1;
  });
  document.querySelectorAll('[role=tabpanel]').forEach((p) => { p.hidden = p.id !== 'tab-' + name; });
  if (name === 'timeline') renderTimeline();
}

function init() {
  const tabs = [...document.querySelectorAll('[role=tab]')];
  tabs.forEach((t, i) => {
    t.addEventListener('click', () => showTab(t.dataset.tab));
    t.addEventListener('keydown', (ev) => {
      const d = ev.key === 'ArrowRight' ? 1 : ev.key === 'ArrowLeft' ? -1 : 0;
      if (!d) return;
      const next = tabs[(i + d + tabs.length) % tabs.length];
      showTab(next.dataset.tab);
      next.focus();
    });
  });
  $('#token').value = sessionStorage.getItem('oldex-token') || '';
  $('#token').addEventListener('input', () => { sessionStorage.setItem('oldex-token', token()); updateWriteControls(); });
  $('#chain-form').addEventListener('submit', startChain);
  $('#chain-robots').addEventListener('input', (ev) => { ev.target.dataset.edited = 'yes'; });
  $('#chain-stop').addEventListener('click', stopChain);
  $('#cmp-go').addEventListener('click', compare);
  $('#events-all').addEventListener('click', () => { state.showAllEvents = true; renderEvents(); });
  $('#classify-go').addEventListener('click', classify);
  $('#classify-file').addEventListener('change', async (ev) => {
    const f = ev.target.files[0];
    if (f) $('#classify-text').value = await f.text();
  });
  window.addEventListener('resize', () => renderTimeline());
  // One listener for every band of the timeline and every row of the contexts table.
  const openContext = (ev) => {
    const target = ev.target.closest('[data-context]');
    if (target && (ev.type === 'click' || ev.key === 'Enter' || ev.key === ' ')) {
      ev.preventDefault();
      selectContext(Number(target.dataset.context));
    }
  };
  for (const id of ['#timeline', '#contexts']) {
    $(id).addEventListener('click', openContext);
    $(id).addEventListener('keydown', openContext);
  }
  updateWriteControls();
  loadSessions().then(() => {
    const wanted = decodeURIComponent(location.hash.slice(1));
    if (wanted) selectSession(wanted);
  });
  loadRobots();
  setInterval(() => { loadSessions(); if (state.session) refreshContextsSoon(); }, 5000);
  setInterval(loadRobots, 2000);
}

init();
