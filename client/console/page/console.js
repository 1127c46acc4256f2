// The teaching console's page: calls orthonet-console's JSON API (console_server.h) and draws
// what it answers. Everything the daemon says is put on the page as text, never as HTML.
'use strict';

const state = {
  console: null, frame: null, scene: null, chosen: -1, category: null, timer: null,
  following: null, followTimer: null, streamFrame: 0,
};

const $ = (id) => document.getElementById(id);

function show(message, kind) {
  const box = $('message');
  box.textContent = message;
  box.className = kind;
  box.hidden = false;
}
const showError = (message) => show(message, 'error');
const showInfo = (message) => show(message, 'info');

function setDaemonState(up, text) {
  const pill = $('daemon-state');
  pill.textContent = text;
  pill.className = 'state ' + (up ? 'up' : 'down');
}

// One call of the console's API; throws an Error whose message is what the page shows.
async function api(path, options = {}) {
  const headers = Object.assign({ 'X-Orthonet-Console': '1' }, options.headers || {});
  const token = $('token').value.trim();
  if (token) headers['Authorization'] = 'Bearer ' + token;
  let response;
  try {
    response = await fetch(path, Object.assign({}, options, { headers }));
  } catch (e) {
    throw new Error('the console does not answer (' + e.message + '): is orthonet-console running?');
  }
  let body = null;
  try {
    body = await response.json();
  } catch (e) {
    body = null;
  }
  if (!response.ok) {
    const error = new Error(body && body.error ? body.error : 'HTTP ' + response.status);
    error.code = body && body.code;
    if (error.code === 'UNAVAILABLE') setDaemonState(false, 'daemon down');
    throw error;
  }
  return body;
}

const post = (path, body) =>
  api(path, { method: 'POST', headers: { 'Content-Type': 'application/json' },
              body: JSON.stringify(body) });

function cell(row, text, className) {
  const td = document.createElement('td');
  td.textContent = text === undefined || text === null ? '' : String(text);
  if (className) td.className = className;
  row.appendChild(td);
  return td;
}

const when = (seconds) => (Number(seconds) ? new Date(Number(seconds) * 1000).toLocaleString() : '');

function humanBytes(n) {
  if (n >= 1 << 30) return (n / (1 << 30)).toFixed(1) + ' GiB';
  if (n >= 1 << 20) return (n / (1 << 20)).toFixed(1) + ' MiB';
  return Math.round(n / 1024) + ' KiB';
}

// --- Scene --------------------------------------------------------------------------------

function frameForm() {
  const file = $('frame-file').files[0];
  if (!file) throw new Error('choose a frame to upload: a PCD file or a depth image');
  const limit = state.console ? state.console.max_upload_bytes : Infinity;
  if (file.size > limit) {
    throw new Error(file.name + ' is ' + humanBytes(file.size) + '; this console accepts at most ' +
                    humanBytes(limit) + ' (orthonet-console --max-upload-mb)');
  }
  const form = new FormData();
  form.append('frame', file);
  form.append('kind', $('frame-kind').value);
  if ($('frame-kind').value === 'depth') {
    for (const k of ['fx', 'fy', 'cx', 'cy']) form.append(k, $(k).value.trim());
    const colour = $('colour-file').files[0];
    if (colour) form.append('colour', colour);
  }
  if ($('stream').value.trim()) form.append('stream', $('stream').value.trim());
  return form;
}

async function recognizeFrame(form) {
  $('recognize').disabled = true;
  try {
    const answer = await api('/api/scene', { method: 'POST', body: form });
    state.frame = form;
    state.scene = answer;
    drawScene(answer);
    setDaemonState(true, 'daemon up');
    return answer;
  } finally {
    $('recognize').disabled = false;
  }
}

function answerText(recognition) {
  return (recognition.category || '?') + (recognition.known ? '' : ' (unknown)');
}

