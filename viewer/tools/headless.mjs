// Headless Debian chromium for exo-view's tests and figures: serves exported runs with
// viewer/serve_run.py on a free loopback port and opens the page in chromium driven by
// puppeteer-core (which downloads no browser). The flags keep chromium off the network (this
// machine has none: without them it stalls on its background services) and give WebGL through
// SwiftShader (software; no GPU is needed).
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const viewer = join(dirname(fileURLToPath(import.meta.url)), '..');
const require = createRequire(join(viewer, 'package.json'));
const puppeteer = require('puppeteer-core');

export const CHROMIUM = process.env.EXO_CHROMIUM || '/usr/bin/chromium';
export const CHROMIUM_FLAGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
];

// Starts serve_run.py; resolves to { url, stop() } once it prints its address.
export function serveRuns(dist, exportDirs, query = '') {
  const args = [join(viewer, 'serve_run.py'), '--dist', dist, '--port', '0'];
  for (const d of exportDirs) args.push('--run', d);
  const child = spawn('/usr/bin/python3', args, { stdio: ['ignore', 'pipe', 'inherit'] });
  return new Promise((resolve, reject) => {
    let text = '';
    const timer = setTimeout(() => { child.kill(); reject(new Error('serve_run.py printed no address in 20 s')); }, 20000);
    child.on('exit', (code) => reject(new Error(`serve_run.py exited ${code} before serving`)));
    child.stdout.on('data', (chunk) => {
      text += chunk;
      const m = text.match(/exo-view: (http:\/\/\S+)/);
      if (!m) return;
      clearTimeout(timer);
      child.removeAllListeners('exit');
      resolve({ url: m[1] + query, stop: () => child.kill('SIGTERM') });
    });
  });
}

// Opens `url` in a fresh headless chromium; resolves to { browser, page, close() } when the
// page's window.exoView is ready (or rejects with the page's error).
export async function openPage(url, { width = 1600, height = 1000, timeoutMs = 60000 } = {}) {
  const profile = mkdtempSync(join(tmpdir(), 'exo-view-chromium-'));
  const browser = await puppeteer.launch({
    executablePath: CHROMIUM, headless: true,
    args: [...CHROMIUM_FLAGS, `--user-data-dir=${profile}`, `--window-size=${width},${height}`],
    defaultViewport: { width, height },
  });
  const close = async () => { await browser.close(); rmSync(profile, { recursive: true, force: true }); };
  try {
    const page = await browser.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    await page.goto(url, { waitUntil: 'load', timeout: timeoutMs });
    await page.waitForFunction('window.exoView !== undefined', { timeout: timeoutMs });
    const state = await page.evaluate(() => ({ ready: window.exoView.ready, error: window.exoView.error }));
    if (!state.ready) throw new Error(`exo-view did not start: ${state.error}; ${errors.join('; ')}`);
    return { browser, page, errors, close };
  } catch (e) {
    await close();
    throw e;
  }
}

// Counts the distinct colours and the pixels unlike the page background in a PNG (decoded by
// the browser itself): a blank or failed render has one or two colours.
export async function pngColourStats(page, png, background = [0xf4, 0xf5, 0xf7]) {
  return page.evaluate(async (b64, bg) => {
    const img = new Image();
    img.src = `data:image/png;base64,${b64}`;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width; c.height = img.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(img, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    const colours = new Set();
    let unlike = 0;
    for (let i = 0; i < d.length; i += 4) {
      colours.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
      if (Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) > 24) unlike += 1;
    }
    return { width: c.width, height: c.height, colours: colours.size, unlike, pixels: d.length / 4 };
  }, Buffer.from(png).toString('base64'), background);
}
