// garmentgen browse: the garment table (index.html) and a garment's page (garment.html#<id>).
// The data are column files data/c<column>_<chunk>.js, each calling GG.chunk; the pages load
// them as scripts, since a page opened from the file system may not fetch files.
// State lives in the address after '#', so that a view can be kept and shared:
//   f.<column>=<value>    the column equals the value (as shown; "(none)" for no value)
//   has.<column>=<text>   the column's text contains the text (any case)
//   min.<column>=<x>, max.<column>=<x>   a numeric column within bounds (inclusive)
//   sort=<column>, desc=1, page=<n>
// When a page is ready its body carries data-ready, data-count and data-rows (the table),
// data-ready-ms (the table: milliseconds from the start of the page), data-charts, and
// data-images / data-images-loaded (how many images it shows and how many decoded).
'use strict';

const GG = { manifest: null, data: {}, loading: {} };

GG.setManifest = (m) => { GG.manifest = m; };

GG.chunk = (col, k, enc) => {
  const values = enc && !Array.isArray(enc) ? enc.c.map((c) => (c < 0 ? null : enc.d[c])) : enc;
  (GG.data[col] = GG.data[col] || [])[k] = values;
};

const PAGE_ROWS = 100;
const NONE = '(none)';

function chunks() {
  return Math.ceil(GG.manifest.rows / GG.manifest.chunk_rows);
}

function loadChunk(col, k) {
  const key = col + '_' + k;
  if (!GG.loading[key]) {
    GG.loading[key] = new Promise((resolve, reject) => {
      const s = document.createElement('script');
      s.src = 'data/c' + col + '_' + k + '.js';
      s.onload = () => resolve();
      s.onerror = () => reject(new Error('cannot load ' + s.src));
      document.head.appendChild(s);
    });
  }
  return GG.loading[key];
}

function loadColumn(col) {
  const all = [];
  for (let k = 0; k < chunks(); k++) all.push(loadChunk(col, k));
  return Promise.all(all);
}

function colIndex(name) {
  return GG.manifest.columns.findIndex((c) => c.name === name);
}

function value(col, row) {
  const n = GG.manifest.chunk_rows;
  const k = Math.floor(row / n);
  return GG.data[col][k][row - k * n];
}

function shown(v) {
  if (v === null || v === undefined) return NONE;
  if (typeof v === 'number' && !Number.isInteger(v)) return String(Math.round(v * 1000) / 1000);
  return String(v);
}

function isNumeric(col) {
  const kind = GG.manifest.columns[col].kind;
  return kind === 'int' || kind === 'float';
}

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
}

function fileUrl(rel) {
  return GG.manifest.root + rel.split('/').map(encodeURIComponent).join('/');
}

// --- the address -------------------------------------------------------------------------------

function parseHash() {
  const state = { filters: [], sort: null, desc: false, page: 0 };
  const text = location.hash.slice(1);
  if (!text) return state;
  for (const part of text.split('&')) {
    const eq = part.indexOf('=');
    const key = decodeURIComponent(eq < 0 ? part : part.slice(0, eq));
    const val = eq < 0 ? '' : decodeURIComponent(part.slice(eq + 1));
    const dot = key.indexOf('.');
    const op = dot < 0 ? key : key.slice(0, dot);
    if (['f', 'has', 'min', 'max'].includes(op) && dot > 0) {
      state.filters.push({ op, col: key.slice(dot + 1), value: val });
    } else if (key === 'sort') state.sort = val;
    else if (key === 'desc') state.desc = val === '1';
    else if (key === 'page') state.page = Math.max(0, parseInt(val, 10) || 0);
  }
  return state;
}

function writeHash(state) {
  const parts = state.filters
    .filter((f) => f.value !== '')
    .map((f) => encodeURIComponent(f.op + '.' + f.col) + '=' + encodeURIComponent(f.value));
  if (state.sort) parts.push('sort=' + encodeURIComponent(state.sort));
  if (state.desc) parts.push('desc=1');
  if (state.page) parts.push('page=' + state.page);
  history.replaceState(null, '', '#' + parts.join('&'));
}

// --- the garment table -------------------------------------------------------------------------

function matches(f, col, row) {
  const v = value(col, row);
  if (f.op === 'f') return shown(v) === f.value;
  if (f.op === 'has') return v !== null && String(v).toLowerCase().includes(f.value.toLowerCase());
  if (typeof v !== 'number') return false;
  const bound = parseFloat(f.value);
  if (Number.isNaN(bound)) return true;
  return f.op === 'min' ? v >= bound : v <= bound;
}