function drawScene(answer) {
  const scene = answer.scene;
  $('scene-result').hidden = false;
  const picture = $('scene-picture');
  const view = $('scene-view');
  for (const old of view.querySelectorAll('.object-box')) old.remove();
  if (answer.picture) {
    picture.src = answer.picture;
    picture.hidden = false;
  } else {
    picture.hidden = true;
    showError(answer.warning);
  }
  const objects = scene.objects || [];
  const summary = objects.length + ' object(s) on the table' +
    (scene.diagnosis ? ': ' + scene.diagnosis : '') + ' (memory version ' + scene.memoryVersion + ')';
  $('scene-summary').textContent = summary;
  const tbody = $('objects').querySelector('tbody');
  tbody.replaceChildren();
  objects.forEach((object, i) => {
    const r = object.recognition;
    const row = document.createElement('tr');
    row.className = 'clickable';
    row.id = 'object-row-' + (i + 1);
    cell(row, i + 1);
    cell(row, answerText(r), r.known ? '' : 'unknown');
    cell(row, Number(r.confidence).toFixed(2));
    cell(row, object.points);
    cell(row, object.trackId);
    row.addEventListener('click', () => choose(i));
    tbody.appendChild(row);
    if (answer.boxes && answer.boxes[i]) {
      const [x, y, w, h] = answer.boxes[i];
      const box = document.createElement('button');
      box.className = 'object-box';
      box.id = 'object-box-' + (i + 1);
      box.title = (i + 1) + ': ' + answerText(r);
      box.style.left = (100 * x / answer.width) + '%';
      box.style.top = (100 * y / answer.height) + '%';
      box.style.width = (100 * w / answer.width) + '%';
      box.style.height = (100 * h / answer.height) + '%';
      // Boxes overlap (they are 3D boxes seen in perspective): the smaller lies on top, so that
      // every object keeps a part of its box to click.
      box.style.zIndex = String(1000000 - Math.min(999999, Math.round(w * h / 4)));
      box.addEventListener('click', () => choose(i));
      view.appendChild(box);
    }
  });
  if (state.chosen >= objects.length) state.chosen = -1;
  choose(state.chosen);
}

function choose(i) {
  state.chosen = i;
  const objects = state.scene ? state.scene.scene.objects || [] : [];
  document.querySelectorAll('.object-box, #objects tbody tr').forEach((e) => e.classList.remove('chosen'));
  if (i < 0 || i >= objects.length) {
    $('selected').hidden = true;
    return;
  }
  for (const id of ['object-box-' + (i + 1), 'object-row-' + (i + 1)]) {
    if ($(id)) $(id).classList.add('chosen');
  }
  const r = objects[i].recognition;
  $('selected').hidden = false;
  $('selected-title').textContent = 'Object ' + (i + 1) + ': ' + answerText(r) + ', confidence ' +
    Number(r.confidence).toFixed(2);
  $('category-name').focus();
}

async function store(correct) {
  const objects = state.scene ? state.scene.scene.objects || [] : [];
  if (state.chosen < 0 || state.chosen >= objects.length) throw new Error('click an object of the frame first');
  const category = $('category-name').value;
  if (!category.trim()) {
    throw new Error('name the object first: a category of 1 to 64 letters, digits and "_-.: /"');
  }
  const viewId = objects[state.chosen].recognition.viewId;
  const stored = await post(correct ? '/api/correct' : '/api/teach', { category, view_id: viewId });
  const n = state.chosen + 1;
  // An uploaded frame again: every object's answer now comes from the memory with this view in
  // it. A followed stream's next frame is answered so by the daemon anyway.
  if (state.frame) await recognizeFrame(state.frame);
  showInfo((correct ? 'Corrected' : 'Taught') + ' object ' + n + ' as "' + stored.category +
           '": stored view ' + (stored.viewIds || []).join(', ') + ', "' + stored.category +
           '" now holds ' + stored.categoryViews + ' view(s) (memory version ' +
           stored.memoryVersion + ').' + (state.frame ? ' The frame was recognized again.' :
             " The stream's next frame is answered with it."));
}

// --- Following a robot's stream ---------------------------------------------------------

function stopFollowing() {
  clearInterval(state.followTimer);
  state.following = null;
  $('follow').textContent = 'Follow';
  $('follow-state').textContent = '';
}

async function pollStream() {
  const stream = state.following;
  const answer = await api('/api/stream?id=' + encodeURIComponent(stream) + '&after=' + state.streamFrame);
  setDaemonState(true, 'daemon up');
  if (stream !== state.following || answer.unchanged) return;
  state.streamFrame = answer.frame;
  state.frame = null;
  state.scene = answer;
  drawScene(answer);
  $('follow-state').textContent = 'frame ' + answer.frame + ' of "' + stream + '", received ' +
    new Date(Number(answer.received_ms)).toLocaleTimeString();
}

