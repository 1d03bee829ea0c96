// Min/max decimation for the plots: rows [i0, i1) are cut into `buckets` equal buckets
// (bucket b = rows [i0 + floor(b n / B), i0 + floor((b + 1) n / B))), and each bucket gives two
// points, at its first and its last row's time, carrying every series' minimum and maximum in the
// order they occur in the bucket. A line through them covers every pixel column the raw data
// would, so peaks survive (the idea of M4, Jugel et al. 2014, with one x pair shared by all
// series). With n <= 2 B rows the rows are returned as they are. Points: min(n, 2 B).
// NaN becomes null (uPlot's gap).

export function decimatedLength(n, buckets) {
  return n <= 2 * buckets ? n : 2 * buckets;
}

export function decimate(time, series, i0, i1, buckets) {
  const n = i1 - i0;
  const count = decimatedLength(n, buckets);
  const x = new Float64Array(count);
  const ys = series.map(() => new Array(count));
  const clean = (v) => (Number.isNaN(v) ? null : v);
  if (n <= 2 * buckets) {
    for (let i = 0; i < n; ++i) x[i] = time[i0 + i];
    series.forEach((s, k) => { for (let i = 0; i < n; ++i) ys[k][i] = clean(s[i0 + i]); });
    return { x, ys };
  }
  for (let b = 0; b < buckets; ++b) {
    const a = i0 + Math.floor((b * n) / buckets);
    const e = i0 + Math.floor(((b + 1) * n) / buckets);
    x[2 * b] = time[a];
    x[2 * b + 1] = time[e - 1];
    series.forEach((s, k) => {
      let lo = Infinity; let hi = -Infinity; let iLo = -1; let iHi = -1;
      for (let i = a; i < e; ++i) {
        const v = s[i];
        if (v < lo) { lo = v; iLo = i; }
        if (v > hi) { hi = v; iHi = i; }
      }
      if (iLo < 0) { ys[k][2 * b] = null; ys[k][2 * b + 1] = null; return; }
      const first = iLo <= iHi ? lo : hi;
      const second = iLo <= iHi ? hi : lo;
      ys[k][2 * b] = first;
      ys[k][2 * b + 1] = second;
    });
  }
  return { x, ys };
}