function filtered(state) {
  const fs = state.filters.filter((f) => f.value !== '').map((f) => [f, colIndex(f.col)]);
  const rows = [];
  for (let r = 0; r < GG.manifest.rows; r++) {
    if (fs.every(([f, col]) => matches(f, col, r))) rows.push(r);
  }
  if (state.sort !== null && colIndex(state.sort) >= 0) {
    const col = colIndex(state.sort);
    const numeric = isNumeric(col);
    const key = (r) => value(col, r);
    rows.sort((a, b) => {
      const x = key(a);
      const y = key(b);
      if (x === y) return a - b;
      if (x === null) return 1;
      if (y === null) return -1;
      const c = numeric && typeof x === 'number' && typeof y === 'number'
        ? x - y : String(x).localeCompare(String(y));
      return state.desc ? -c : c;
    });
  }
  return rows;
}

function distinct(col) {
  const counts = new Map();
  for (let r = 0; r < GG.manifest.rows; r++) {
    const v = shown(value(col, r));
    counts.set(v, (counts.get(v) || 0) + 1);
  }
  return [...counts.entries()].sort((a, b) => a[0].localeCompare(b[0]));
}

function filterControl(state, f, rerender) {
  const col = colIndex(f.col);
  const label = el('label', { class: 'filter' }, f.col + ' ');
  const set = (v) => { f.value = v; state.page = 0; rerender(); };
  if (f.op === 'min' || f.op === 'max') {
    label.append(el('input', {
      type: 'number', step: 'any', placeholder: f.op, value: f.value,
      onchange: (e) => set(e.target.value),
    }));
  } else if (f.op === 'has') {
    label.append(el('input', {
      type: 'text', placeholder: 'contains', value: f.value,
      onchange: (e) => set(e.target.value),
    }));
  } else {
    const select = el('select', { onchange: (e) => set(e.target.value) }, el('option', { value: '', text: 'any' }));
    for (const [v, n] of distinct(col)) {
      const o = el('option', { value: v, text: v + ' (' + n + ')' });
      if (v === f.value) o.selected = true;
      select.append(o);
    }
    label.append(select);
  }
  return label;
}

// the filters a column gets by default: categories for text and booleans, bounds for numbers
function defaultFilters(state, names) {
  for (const name of names) {
    const col = colIndex(name);
    if (name === 'sample_id' || name === 'thumbnail') continue;
    const ops = isNumeric(col) ? ['min', 'max'] : ['f'];
    for (const op of ops) {
      if (!state.filters.some((f) => f.col === name && f.op === op)) {
        state.filters.push({ op, col: name, value: '' });
      }
    }
  }
}

function renderFilters(state, rerender) {
  const box = document.getElementById('filters');
  box.replaceChildren();
  for (const f of state.filters) box.append(filterControl(state, f, rerender));
  const picker = el('select', {}, el('option', { value: '', text: 'filter on another column…' }));
  for (const c of GG.manifest.columns) {
    if (!state.filters.some((f) => f.col === c.name)) picker.append(el('option', { value: c.name, text: c.name }));
  }
  picker.addEventListener('change', async () => {
    const name = picker.value;
    if (!name) return;
    await loadColumn(colIndex(name));
    defaultFilters(state, [name]);
    if (GG.manifest.columns[colIndex(name)].kind === 'str') state.filters.push({ op: 'has', col: name, value: '' });
    renderFilters(state, rerender);
    rerender();
  });
  box.append(picker);
}

function whenImagesLoaded(root) {
  const images = [...root.querySelectorAll('img')];
  return Promise.all(images.map((i) => (i.complete ? null : new Promise((done) => {
    i.addEventListener('load', done);
    i.addEventListener('error', done);
  })))).then(() => {
    const all = [...document.images];
    document.body.dataset.images = all.length;
    document.body.dataset.imagesLoaded = all.filter((i) => i.complete && i.naturalWidth > 0).length;
  });
}

