// The columns the page fetches of an export: what the 3D view draws (bodies, target pose, strap
// arrows, hand reference; the timeline's task time) and what the charts plot (plot_spec.js).
// The export has more (docs/viewer.md "Data path"); they stay on disk until something shows them.
import { plotSpecs } from './plot_spec.js';

const WRENCH_AXES = ['fx', 'fy', 'fz', 'tx', 'ty', 'tz'];

export function columnsUsed(manifest) {
  const all = new Set(manifest.series.columns);
  const used = new Set(['task_t_s', 'ref_p_x', 'ref_p_y', 'ref_p_z', 'hand_p_x', 'hand_p_y', 'hand_p_z']);
  for (const j of manifest.joints.exoskeleton) used.add(`exo_q_${j}`);
  for (const j of manifest.joints.arm) { used.add(`arm_q_${j}`); used.add(`ref_q_${j}`); }
  for (const c of Object.keys(manifest.cuffs)) for (const a of WRENCH_AXES) used.add(`strap_${c}_${a}`);
  const catalogue = { manifest, has: (n) => all.has(n) };
  for (const chart of plotSpecs(catalogue)) for (const s of chart.series) used.add(s.column);
  return new Set([...used].filter((n) => all.has(n)));
}
