// One exported run (viewer/export/exo_view_export.py): manifest, time axis and columns.
// time.f64 holds the ground truth's t_s [s]; columns/BLOCK.f32 the columns of one quantity on
// the same rows, column after column. Only the blocks holding a column the page uses are fetched
// (`wanted(manifest)` names those columns). Arrays are views
// on the fetched buffers: nothing is parsed or copied.

async function fetchOk(url, kind) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: HTTP ${response.status} (${kind})`);
  return response;
}

const FORMAT = 'exo-view run 3';

// wanted(manifest) -> the column names to fetch (main.js: the scene's and the charts').
export async function loadRun(baseUrl, wanted) {
  const base = baseUrl.endsWith('/') ? baseUrl : `${baseUrl}/`;
  const manifest = await (await fetchOk(`${base}manifest.json`, 'manifest')).json();
  if (manifest.format !== FORMAT) {
    throw new Error(`${base}manifest.json: format '${manifest.format}', expected '${FORMAT}' (export again: scripts/view)`);
  }
  const rows = manifest.rows;
  const used = wanted(manifest);
  const blocks = manifest.series.blocks.filter((b) => b.columns.some((n) => used.has(n)));
  const binary = (url, bytes) => fetchOk(url, 'columns').then((r) => r.arrayBuffer()).then((b) => {
    if (b.byteLength !== bytes) {
      throw new Error(`${url}: ${b.byteLength} bytes, expected ${bytes} (the manifest's ${rows} rows)`);
    }
    return b;
  });
  const [timeBuf, exoUrdf, armUrdf, ...buffers] = await Promise.all([
    binary(base + manifest.time.file, rows * 8),
    fetchOk(base + manifest.urdf.exoskeleton, 'URDF').then((r) => r.text()),
    fetchOk(base + manifest.urdf.arm, 'URDF').then((r) => r.text()),
    ...blocks.map((b) => binary(base + b.file, rows * 4 * b.columns.length)),
  ]);
  const columns = new Map();
  blocks.forEach((b, k) => b.columns.forEach((name, i) => {
    columns.set(name, new Float32Array(buffers[k], i * rows * 4, rows));
  }));
  const bytes = timeBuf.byteLength + buffers.reduce((n, b) => n + b.byteLength, 0);
  return new Run(base, manifest, new Float64Array(timeBuf), columns, exoUrdf, armUrdf, bytes);
}

export class Run {
  constructor(base, manifest, time, columns, exoUrdf, armUrdf, bytes) {
    this.base = base;
    this.bytes = bytes;  // fetched binary bytes
    this.manifest = manifest;
    this.time = time;  // [s]
    this.columns = columns;
    this.exoUrdf = exoUrdf;
    this.armUrdf = armUrdf;
  }

  get rows() { return this.manifest.rows; }
  get label() { return `${this.manifest.method} (${this.manifest.scenario})`; }

  has(name) { return this.columns.has(name); }

  column(name) {
    const c = this.columns.get(name);
    if (!c) throw new Error(`${this.base}: no column '${name}'`);
    return c;
  }

  value(name, row) { return this.columns.has(name) ? this.columns.get(name)[row] : NaN; }

  // The row whose t_s is nearest to t [s] (binary search; rows are in time order).
  rowAt(t) {
    const x = this.time;
    let lo = 0;
    let hi = x.length - 1;
    if (t <= x[0]) return 0;
    if (t >= x[hi]) return hi;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (x[mid] <= t) lo = mid; else hi = mid;
    }
    return t - x[lo] <= x[hi] - t ? lo : hi;
  }
}
