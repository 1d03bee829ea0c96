// Figures for docs/viewer.md "Large runs": loads exported runs in headless chromium (as the
// tests do) and prints what the page measured with performance.now(): fetch (manifest, time,
// series, URDFs), build (scene, charts with their decimation, first frame), total; then frames
// per second while playing, and the mean time of a seek (pose + arrows + cursors + render).
// A scripted measurement, not a test: the figures depend on the machine.
// Usage: node measure-load.mjs DIST EXPORT_DIR [EXPORT_DIR2] [--loads N] [--play-ms MS] [--speed X]
import { openPage, serveRuns } from './headless.mjs';

const argv = process.argv.slice(2);
const opt = (name, dflt) => { const i = argv.indexOf(name); return i < 0 ? dflt : Number(argv[i + 1]); };
const positional = argv.filter((a, i) => !a.startsWith('--') && !(i > 0 && argv[i - 1].startsWith('--')));
const [dist, ...runs] = positional;
const loads = opt('--loads', 3);
const playMs = opt('--play-ms', 5000);
const speed = opt('--speed', 20);
const server = await serveRuns(dist, runs);
try {
  for (let k = 0; k < loads; ++k) {
    const { page, close } = await openPage(server.url);
    try {
      const f = await page.evaluate(() => ({ ...window.exoView.loadTimes, rows: window.exoView.manifest.rows,
        exported: window.exoView.manifest.series.columns.length,
        points: window.exoView.plotPointCounts().exo_q.points, buckets: window.exoView.buckets }));
      console.log(`load ${k + 1}: ${f.rows} rows, ${f.columns} of ${f.exported} columns, ${(f.bytes / 1e6).toFixed(1)} MB fetched: fetch ${f.fetch_ms.toFixed(0)} ms, ` +
        `build ${f.build_ms.toFixed(0)} ms, total ${f.total_ms.toFixed(0)} ms; ${f.points} points per chart (${f.buckets} buckets)`);
      if (k === loads - 1) {
        const play = await page.evaluate((ms, x) => window.exoView.measurePlayback(ms, x), playMs, speed);
        console.log(`playback at ${speed}x for ${playMs} ms: ${play.frames} frames, ${play.fps.toFixed(1)} frames/s`);
        const seek = await page.evaluate(() => {
          const m = window.exoView.manifest;
          const t0 = performance.now();
          for (let i = 0; i < 200; ++i) window.exoView.seek(m.t_first_s + ((i * 7919) % 200) / 200 * (m.t_last_s - m.t_first_s));
          return (performance.now() - t0) / 200;
        });
        console.log(`seek (pose, arrows, cursors, render): ${seek.toFixed(2)} ms each, mean of 200`);
      }
    } finally {
      await close();
    }
  }
} finally {
  server.stop();
}
