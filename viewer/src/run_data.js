// One exported run (viewer/export/exo_view_export.py): manifest, time axis and columns.
// time.f64 holds the ground truth's t_s [s]; series.f32 every column, column after column, on
// the same rows. Arrays are views on the fetched buffers: nothing is parsed or copied.

async function fetchOk(url, kind) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: HTTP ${response.status} (${kind})`);
  return response;
}

export async function loadRun(baseUrl) {
  const base = baseUrl.endsWith('/') ? baseUrl : `${baseUrl}/`;
  const manifest = await (await fetchOk(`${base}manifest.json`, 'manifest')).json();
  if (manifest.format !== 'exo-view run 1') {
    throw new Error(`${base}manifest.json: format '${manifest.format}', expected 'exo-view run 1'`);
  }
  const [timeBuf, seriesBuf, exoUrdf, armUrdf] = await Promise.all([
    fetchOk(base + manifest.time.file, 'time').then((r) => r.arrayBuffer()),
    fetchOk(base + manifest.series.file, 'series').then((r) => r.arrayBuffer()),
    fetchOk(base + manifest.urdf.exoskeleton, 'URDF').then((r) => r.text()),
    fetchOk(base + manifest.urdf.arm, 'URDF').then((r) => r.text()),
  ]);
  const rows = manifest.rows;
  const names = manifest.series.columns;
  if (timeBuf.byteLength !== rows * 8 || seriesBuf.byteLength !== rows * names.length * 4) {
    throw new Error(`${base}: binary sizes do not match the manifest's ${rows} rows`);
  }
  const time = new Float64Array(timeBuf);
  const columns = new Map();
  names.forEach((name, i) => columns.set(name, new Float32Array(seriesBuf, i * rows * 4, rows)));
  return new Run(base, manifest, time, columns, exoUrdf, armUrdf);
}

export class Run {
  constructor(base, manifest, time, columns, exoUrdf, armUrdf) {
    this.base = base;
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
