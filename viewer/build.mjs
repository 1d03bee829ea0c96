// Bundles exo-view into one folder that works offline: OUT/index.html, exo-view.js (three,
// urdf-loader, uPlot and src/ bundled by esbuild), exo-view.css. OUT is the first argument
// (CMake passes BUILD/viewer/dist), default viewer/dist.
import { build } from 'esbuild';
import { copyFileSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const out = resolve(process.argv[2] || join(here, 'dist'));
mkdirSync(out, { recursive: true });
await build({
  entryPoints: { 'exo-view': join(here, 'src/main.js') },
  bundle: true,
  format: 'iife',
  target: 'es2020',
  minify: true,
  sourcemap: true,
  outdir: out,
  logLevel: 'warning',
});
copyFileSync(join(here, 'src/index.html'), join(out, 'index.html'));
// main.js imports uPlot's CSS: esbuild writes it as exo-view.css; the page's own style follows.
writeFileSync(join(out, 'exo-view.css'),
  `${readFileSync(join(out, 'exo-view.css'), 'utf8')}\n${readFileSync(join(here, 'src/style.css'), 'utf8')}`);
console.log(`exo-view: built ${out}`);