function renderTable(state) {
  const rows = filtered(state);
  document.body.dataset.count = rows.length;
  document.body.dataset.rows = GG.manifest.rows;
  document.getElementById('count').textContent =
    rows.length + ' of ' + GG.manifest.rows + ' garments';
  const names = GG.manifest.list.concat(
    state.filters.map((f) => f.col).filter((n, i, a) => !GG.manifest.list.includes(n) && a.indexOf(n) === i));
  const cols = names.map(colIndex);
  const pages = Math.max(1, Math.ceil(rows.length / PAGE_ROWS));
  state.page = Math.min(state.page, pages - 1);
  const table = document.getElementById('garments');
  const head = el('tr');
  for (const name of names) {
    const mark = state.sort === name ? (state.desc ? ' ▼' : ' ▲') : '';
    head.append(el('th', {
      text: name + mark,
      onclick: () => {
        if (state.sort === name) state.desc = !state.desc;
        else { state.sort = name; state.desc = false; }
        renderTable(state);
      },
    }));
  }
  const body = [head];
  for (const r of rows.slice(state.page * PAGE_ROWS, (state.page + 1) * PAGE_ROWS)) {
    const tr = el('tr');
    for (const [i, col] of cols.entries()) {
      const v = value(col, r);
      let cell;
      if (names[i] === 'sample_id') {
        cell = el('td', {}, el('a', { href: 'garment.html#' + encodeURIComponent(v), text: v }));
      } else if (names[i] === 'thumbnail') {
        cell = el('td', {}, v === null ? '' : el('a', { href: 'garment.html#' + encodeURIComponent(value(0, r)) },
          el('img', { src: v, alt: value(0, r), loading: 'eager' })));
      } else {
        cell = el('td', { class: isNumeric(col) ? 'num' : '', text: shown(v) });
      }
      tr.append(cell);
    }
    body.push(tr);
  }
  table.replaceChildren(...body);
  const pager = document.getElementById('pager');
  pager.replaceChildren();
  if (pages > 1) {
    const go = (p) => { state.page = p; renderTable(state); };
    pager.append(el('button', { text: '◀', onclick: () => go(Math.max(0, state.page - 1)) }),
      ' page ' + (state.page + 1) + ' of ' + pages + ' ',
      el('button', { text: '▶', onclick: () => go(Math.min(pages - 1, state.page + 1)) }));
  }
  writeHash(state);
  return { rows, images: whenImagesLoaded(table) };
}

async function listPage() {
  const m = GG.manifest;
  const state = parseHash();
  const unknown = state.filters.filter((f) => colIndex(f.col) < 0).map((f) => f.col);
  if (unknown.length) {
    document.getElementById('count').textContent = 'no such column: ' + unknown.join(', ');
    document.body.dataset.error = 'no such column';
  }
  state.filters = state.filters.filter((f) => colIndex(f.col) >= 0);
  const needed = new Set(m.list.concat(CHART_COLUMNS, state.filters.map((f) => f.col))
    .map(colIndex).filter((i) => i >= 0));
  await Promise.all([...needed].map(loadColumn));
  defaultFilters(state, m.list);
  // the charts follow the filtered set: redrawn when a filter changes, not on a sort or a page
  const rerender = () => drawCharts(renderTable(state).rows);
  renderFilters(state, rerender);
  const first = renderTable(state);
  drawCharts(first.rows);
  await first.images;
  document.body.dataset.readyMs = Math.round(performance.now());
  document.body.dataset.ready = '1';
}

// --- charts of the filtered set (uPlot) --------------------------------------------------------

// what `stats --plot` draws, over the garments the filters leave; a measurement once per body
const CHARTS = [
  { kind: 'bars', title: 'garments by garment type', col: 'patterns.garment_type' },
  { kind: 'share', title: 'qc: accepted (%) by garment type', col: 'patterns.garment_type', of: 'qc.accepted' },
  { kind: 'bars', title: 'qc: rejections by reason (the first failed check)', col: 'qc.reason', skipNone: true },
  { kind: 'hist', title: 'drape wall time', col: 'drapes.time_s', unit: 's' },
  { kind: 'hist', title: 'drape frames', col: 'drapes.frames', unit: 'frames' },
  { kind: 'hist', title: 'body height', col: 'measurements.height', unit: 'cm', perBody: true },
  { kind: 'hist', title: 'bust', col: 'measurements.bust', unit: 'cm', perBody: true },
  { kind: 'hist', title: 'waist', col: 'measurements.waist', unit: 'cm', perBody: true },
  { kind: 'hist', title: 'hips', col: 'measurements.hips', unit: 'cm', perBody: true },
];

// the columns the charts read, loaded with the table's
const CHART_COLUMNS = ['body_sample'].concat(CHARTS.flatMap((c) => (c.of ? [c.col, c.of] : [c.col])));

const BAR = { fill: 'rgba(58,108,166,0.85)', stroke: 'rgb(58,108,166)' };

function zeroBased(u, min, max) {
  return [0, Math.max(1, max) * 1.1];
}

// ticks of whole counts
const COUNT_INCRS = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 1e4, 2e4, 5e4, 1e5, 2e5, 5e5];

