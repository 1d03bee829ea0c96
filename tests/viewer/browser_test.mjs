// exo-view in a real headless browser (Debian's chromium through puppeteer-core): exports a
// recorded run (tests/viewer/fixtures), serves it, loads the page and checks the scene and the
// plots against the run's own CSV files, read independently here (truth_csv.mjs):
//  - scrubbed to a row's time, the scene's joint angles (read back from the scene graph's
//    quaternions) equal that row's exo_q_* / arm_q_*, the target pose its ref_q_*;
//  - three strap arrows at the cuffs, force and torque lengths = |F| x 0.02 m/N and
//    |T| x 0.5 m/(N m) of that row's strap_<S>_* columns, labels with the values;
//  - each chart holds min(rows, 2 x buckets) points and every series that many values; the
//    decimated curve keeps the column's extremes;
//  - the timeline has a mark per event, among them the supervisor's first state;
//  - a screenshot is not blank (colours and non-background pixels counted), written to --out;
//  - with --ghost: the ghost's meshes are translucent, posed at the ghost run's truth at the
//    scrubbed time, and every chart carries the ghost's series beside the main ones.
// Usage: node browser_test.mjs --dist DIR --work DIR --out DIR --run FIXTURE [--ghost FIXTURE]
//        [--shot NAME]   (env EXO_MAKE_ARM: exo-make-arm for the export)
import { execFileSync } from 'node:child_process';
import { mkdirSync, writeFileSync } from 'node:fs';
import { basename, dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { openPage, pngColourStats, serveRuns } from '../../viewer/tools/headless.mjs';
import { readRunCsv } from './truth_csv.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const repo = join(here, '..', '..');
const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, i, all) => {
  if (a.startsWith('--')) acc.push([a.slice(2), all[i + 1]]);
  return acc;
}, []));
const FORCE_SCALE = 0.02;   // m/N, docs/viewer.md
const TORQUE_SCALE = 0.5;   // m/(N m), docs/viewer.md
const DEG = 180 / Math.PI;
const BUCKETS = Number(args.buckets || 120);

let passed = 0; let failed = 0;
function check(ok, what) {
  if (ok) { passed += 1; } else { failed += 1; console.log(`FAIL: ${what}`); }
}
const near = (a, b, tol) => Number.isFinite(a) && Number.isFinite(b) && Math.abs(a - b) <= tol;

function exportRun(fixture) {
  const out = join(args.work, basename(fixture));
  execFileSync('/usr/bin/python3', [join(repo, 'viewer/export/exo_view_export.py'), fixture, out],
    { stdio: 'inherit' });
  return out;
}

