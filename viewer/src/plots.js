// The time series: one uPlot chart per plot_spec entry, all on the ground truth's time [s],
// decimated to `buckets` min/max pairs of the visible range (decimate.js; re-done on zoom: drag
// to zoom, double-click for the whole run), a cursor line at the 3D view's time, a click seeks.
// A ghost run's series are overlaid (thinner, translucent), resampled to the main run's rows by
// nearest time.
import uPlot from 'uplot';
import { decimate } from './decimate.js';
import { plotSpecs } from './plot_spec.js';

function scaled(column, scale) {
  if (scale === 1) return column;
  const out = new Float32Array(column.length);
  for (let i = 0; i < column.length; ++i) out[i] = column[i] * scale;
  return out;
}

// The ghost's column on the main run's rows (nearest ghost row in time; NaN outside the ghost).
function resampled(main, ghost, column) {
  const out = new Float32Array(main.rows).fill(NaN);
  const g = ghost.column(column);
  const last = ghost.time[ghost.rows - 1];
  for (let i = 0; i < main.rows; ++i) {
    const t = main.time[i];
    if (t < ghost.time[0] || t > last) continue;
    out[i] = g[ghost.rowAt(t)];
  }
  return out;
}

function rgba(hex, alpha) {
  const n = parseInt(hex.slice(1), 16);
  return `rgba(${(n >> 16) & 255},${(n >> 8) & 255},${n & 255},${alpha})`;
}

class Chart {
  constructor(container, spec, main, ghost, buckets, onSeek) {
    this.spec = spec;
    this.main = main;
    this.buckets = buckets;
    this.series = spec.series.map((s) => ({ ...s, data: scaled(main.column(s.column), s.scale), ghost: false }));
    if (ghost) {
      for (const s of spec.series) {
        if (!ghost.has(s.column)) continue;
        this.series.push({ ...s, label: `${s.label} (${ghost.manifest.method})`, ghost: true,
          data: scaled(resampled(main, ghost, s.column), s.scale) });
      }
    }
    const box = document.createElement('div');
    box.className = 'chart';
    container.appendChild(box);
    this.box = box;
    const width = Math.max(300, container.clientWidth - 16);
    const opts = {
      title: spec.title, width, height: 190,
      scales: { x: { time: false } },
      axes: [{ label: 't [s]' }, { label: spec.unit, size: 55 }],
      cursor: { drag: { x: true, y: false }, bind: { dblclick: () => () => { this.showAll(); return null; } } },
      legend: { live: false },
      series: [{ label: 't [s]' }, ...this.series.map((s) => ({
        label: s.label, stroke: s.ghost ? rgba(s.colour, 0.45) : s.colour,
        width: s.ghost ? 1 : 1.5, dash: s.dash, show: s.show !== false,
        paths: s.stepped ? uPlot.paths.stepped({ align: 1 }) : undefined,
        spanGaps: false,
      }))],
      hooks: { setSelect: [(u) => this.zoomToSelection(u)] },
    };
    this.range = [0, main.rows];
    this.plot = new uPlot(opts, this.data(), box);
    // The legend lists the main run's series only (a click there toggles a series); the ghost's
    // follow their main series' visibility.
    const rows = this.plot.root.querySelectorAll('.u-legend .u-series');
    const first = rows.length - this.series.length;  // 1 when the legend lists t too
    this.series.forEach((s, k) => { if (s.ghost && rows[k + first]) rows[k + first].style.display = 'none'; });
    box.addEventListener('click', () => this.followVisibility(), true);
    if (ghost) {
      const note = document.createElement('div');
      note.className = 'ghost-note';
      note.textContent = `thin, pale: ghost run ${ghost.manifest.method}`;
      box.appendChild(note);
    }
    this.cursor = document.createElement('div');
    this.cursor.className = 'time-cursor';
    this.plot.over.appendChild(this.cursor);
    this.plot.over.addEventListener('click', (e) => {
      if (this.plot.select.width > 2) return;
      onSeek(this.plot.posToVal(e.offsetX, 'x'));
    });
  }

  followVisibility() {
    setTimeout(() => {
      this.series.forEach((s, k) => {
        if (!s.ghost) return;
        const main = this.series.findIndex((m) => !m.ghost && m.column === s.column);
        const show = this.plot.series[main + 1].show;
        if (this.plot.series[k + 1].show !== show) this.plot.setSeries(k + 1, { show });
      });
    }, 0);
  }

  data() {
    const [i0, i1] = this.range;
    const d = decimate(this.main.time, this.series.map((s) => s.data), i0, i1, this.buckets);
    this.points = d.x.length;
    return [d.x, ...d.ys];
  }

  zoomToSelection(u) {
    if (u.select.width < 3) return;
    const t0 = u.posToVal(u.select.left, 'x');
    const t1 = u.posToVal(u.select.left + u.select.width, 'x');
    u.setSelect({ left: 0, width: 0, top: 0, height: 0 }, false);
    this.zoom(t0, t1);
  }

  // Shows the rows from t0 to t1 [s] (nearest rows, both included), decimated anew.
  zoom(t0, t1) {
    this.range = [this.main.rowAt(t0), Math.min(this.main.rows, this.main.rowAt(t1) + 1)];
    this.plot.setData(this.data());
  }

  showAll() {
    this.range = [0, this.main.rows];
    this.plot.setData(this.data());
  }

  setTime(t) {
    const x = this.plot.valToPos(t, 'x');
    this.cursor.style.display = Number.isFinite(x) && x >= 0 && x <= this.plot.over.clientWidth ? 'block' : 'none';
    this.cursor.style.left = `${x}px`;
  }
}

export class Plots {
  constructor(container, main, ghost, buckets, onSeek) {
    this.charts = plotSpecs(main).filter((s) => s.series.length > 0)
      .map((spec) => new Chart(container, spec, main, ghost, buckets, onSeek));
  }

  setTime(t) { for (const c of this.charts) c.setTime(t); }

  zoom(t0, t1) { for (const c of this.charts) c.zoom(t0, t1); }

  showAll() { for (const c of this.charts) c.showAll(); }

  // For the test API: per chart its points (x values) and series (main and ghost).
  pointCounts() {
    const out = {};
    for (const c of this.charts) {
      out[c.spec.id] = {
        points: c.points,
        series: c.series.filter((s) => !s.ghost).map((s) => s.column),
        ghostSeries: c.series.filter((s) => s.ghost).map((s) => s.column),
        seriesLengths: c.plot.data.slice(1).map((d) => d.length),
        range: [...c.range],
      };
    }
    return out;
  }

  // For the test API: one series' plotted values (what uPlot holds), main or ghost.
  seriesData(chartId, column, ghost = false) {
    const c = this.charts.find((x) => x.spec.id === chartId);
    if (!c) return null;
    const k = c.series.findIndex((s) => s.column === column && s.ghost === ghost);
    return k < 0 ? null : { x: Array.from(c.plot.data[0]), y: Array.from(c.plot.data[k + 1]) };
  }
}