function barChart(box, title, labels, values, ylabel) {
  const xs = labels.map((_, i) => i);
  const long = labels.some((l) => l.length > 9);
  return new uPlot({
    title, width: 520, height: long ? 340 : 290,
    legend: { show: false }, cursor: { show: false },
    scales: { x: { time: false, range: [-0.5, labels.length - 0.5] }, y: { range: zeroBased } },
    axes: [
      { splits: () => xs, values: () => labels, rotate: long ? -35 : 0, size: long ? 110 : 40 },
      ylabel === '%' ? { label: ylabel, size: 60 } : { label: ylabel, size: 60, incrs: COUNT_INCRS },
    ],
    series: [{}, Object.assign({ paths: uPlot.paths.bars({ size: [0.7, 90] }), points: { show: false } }, BAR)],
  }, [xs, values], box);
}

function histChart(box, title, values, unit) {
  const v = values.filter((x) => typeof x === 'number' && Number.isFinite(x));
  if (!v.length) return null;
  let lo = Math.min(...v);
  let hi = Math.max(...v);
  if (hi === lo) { lo -= 0.5; hi += 0.5; }
  const bins = 20;
  const w = (hi - lo) / bins;
  const counts = new Array(bins).fill(0);
  for (const x of v) counts[Math.min(bins - 1, Math.floor((x - lo) / w))] += 1;
  const centers = counts.map((_, i) => lo + (i + 0.5) * w);
  return new uPlot({
    title: title + ' (' + v.length + ')', width: 520, height: 290,
    legend: { show: false }, cursor: { show: false },
    scales: { x: { time: false, range: [lo, hi] }, y: { range: zeroBased } },
    axes: [{ label: unit }, { label: 'count', size: 60, incrs: COUNT_INCRS }],
    series: [{}, Object.assign({ paths: uPlot.paths.bars({ size: [1, Infinity], gap: 1 }), points: { show: false } }, BAR)],
  }, [centers, counts], box);
}

function drawCharts(rows) {
  const box = document.getElementById('charts');
  if (!box) return;
  (GG.charts || []).forEach((c) => c.destroy());
  GG.charts = [];
  box.replaceChildren();
  if (typeof uPlot === 'undefined') {
    box.textContent = 'uplot.js did not load: no charts';
    return;
  }
  const bodyCol = colIndex('body_sample');
  for (const spec of CHARTS) {
    const col = colIndex(spec.col);
    const of = spec.of ? colIndex(spec.of) : -1;
    if (col < 0 || (spec.of && of < 0)) continue;
    const cell = el('div', { class: 'chart' });
    let rs = rows;
    if (spec.perBody && bodyCol >= 0) {
      const seen = new Set();
      rs = rows.filter((r) => {
        const b = value(bodyCol, r);
        if (b === null || seen.has(b)) return false;
        seen.add(b);
        return true;
      });
    }
    let chart = null;
    if (spec.kind === 'hist') {
      chart = histChart(cell, spec.title, rs.map((r) => value(col, r)), spec.unit);
    } else {
      const groups = new Map();
      for (const r of rs) {
        const k = shown(value(col, r));
        if (spec.skipNone && k === NONE) continue;
        const g = groups.get(k) || { n: 0, yes: 0 };
        g.n += 1;
        if (of >= 0 && value(of, r) === true) g.yes += 1;
        groups.set(k, g);
      }
      const labels = [...groups.keys()].sort();
      if (labels.length) {
        const values = labels.map((k) => (spec.kind === 'share'
          ? Math.round((1000 * groups.get(k).yes) / groups.get(k).n) / 10 : groups.get(k).n));
        chart = barChart(cell, spec.title, labels, values, spec.kind === 'share' ? '%' : 'garments');
      }
    }
    if (chart) {
      GG.charts.push(chart);
      box.append(cell);
    }
  }
  document.body.dataset.charts = GG.charts.length;
}

// --- a garment's page --------------------------------------------------------------------------

const GROUPS = [
  ['qc', 'qc verdict'],
  ['drapes', 'drape'],
  ['patterns', 'design'],
  ['measurements', 'body measurements (cm, degrees)'],
  ['meshes', 'box mesh'],
  ['renders', 'renders'],
  ['points', 'point cloud'],
  ['garment', 'garment'],
];

function valuesTable(row, group) {
  const t = el('table', { class: 'values' });
  GG.manifest.columns.forEach((c, i) => {
    if (c.group !== group || c.name === 'thumbnail') return;
    const v = value(i, row);
    if (v === null && group === 'patterns' && c.name.startsWith('patterns.design.')) return;
    t.append(el('tr', {}, el('th', { text: c.name }), el('td', { 'data-col': c.name, text: shown(v) })));
  });
  return t;
}