function follow() {
  if (state.following) return stopFollowing();
  const stream = $('follow-stream').value.trim();
  if (!stream) throw new Error("type the stream_id the robot sends its frames with");
  state.following = stream;
  state.streamFrame = 0;
  state.chosen = -1;
  $('follow').textContent = 'Stop';
  $('follow-state').textContent = 'waiting for a frame of "' + stream + '"';
  run(pollStream);
  state.followTimer = setInterval(() => run(pollStream), 1000);
}

// --- Memory -------------------------------------------------------------------------------

async function loadCategories() {
  const answer = await api('/api/categories');
  setDaemonState(true, 'daemon up');
  const tbody = $('categories').querySelector('tbody');
  tbody.replaceChildren();
  const categories = answer.categories || [];
  for (const c of categories) {
    const row = document.createElement('tr');
    row.className = 'clickable' + (c.name === state.category ? ' chosen' : '');
    row.dataset.category = c.name;
    cell(row, c.name);
    cell(row, c.views);
    cell(row, c.objects || 0);
    cell(row, c.taughtViews);
    cell(row, c.correctedViews);
    cell(row, when(c.createdAt));
    cell(row, when(c.updatedAt));
    row.addEventListener('click', () => run(() => openCategory(c.name)));
    tbody.appendChild(row);
  }
  if (state.category && !categories.some((c) => c.name === state.category)) {
    state.category = null;
    $('category-detail').hidden = true;
  }
  if (!categories.length) showInfo('The memory is empty: teach an object from the Scene page.');
}

async function openCategory(name) {
  const answer = await api('/api/category?name=' + encodeURIComponent(name));
  state.category = name;
  for (const row of $('categories').querySelectorAll('tbody tr')) {
    row.classList.toggle('chosen', row.dataset.category === name);
  }
  $('category-detail').hidden = false;
  $('category-title').textContent = name + ': ' + answer.category.views + ' view(s) of ' +
    (answer.category.objects || 0) + ' object(s)';
  $('new-name').value = '';
  const tbody = $('views').querySelector('tbody');
  tbody.replaceChildren();
  for (const v of answer.views || []) {
    const row = document.createElement('tr');
    row.id = 'view-' + v.id;
    cell(row, v.id);
    const thumbs = cell(row, '', 'thumbs');
    cell(row, v.source);
    cell(row, v.points);
    cell(row, v.client);
    cell(row, v.object || '');
    cell(row, when(v.createdAt));
    const del = document.createElement('button');
    del.textContent = 'Delete';
    del.className = 'danger';
    del.addEventListener('click', () => run(() => deleteView(v.id)));
    cell(row, '').appendChild(del);
    tbody.appendChild(row);
    api('/api/view-images?id=' + v.id).then((drawn) => {
      for (const image of drawn.images || []) {
        const img = document.createElement('img');
        img.src = 'data:image/png;base64,' + image.png;
        img.alt = image.plane;
        img.title = image.plane + ' (' + image.width + ' x ' + image.height + ')';
        thumbs.appendChild(img);
      }
    }, (e) => { thumbs.textContent = e.message; });
  }
}

async function deleteView(id) {
  if (!window.confirm('Delete view ' + id + ' of "' + state.category + '"? This cannot be undone.')) return;
  const done = await post('/api/delete-view', { view_id: String(id) });
  showInfo('Deleted view ' + id + ' of "' + done.category + '"' +
           (done.categoryRemoved ? '; it was its last view, the category is gone.' :
             '; it holds ' + done.categoryViews + ' view(s) now.'));
  await loadCategories();
  if (state.category) await openCategory(state.category);
}

async function rename() {
  const to = $('new-name').value;
  if (!to.trim()) throw new Error('type the new name first');
  if (!window.confirm('Rename "' + state.category + '" to "' + to + '"? If "' + to +
                      '" exists, the two are merged.')) return;
  const done = await post('/api/rename', { category: state.category, new_name: to });
  showInfo('Renamed "' + state.category + '" to "' + done.category + '"' +
           (done.merged ? ' (merged: it holds ' + done.categoryViews + ' views now)' : '') + '.');
  state.category = done.category;
  await loadCategories();
  await openCategory(done.category);
}

