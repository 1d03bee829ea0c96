// exo-view: a recorded exohil run in 3D with its signals (docs/viewer.md).
// URL parameters: run=URL of an exported run (default runs/0/), ghost=URL of a second run drawn
// translucent and overlaid on the plots (optional), ghost_offset=M to draw the ghost M metres
// to the subject's right instead of in the same place (-y, world frame), buckets=N min/max
// pairs per plot (default: the chart's width in pixels), t=seconds to start at.
import 'uplot/dist/uPlot.min.css';
import { loadRun } from './run_data.js';
import { columnsUsed } from './columns_used.js';
import { RunBodies } from './bodies.js';
import { WrenchArrows } from './wrench_arrows.js';
import { TaskReference } from './task_reference.js';
import { SceneView } from './scene_view.js';
import { Plots } from './plots.js';
import { Timeline } from './timeline.js';
import { installTestApi } from './test_api.js';

function describe(run) {
  const m = run.manifest;
  return `${m.method} on ${m.scenario}, subject ${m.subject}: ${m.rows} rows, ` +
    `${m.t_first_s.toFixed(2)}..${m.t_last_s.toFixed(2)} s`;
}

async function start() {
  const params = new URLSearchParams(window.location.search);
  const t0 = performance.now();
  const [main, ghost] = await Promise.all([
    loadRun(params.get('run') || 'runs/0/', columnsUsed),
    params.get('ghost') ? loadRun(params.get('ghost'), columnsUsed) : Promise.resolve(null),
  ]);
  const tFetched = performance.now();

  document.querySelector('#title').textContent = describe(main) +
    (ghost ? `  |  ghost: ${describe(ghost)}` : '');
  const view = new SceneView(document.querySelector('#scene'));
  const bodies = new RunBodies(main);
  const arrows = new WrenchArrows(main, bodies);
  const reference = new TaskReference(main);
  view.add(bodies.group); view.add(arrows.group); view.add(reference.group);
  let ghostBodies = null; let ghostArrows = null;
  if (ghost) {
    ghostBodies = new RunBodies(ghost, { ghost: true, withTarget: false });
    const offset = Number(params.get('ghost_offset') || 0);  // [m]
    ghostBodies.group.position.y = -offset;
    if (offset > 0) view.widenForGhost(offset);
    ghostArrows = new WrenchArrows(ghost, ghostBodies, { ghost: true });
    view.add(ghostBodies.group); view.add(ghostArrows.group);
  }
  const buckets = Number(params.get('buckets')) ||
    Math.max(100, Math.round(document.querySelector('#plots').clientWidth - 80));
  let timeline = null;
  const plots = new Plots(document.querySelector('#plots'), main, ghost, buckets, (t) => timeline.set(t));
  const state = { t: main.time[0], row: 0, ghostRow: 0 };
  const onTime = (t, row) => {
    state.t = t; state.row = row;
    bodies.setRow(row); arrows.setRow(row); reference.setRow(row);
    if (ghost) {
      state.ghostRow = ghost.rowAt(t);
      ghostBodies.setRow(state.ghostRow); ghostArrows.setRow(state.ghostRow);
    }
    plots.setTime(t);
    view.render();
  };
  timeline = new Timeline(document.querySelector('#timeline'), main, main.manifest.events, onTime);
  timeline.set(params.has('t') ? Number(params.get('t')) : main.time[0]);
  const tReady = performance.now();
  installTestApi({ main, ghost, bodies, ghostBodies, arrows, ghostArrows, reference, plots, timeline, view, state, buckets,
    loadTimes: { fetch_ms: tFetched - t0, build_ms: tReady - tFetched, total_ms: tReady - t0,
      bytes: main.bytes + (ghost ? ghost.bytes : 0), columns: main.columns.size } });
}

start().catch((e) => {
  document.querySelector('#title').textContent = `exo-view: ${e.message}`;
  window.exoView = { ready: false, error: String(e.message || e) };
  console.error(e);
});