function limitsTable() {
  const qc = GG.manifest.params.qc;
  if (!qc) return null;
  const t = el('table', { class: 'values' });
  for (const [k, v] of Object.entries(qc)) {
    t.append(el('tr', {}, el('th', { text: k }), el('td', { text: typeof v === 'object' ? JSON.stringify(v) : shown(v) })));
  }
  return el('details', {}, el('summary', { text: 'the qc limits it was judged by' }), t);
}

async function garmentPage() {
  const box = document.getElementById('garment');
  const id = decodeURIComponent(location.hash.slice(1));
  await loadColumn(0);
  let row = -1;
  for (let r = 0; r < GG.manifest.rows; r++) if (value(0, r) === id) { row = r; break; }
  if (row < 0) {
    box.textContent = 'no garment ' + JSON.stringify(id) + ' in this dataset';
    document.body.dataset.error = 'no such garment';
    document.body.dataset.ready = '1';
    return;
  }
  const k = Math.floor(row / GG.manifest.chunk_rows);
  await Promise.all(GG.manifest.columns.map((c, i) => loadChunk(i, k)));
  const get = (name) => { const i = colIndex(name); return i < 0 ? null : value(i, row); };
  document.title = id + ' — garmentgen';
  const parts = [el('h1', { text: id })];
  const accepted = get('qc.accepted');
  const verdict = accepted === null ? 'no qc verdict yet'
    : accepted ? 'accepted' : 'rejected: ' + (get('qc.reasons') || get('qc.reason') || NONE);
  parts.push(el('p', { class: accepted ? 'ok' : 'bad', id: 'verdict', text: verdict }));
  const failed = String(get('qc.reasons') || '').split(',').filter((x) => x);
  if (failed.length) {
    const list = el('ul', { id: 'failed-checks' });
    const limits = GG.manifest.params.qc || {};
    for (const reason of failed) {
      const check = (GG.manifest.checks || []).find((c) => c.reason === reason);
      const item = el('li', {}, el('b', { text: reason }));
      if (check) {
        item.append(': ' + check.doc + ' — ', el('code', { text: check.column }), ' = ' + shown(get(check.column)));
        if (check.limit) item.append(', ', el('code', { text: check.limit }), ' = ' + shown(limits[check.limit]));
      }
      list.append(item);
    }
    parts.push(el('p', { text: 'failed checks:' }), list);
  } else if (get('qc.detail')) {
    parts.push(el('p', { id: 'detail', text: get('qc.detail') }));
  }
  const other = get('other_body_garment');
  if (other) {
    parts.push(el('p', {}, 'the same design on its other body: ',
      el('a', { id: 'other-body', href: 'garment.html#' + encodeURIComponent(other), text: other })));
  }
  const figures = el('div', { class: 'figures' });
  for (const f of String(get('renders.images') || '').split(',').filter((x) => x)) {
    figures.append(el('figure', {}, el('img', { src: fileUrl(f), alt: f }), el('figcaption', { text: f.split('/').pop() })));
  }
  if (get('pattern_svg')) {
    figures.append(el('figure', {}, el('img', { class: 'pattern', src: fileUrl(get('pattern_svg')), alt: 'pattern' }),
      el('figcaption', { text: 'flat pattern' })));
  }
  parts.push(figures);
  for (const [group, title] of GROUPS) {
    if (!GG.manifest.columns.some((c) => c.group === group)) continue;
    const section = el('section', { id: 'group-' + group }, el('h2', { text: title }), valuesTable(row, group));
    if (group === 'qc') section.append(limitsTable());
    parts.push(section);
  }
  const files = String(get('files') || '').split(',').filter((x) => x);
  if (files.length) {
    const list = el('ul');
    for (const f of files) list.append(el('li', {}, el('a', { href: fileUrl(f), text: f })));
    parts.push(el('section', { id: 'files' }, el('h2', { text: 'files' }), list));
  }
  box.replaceChildren(...parts);
  await whenImagesLoaded(box);
  document.body.dataset.ready = '1';
}

GG.start = () => {
  if (!GG.manifest) {
    document.body.append('data/manifest.js did not load: run `garmentgen browse` again');
    document.body.dataset.error = 'no manifest';
    return;
  }
  const page = document.body.dataset.page === 'garment' ? garmentPage : listPage;
  page().catch((e) => {
    document.body.append(el('p', { class: 'bad', text: String(e) }));
    document.body.dataset.error = String(e);
  });
  if (document.body.dataset.page === 'garment') {
    window.addEventListener('hashchange', () => location.reload());
  }
};