async function forget() {
  const name = state.category;
  if (!window.confirm('Forget "' + name + '" and all its views? This cannot be undone.')) return;
  const done = await post('/api/forget', { category: name });
  showInfo('Forgot "' + name + '" and its ' + done.removedViews + ' view(s).');
  state.category = null;
  $('category-detail').hidden = true;
  await loadCategories();
}

// --- Health -------------------------------------------------------------------------------

function fillPairs(table, pairs) {
  const tbody = table.querySelector('tbody');
  tbody.replaceChildren();
  for (const [name, value] of pairs) {
    const row = document.createElement('tr');
    cell(row, name);
    cell(row, value);
    tbody.appendChild(row);
  }
}

async function loadHealth() {
  const { stats, memory } = await api('/api/health');
  setDaemonState(true, 'daemon up');
  fillPairs($('health-memory'), [
    ['categories', memory.categories], ['views', memory.views],
    ['memory version', memory.memoryVersion], ['backend', memory.databaseBackend],
    ['database', memory.databasePath], ['size', humanBytes(Number(memory.databaseBytes))],
    ['read-only', memory.readOnly ? 'yes' : 'no'],
    ['store problem', memory.storeProblem || 'none'],
    ['encoder', memory.encoder], ['fingerprint', memory.encoderFingerprint],
    ['tracks held', memory.tracksHeld], ['daemon version', memory.version],
    ['up for', Math.round(stats.uptimeSeconds) + ' s'],
  ]);
  const q = stats.encoderQueue;
  fillPairs($('health-queue'), q ? [
    ['objects waiting', q.queuedObjects + ' of at most ' + q.maxQueuedObjects],
    ['batches', q.batches], ['objects encoded', q.objects],
    ['mean batch', Number(q.batches) ? (q.objects / q.batches).toFixed(2) : '-'],
    ['largest batch', q.largestBatch], ['refused (queue full)', q.rejectedObjects],
    ['expired (deadline)', q.expiredObjects],
    ['network busy', (Number(q.busyMicroseconds) / 1e6).toFixed(1) + ' s'],
  ] : [['queue', 'none (this encoder runs in the request threads)']]);
  const tbody = $('health-methods').querySelector('tbody');
  tbody.replaceChildren();
  for (const m of stats.methods || []) {
    const row = document.createElement('tr');
    cell(row, m.method);
    cell(row, m.calls);
    cell(row, m.errors);
    for (const k of ['latencyMsMean', 'latencyMsP50', 'latencyMsP90', 'latencyMsP99', 'latencyMsMax']) {
      cell(row, Number(m[k]).toFixed(1));
    }
    tbody.appendChild(row);
  }
}

// --- Wiring -------------------------------------------------------------------------------

// Runs an action of the page; what goes wrong is shown, never thrown away.
async function run(action) {
  try {
    await action();
  } catch (e) {
    showError(e.message);
  }
}

function showPage(name) {
  $('message').hidden = true;  // a message belongs to the page it was said on
  for (const tab of document.querySelectorAll('.tab')) tab.classList.toggle('active', tab.dataset.page === name);
  for (const page of document.querySelectorAll('.page')) page.hidden = page.id !== 'page-' + name;
  clearInterval(state.timer);
  if (name === 'memory') run(loadCategories);
  if (name === 'health') {
    run(loadHealth);
    state.timer = setInterval(() => run(loadHealth), 2000);
  }
}

document.addEventListener('DOMContentLoaded', () => {
  for (const tab of document.querySelectorAll('.tab')) tab.addEventListener('click', () => showPage(tab.dataset.page));
  $('frame-kind').addEventListener('change', () => { $('depth-fields').hidden = $('frame-kind').value !== 'depth'; });
  $('frame-form').addEventListener('submit', (event) => {
    event.preventDefault();
    run(async () => {
      stopFollowing();
      state.chosen = -1;
      $('message').hidden = true;
      await recognizeFrame(frameForm());
    });
  });
  $('follow-form').addEventListener('submit', (event) => {
    event.preventDefault();
    run(follow);
  });
  $('teach').addEventListener('click', () => run(() => store(false)));
  $('correct').addEventListener('click', () => run(() => store(true)));
  $('refresh-memory').addEventListener('click', () => run(loadCategories));
  $('rename').addEventListener('click', () => run(rename));
  $('forget').addEventListener('click', () => run(forget));
  run(async () => {
    state.console = await api('/api/console');
    $('target').textContent = state.console.target;
    await api('/api/health');
    setDaemonState(true, 'daemon up');
  });
});
