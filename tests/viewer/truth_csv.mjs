// An independent reader of exo-sim's ground truth and exo-controller's signal log for the
// viewer tests: `#` comments, a header, comma-separated rows (docs/simulator.md, controller.md).
import { readFileSync } from 'node:fs';

export function readRunCsv(path) {
  const lines = readFileSync(path, 'utf8').split('\n').filter((l) => l && !l.startsWith('#'));
  const header = lines[0].split(',');
  const rows = lines.slice(1).map((l) => l.split(','));
  const index = new Map(header.map((n, i) => [n, i]));
  return {
    header,
    rows,
    has: (name) => index.has(name),
    number: (row, name) => Number(rows[row][index.get(name)]),
    text: (row, name) => rows[row][index.get(name)],
    column: (name) => rows.map((r) => Number(r[index.get(name)])),
  };
}