const runs = [args.run, args.ghost].filter(Boolean);
mkdirSync(args.work, { recursive: true });
mkdirSync(args.out, { recursive: true });
const exported = runs.map(exportRun);
const truth = runs.map((r) => readRunCsv(join(r, 'truth.csv')));
const server = await serveRuns(args.dist, exported, `&buckets=${BUCKETS}`);
const { page, errors, close } = await openPage(server.url);
try {
  const t = truth[0];
  const rows = t.rows.length;
  const manifest = await page.evaluate(() => window.exoView.manifest);
  check(manifest.rows === rows, `manifest rows ${manifest.rows} = truth rows ${rows}`);

  // Scrub by its time to a row in the task, 80 % through the rows the controller closed (after
  // them exo-sim runs on without a master).
  const controlled = t.rows.filter((_, i) => t.number(i, 'cycles_since_sync') === 0).length;
  const row = Math.floor(controlled * 0.8);
  const tRow = t.number(row, 't_s');
  const at = await page.evaluate((x) => window.exoView.seek(x), tRow);
  check(at.row === row, `seek(${tRow}) shows row ${at.row}, expected ${row}`);
  const angles = await page.evaluate(() => window.exoView.jointAngles());
  const exoJoints = Object.keys(angles.exoskeleton);
  const armJoints = Object.keys(angles.arm);
  check(exoJoints.length === 9 && armJoints.length === 9, `9 + 9 joints in the scene (${exoJoints.length} + ${armJoints.length})`);
  for (const j of exoJoints) {
    check(near(angles.exoskeleton[j], t.number(row, `exo_q_${j}`), 2e-5),
      `exo ${j}: scene ${angles.exoskeleton[j]} = truth ${t.number(row, `exo_q_${j}`)}`);
  }
  for (const j of armJoints) {
    check(near(angles.arm[j], t.number(row, `arm_q_${j}`), 2e-5),
      `arm ${j}: scene ${angles.arm[j]} = truth ${t.number(row, `arm_q_${j}`)}`);
  }
  const target = await page.evaluate(() => window.exoView.targetAngles());
  for (const j of armJoints) {
    check(near(target[j], t.number(row, `ref_q_${j}`), 2e-5), `target pose ${j} = ref_q ${t.number(row, `ref_q_${j}`)}`);
  }

  // The task's reference: the hand path of the task rows, the markers at this row.
  const ref = await page.evaluate(() => window.exoView.reference());
  const pathRows = t.rows.filter((_, i) => Number.isFinite(t.number(i, 'ref_p_x')) && t.number(i, 't_s') >= 0 &&
    t.number(i, 'task_t_s') >= 0).length;
  check(ref.pathPoints === pathRows, `reference path ${ref.pathPoints} points = ${pathRows} task rows with ref_p`);
  if (Number.isFinite(t.number(row, 'ref_p_x'))) {
    check(['x', 'y', 'z'].every((a, k) => near(ref.reference[k], t.number(row, `ref_p_${a}`), 1e-6)),
      `reference marker at ref_p ${ref.reference}`);
    check(['x', 'y', 'z'].every((a, k) => near(ref.hand[k], t.number(row, `hand_p_${a}`), 1e-6)),
      `hand marker at hand_p ${ref.hand}`);
  } else {
    check(ref.reference === null, 'no reference marker where ref_p is nan');
  }

  // The strap arrows.
  const arrows = await page.evaluate(() => window.exoView.arrows());
  check(arrows.length === 3, `3 strap arrows (${arrows.length})`);
  for (const a of arrows) {
    const f = Math.hypot(...['fx', 'fy', 'fz'].map((k) => t.number(row, `strap_${a.cuff}_${k}`)));
    const tq = Math.hypot(...['tx', 'ty', 'tz'].map((k) => t.number(row, `strap_${a.cuff}_${k}`)));
    check(a.force_visible && near(a.force_length_m, f * FORCE_SCALE, 1e-6 + 1e-5 * f * FORCE_SCALE),
      `${a.cuff} force arrow ${a.force_length_m} m = |F| ${f} N x ${FORCE_SCALE}`);
    check(a.torque_visible && near(a.torque_length_m, tq * TORQUE_SCALE, 1e-6 + 1e-5 * tq * TORQUE_SCALE),
      `${a.cuff} torque arrow ${a.torque_length_m} m = |T| ${tq} N m x ${TORQUE_SCALE}`);
    check(a.label && a.label.includes(`${f.toFixed(1)} N`), `${a.cuff} label '${a.label}' says ${f.toFixed(1)} N`);
  }

  // The plots: decimated to BUCKETS min/max pairs.
  const counts = await page.evaluate(() => window.exoView.plotPointCounts());
  const expected = Math.min(rows, 2 * BUCKETS);
  const ids = Object.keys(counts);
  check(['exo_q', 'arm_q', 'torque', 'force', 'supervisor'].every((id) => ids.includes(id)), `charts ${ids}`);
  for (const id of ids) {
    const c = counts[id];
    check(c.points === expected, `${id}: ${c.points} points, expected min(${rows}, 2 x ${BUCKETS}) = ${expected}`);
    check(c.seriesLengths.every((n) => n === expected), `${id}: every series ${expected} values`);
  }
  check(counts.exo_q.series.length === 9 && counts.torque.series.length === 18 && counts.force.series.length === 9,
    `series per chart: exo_q ${counts.exo_q.series.length}, torque ${counts.torque.series.length}, force ${counts.force.series.length}`);
  const el2 = await page.evaluate(() => window.exoView.seriesData('exo_q', 'exo_q_EL2', false));
  const raw = t.column('exo_q_EL2').map((v) => v * DEG);
  const plotted = el2.y.filter((v) => v !== null);
  check(near(Math.max(...plotted), Math.max(...raw), 1e-3) && near(Math.min(...plotted), Math.min(...raw), 1e-3),
    `EL2 curve keeps the extremes: ${Math.min(...plotted)}..${Math.max(...plotted)} deg vs ${Math.min(...raw)}..${Math.max(...raw)}`);

  // A zoom re-decimates the visible rows: 100 rows (fewer than 2 x buckets) are drawn as they
  // are, at the truth's times; the whole run again afterwards.
  const zoomed = await page.evaluate((a, b) => window.exoView.zoom(a, b), t.number(100, 't_s'), t.number(199, 't_s'));
  check(zoomed.exo_q.points === 100 && zoomed.exo_q.range[0] === 100 && zoomed.exo_q.range[1] === 200,
    `zoom to rows 100..199: ${zoomed.exo_q.points} points, range ${zoomed.exo_q.range}`);
  const zx = (await page.evaluate(() => window.exoView.seriesData('exo_q', 'exo_q_EL2', false))).x;
  check(zx.length === 100 && zx.every((x, k) => near(x, t.number(100 + k, 't_s'), 1e-9)), 'zoomed x = the rows\' t_s');
  const whole = await page.evaluate(() => window.exoView.showAll());
  check(whole.exo_q.points === expected, `whole run again: ${whole.exo_q.points} points`);

  // The timeline's marks.
  const events = await page.evaluate(() => window.exoView.events());
  const marks = await page.$$eval('#timeline .mark', (m) => m.length);
  check(events.length >= 1 && marks === events.length, `${marks} timeline marks for ${events.length} events`);
  const signals = readRunCsv(join(args.run, 'signals.csv'));
  check(events.some((e) => e.kind === 'supervisor' && e.text.includes(signals.text(0, 'state'))),
    `an event for the supervisor's first state '${signals.text(0, 'state')}'`);

  if (args.ghost) {
    const g = truth[1];
    const ghostBodies = await page.evaluate(() => window.exoView.ghostOpacities());
    const opacities = [...ghostBodies.exoskeleton, ...ghostBodies.arm];
    check(ghostBodies.exoskeleton.length > 20 && ghostBodies.arm.length > 10 && opacities.every((o) => o < 1),
      `ghost meshes translucent (${opacities.length}, max opacity ${Math.max(...opacities)})`);
    const mainBodies = await page.evaluate(() => window.exoView.opacities());
    check(mainBodies.exoskeleton.every((o) => o === 1), 'the main run\'s exoskeleton opaque');
    const ghostAngles = await page.evaluate(() => window.exoView.ghostJointAngles());
    const times = g.column('t_s');
    let gRow = 0;
    for (let i = 0; i < times.length; ++i) if (Math.abs(times[i] - tRow) < Math.abs(times[gRow] - tRow)) gRow = i;
    const state = await page.evaluate(() => window.exoView.time());
    check(state.ghostRow === gRow, `ghost row ${state.ghostRow} = nearest in time ${gRow}`);
    for (const j of exoJoints) {
      check(near(ghostAngles.exoskeleton[j], g.number(gRow, `exo_q_${j}`), 2e-5), `ghost exo ${j} = ghost truth`);
    }
    for (const j of armJoints) {
      check(near(ghostAngles.arm[j], g.number(gRow, `arm_q_${j}`), 2e-5), `ghost arm ${j} = ghost truth`);
    }
    for (const id of ids) {
      const c = counts[id];
      check(c.ghostSeries.length === c.series.length && c.ghostSeries.every((s, k) => s === c.series[k]),
        `${id}: ghost series ${c.ghostSeries.length} beside ${c.series.length}`);
    }
    const ghostEl2 = await page.evaluate(() => window.exoView.seriesData('exo_q', 'exo_q_EL2', true));
    const differs = ghostEl2.y.length === el2.y.length && ghostEl2.y.some((v, k) => v !== el2.y[k]);
    check(differs, 'the ghost EL2 curve is the other run (differs from the main one)');
  }

  const shot = await page.screenshot({ type: 'png' });
  const name = args.shot || (args.ghost ? 'viewer-ghost.png' : 'viewer-run.png');
  writeFileSync(join(args.out, name), shot);
  const stats = await pngColourStats(page, shot);
  check(stats.colours > 200 && stats.unlike > 0.1 * stats.pixels,
    `screenshot ${name} not blank: ${stats.colours} colours, ${stats.unlike}/${stats.pixels} pixels unlike the background`);
  const canvas = await page.$('#scene canvas');
  const sceneShot = await canvas.screenshot({ type: 'png' });
  const sceneStats = await pngColourStats(page, sceneShot);
  check(sceneStats.colours > 50 && sceneStats.unlike > 0.02 * sceneStats.pixels,
    `3D view not blank: ${sceneStats.colours} colours, ${sceneStats.unlike}/${sceneStats.pixels} pixels unlike the background`);
  check(errors.length === 0, `no page errors (${errors.join('; ')})`);
} finally {
  await close();
  server.stop();
}
console.log(`viewer: ${passed} passed, ${failed} failed`);
process.exit(failed === 0 && passed > 0 ? 0 : 1);
