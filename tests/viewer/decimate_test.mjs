// decimate.js (node's test runner): point counts, bucket bounds, extremes kept, order kept.
import assert from 'node:assert/strict';
import test from 'node:test';
import { decimate, decimatedLength } from '../../viewer/src/decimate.js';

const ramp = (n) => Float64Array.from({ length: n }, (_, i) => i * 0.0125);

test('few rows are returned as they are', () => {
  const t = ramp(100);
  const y = Float32Array.from(t, (v) => Math.sin(v));
  const d = decimate(t, [y], 0, 100, 50);
  assert.equal(d.x.length, 100);
  assert.equal(decimatedLength(100, 50), 100);
  assert.deepEqual(d.ys[0], Array.from(y));
});

test('many rows give two points per bucket, at the bucket bounds', () => {
  const n = 96000; const buckets = 1000;
  const t = ramp(n);
  const y = Float32Array.from(t, (v) => Math.sin(3 * v));
  const d = decimate(t, [y], 0, n, buckets);
  assert.equal(d.x.length, 2 * buckets);
  assert.equal(decimatedLength(n, buckets), 2 * buckets);
  assert.equal(d.x[0], t[0]);
  assert.equal(d.x[d.x.length - 1], t[n - 1]);
  for (let i = 1; i < d.x.length; ++i) assert.ok(d.x[i] >= d.x[i - 1], 'x ascending');
});

test('a one-row spike survives and min/max keep their order', () => {
  const n = 10000; const t = ramp(n);
  const y = new Float32Array(n);
  y[4321] = 50; y[4330] = -20;  // max first, then min, in one bucket of 100 rows
  const d = decimate(t, [y], 0, n, 100);
  assert.equal(Math.max(...d.ys[0]), 50);
  assert.equal(Math.min(...d.ys[0]), -20);
  const b = 43;  // rows 4300..4399
  assert.deepEqual([d.ys[0][2 * b], d.ys[0][2 * b + 1]], [50, -20]);
});

test('NaN rows become gaps (null), a bucket of NaN only is a gap', () => {
  const n = 1000; const t = ramp(n);
  const y = new Float32Array(n).fill(NaN);
  y[999] = 1;
  const d = decimate(t, [y], 0, n, 10);
  assert.equal(d.ys[0][0], null);
  assert.equal(d.ys[0][19], 1);
});

test('a sub-range decimates only its rows', () => {
  const n = 5000; const t = ramp(n);
  const y = Float32Array.from(t, (_, i) => i);
  const d = decimate(t, [y], 1000, 2000, 100);
  assert.equal(d.x.length, 200);
  assert.equal(d.ys[0][0], 1000);
  assert.equal(d.ys[0][199], 1999);
});
