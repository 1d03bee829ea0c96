// What the time series below the 3D view show: one chart per entry, each series a column of
// the exported run (viewer/export/exo_view_export.py) times `scale` (rad -> deg for angles).
// Series whose column the run lacks are left out.
const J = ['SC1', 'SC2', 'SH1', 'SH2', 'EL1', 'EL2', 'WR1', 'WR2', 'WR3'];
const CUFFS = ['UA', 'FA', 'HA'];
const JOINT_COLOURS = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f', '#bcbd22'];
const CUFF_COLOURS = { UA: '#d62728', FA: '#1f77b4', HA: '#2ca02c' };
const DEG = 180 / Math.PI;

export function plotSpecs(run) {
  const armJoints = run.manifest.joints.arm;
  return [
    {
      id: 'exo_q', title: 'Exoskeleton joint angles (ground truth)', unit: 'deg',
      series: J.map((j, k) => ({ column: `exo_q_${j}`, label: j, colour: JOINT_COLOURS[k], scale: DEG })),
    },
    {
      id: 'arm_q', title: 'Arm joint angles (ground truth; dashed: reference)', unit: 'deg',
      series: [
        ...armJoints.map((j, k) => ({ column: `arm_q_${j}`, label: j, colour: JOINT_COLOURS[k], scale: DEG })),
        ...armJoints.map((j, k) => ({ column: `ref_q_${j}`, label: `ref ${j}`, colour: JOINT_COLOURS[k], scale: DEG, dash: [4, 3], show: false })),
      ],
    },
    {
      id: 'torque', title: 'Joint torques: commanded by the law (solid), applied by the motors (dashed)', unit: 'N m',
      series: [
        ...J.map((j, k) => ({ column: `ctl_tau_cmd_${j}`, label: `cmd ${j}`, colour: JOINT_COLOURS[k], scale: 1 })),
        ...J.map((j, k) => ({ column: `exo_tau_${j}`, label: `motor ${j}`, colour: JOINT_COLOURS[k], scale: 1, dash: [4, 3] })),
      ],
    },
    {
      id: 'force', title: 'Cuff forces |F|: as the controller saw them (solid), true at the sensor (dashed), true strap (dotted)', unit: 'N',
      series: CUFFS.flatMap((c) => [
        { column: `ctl_w_${c}_f`, label: `${c} controller`, colour: CUFF_COLOURS[c], scale: 1 },
        { column: `ft_${c}_f`, label: `${c} sensor truth`, colour: CUFF_COLOURS[c], scale: 1, dash: [6, 3] },
        { column: `strap_${c}_f`, label: `${c} strap truth`, colour: CUFF_COLOURS[c], scale: 1, dash: [1, 3] },
      ]),
    },
    {
      id: 'supervisor', title: `Supervisor state (${run.manifest.states.map((s, i) => `${i} ${s}`).join(', ')}) and signals (0 taring, 1 ready, 2 refused)`, unit: '',
      series: [
        { column: 'ctl_state', label: 'state', colour: '#444', scale: 1, stepped: true },
        { column: 'ctl_signals', label: 'signals', colour: '#e377c2', scale: 1, stepped: true },
      ],
    },
  ].map((chart) => ({ ...chart, series: chart.series.filter((s) => run.has(s.column)) }));
}
