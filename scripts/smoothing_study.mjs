// Figures of the One Euro smoothing study (docs/prediction.md); node, no npm packages.
//
// usage: node scripts/smoothing_study.mjs RECORDED.csv PREDICTED.csv [PREDICTED.csv ...]
// Per file, over every joint (3 Euler columns, Unity R = Ry Rx Rz):
//   jitter  mean over frames and joints of |third difference| of the joint's unit quaternion
//           (sign-continuous), times 2 and in degrees: for small steps 2 |dq| is the rotation angle,
//           so this is the rotation's "jerk" per frame in degrees, free of Euler wrap and gimbal.
//   lag     the shift (ms, 20 Hz rows, parabolic interpolation between frames) maximising the
//           cross-correlation of the predicted and recorded joint speeds (geodesic angle between
//           consecutive frames), summed over joints; positive = the prediction is late.
//   geod    mean geodesic angle between predicted and recorded rotation (degrees).
// The recorded file's own jitter is printed first. Prints one Markdown row per file.
import fs from 'node:fs';

const RATE_HZ = 20.0;
// The same factors as Python's math.radians / math.degrees, so the figures match the former
// scripts/smoothing_study.py to the last digit printed.
const D2R = Math.PI / 180;
const R2D = 180 / Math.PI;

function read(path) {
  const rows = fs.readFileSync(path, 'utf8').split(/\r?\n/);
  const header = rows[0].split(',').map((s) => s.trim());
  const cols = header.flatMap((h, i) => (h.startsWith('Joint') ? [i] : []));
  const data = rows.slice(1).filter((r) => r !== '').map((r) => {
    const cells = r.split(',');
    return cols.map((i) => {
      // Number('') is 0: a missing or empty cell must stop the figures, not count as 0 degrees.
      const v = cells[i] === undefined || cells[i].trim() === '' ? NaN : Number(cells[i]);
      if (Number.isNaN(v)) fail(`${path}: not a number: ${JSON.stringify(cells[i] ?? '')}`);
      return v;
    });
  });
  return [cols.map((i) => header[i]), data];
}

function fail(message) {
  console.error(message);
  process.exit(1);
}

function quat(x, y, z) {
  const [hx, hy, hz] = [x, y, z].map((v) => (v * D2R) / 2);
  const cx = Math.cos(hx), sx = Math.sin(hx), cy = Math.cos(hy), sy = Math.sin(hy), cz = Math.cos(hz), sz = Math.sin(hz);
  return [cy * cx * cz + sy * sx * sz, cy * sx * cz + sy * cx * sz, sy * cx * cz - cy * sx * sz,
          cy * cx * sz - sy * sx * cz];
}

const dot = (a, b) => a.reduce((s, v, k) => s + v * b[k], 0);

function jointQuats(data) {
  const joints = Math.floor(data[0].length / 3);
  const out = [];
  for (let j = 0; j < joints; j++) {
    const qs = [];
    let prev = null;
    for (const row of data) {
      let q = quat(row[3 * j], row[3 * j + 1], row[3 * j + 2]);
      if (prev !== null && dot(q, prev) < 0) q = q.map((a) => -a);
      qs.push(q);
      prev = q;
    }
    out.push(qs);
  }
  return out;
}

function angle(a, b) {
  const d = Math.abs(dot(a, b));
  return 2 * Math.acos(Math.min(1.0, d)) * R2D;
}

function jitter(qsAll) {
  let total = 0.0, n = 0;
  for (const qs of qsAll) {
    for (let t = 3; t < qs.length; t++) {
      const d = [0, 1, 2, 3].map((k) => qs[t][k] - 3 * qs[t - 1][k] + 3 * qs[t - 2][k] - qs[t - 3][k]);
      total += 2 * (Math.sqrt(d.reduce((s, v) => s + v * v, 0)) * R2D);
      n += 1;
    }
  }
  return total / n;
}

const speeds = (qsAll) => qsAll.map((qs) => qs.slice(1).map((q, i) => angle(q, qs[i])));

function lagMs(predQ, trueQ, maxShift = 10) {
  const sp = speeds(predQ), st = speeds(trueQ);
  const corr = (shift) => { // prediction at t + shift against the recording at t
    let total = 0.0;
    for (let j = 0; j < Math.min(sp.length, st.length); j++) {
      const a = sp[j], b = st[j], n = a.length;
      const pairs = [];
      for (let t = Math.max(0, -shift); t < Math.min(n, n - shift); t++) pairs.push([a[t + shift], b[t]]);
      const ma = pairs.reduce((s, p) => s + p[0], 0) / pairs.length;
      const mb = pairs.reduce((s, p) => s + p[1], 0) / pairs.length;
      const cov = pairs.reduce((s, [x, y]) => s + (x - ma) * (y - mb), 0);
      const va = Math.sqrt(pairs.reduce((s, [x]) => s + (x - ma) ** 2, 0));
      const vb = Math.sqrt(pairs.reduce((s, [, y]) => s + (y - mb) ** 2, 0));
      total += va > 0 && vb > 0 ? cov / (va * vb) : 0.0;
    }
    return total;
  };
  const c = new Map();
  for (let s = -maxShift; s <= maxShift; s++) c.set(s, corr(s));
  // The first shift with the largest correlation, as Python's max(c, key=c.get) picks on a tie.
  let best = -maxShift;
  for (const [s, v] of c) if (v > c.get(best)) best = s;
  let frac = 0.0;
  if (-maxShift < best && best < maxShift) {
    const y0 = c.get(best - 1), y1 = c.get(best), y2 = c.get(best + 1);
    const den = y0 - 2 * y1 + y2;
    if (den !== 0) frac = (0.5 * (y0 - y2)) / den;
  }
  return ((best + frac) * 1000.0) / RATE_HZ;
}

function geod(predQ, trueQ) {
  let total = 0.0, n = 0;
  for (let j = 0; j < Math.min(predQ.length, trueQ.length); j++) {
    for (let t = 0; t < Math.min(predQ[j].length, trueQ[j].length); t++) {
      total += angle(predQ[j][t], trueQ[j][t]);
      n += 1;
    }
  }
  return total / n;
}

const [recPath, ...predPaths] = process.argv.slice(2);
if (recPath === undefined) fail('usage: node scripts/smoothing_study.mjs RECORDED.csv PREDICTED.csv [PREDICTED.csv ...]');
const [names, rec] = read(recPath);
const trueQ = jointQuats(rec);
console.log(`| ${recPath} (recorded) | ${jitter(trueQ).toFixed(3)} | – | – |`);
for (const path of predPaths) {
  const [pnames, pred] = read(path);
  if (pnames.join('\n') !== names.join('\n') || pred.length !== rec.length) {
    fail(`${path}: columns or row count differ from ${recPath}`);
  }
  const predQ = jointQuats(pred);
  console.log(`| ${path} | ${jitter(predQ).toFixed(3)} | ${lagMs(predQ, trueQ).toFixed(1)} | ${geod(predQ, trueQ).toFixed(3)} |`);
}
