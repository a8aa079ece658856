// ONNX Runtime (onnxruntime-node, CPU) against `handretarget-predict csv`, on every row.
//
// usage: node parity.js WORK     (WORK as tests/onnx/onnx_test.sh prepare leaves it)
//
// For every WORK/models/<name>.onnx and every recording WORK/inputs/<rec>.csv:
//   - the windows the server's stream holds (frame k sees frames max(0, k-T+1+t), t = 0..T-1:
//     the first frame fills the older slots), raw inputs straight from the CSV (the graph applies
//     the input policy);
//   - angles: per joint, the geodesic angle between the rotations of the ONNX triple and of the
//     C++ triple (Unity ZXY: q = qy qx qz) must be <= 1e-3 deg; Euler triples are not compared
//     raw, because two triples of one rotation may legitimately differ near gimbal lock.
//     Where the model itself amplifies float rounding (a sin/cos output pair near (0, 0), a raw
//     angle with a large scaler scale), no float implementation can promise that: there the bound
//     is 1e-3 deg + 20 x the noise floor, the largest angle change that the three
//     <name>.perturbed.<seed> exports (the same export with every weight scaled by 1 + 1e-6 u,
//     u from three seeds, onnx_test_tool.cpp) show on that row and joint.
//     Both the strict worst and the number of joints that needed the noise floor are printed;
//   - rotations: each quaternion must be unit (1e-5) and within 1e-3 deg of the C++ triple's
//     rotation, q and -q alike;
//   - nonfinite.csv (NaN/Inf/out-of-range cells): the graph's output equals, bit for bit, its
//     output on windows sanitised in JS by the documented rule (NaN/Inf -> the previous frame's
//     sanitised value in the window, 0 in the oldest; clamp to [0, 1]); for T > 1 it also equals
//     the server's policy (last valid value of the stream), which is inside every window here.
// For WORK/decode/decode-<encoding>.onnx: the chosen encoded rows against decode_row's angles,
// with the same geodesic bound, and for the Euler encodings every angle within 1e-3 deg.
// Prints one line per check, the worst differences per model kind, and writes WORK/parity.json.
'use strict';
const fs = require('fs');
const path = require('path');
const ort = require('onnxruntime-node');

const TOL_DEG = 1e-3;
const work = process.argv[2];

function parseNumber(s) {
  const t = s.trim().toLowerCase();
  if (t === 'nan' || t === '-nan') return NaN;
  if (t === 'inf' || t === '+inf' || t === 'infinity') return Infinity;
  if (t === '-inf' || t === '-infinity') return -Infinity;
  const v = Number(t);
  if (Number.isNaN(v)) throw new Error(`not a number: '${s}'`);
  return v;
}

// { header: [names], rows: [[numbers]] }; headerless files (decode cases) give header null.
function readCsv(file, hasHeader = true) {
  const lines = fs.readFileSync(file, 'utf8').split(/\r?\n/).filter((l) => l.length > 0);
  const header = hasHeader ? lines.shift().split(',').map((h) => h.trim()) : null;
  return { header, rows: lines.map((l) => l.split(',').map(parseNumber)) };
}

function columns(csv, names) {
  return names.map((n) => {
    const i = csv.header.indexOf(n);
    if (i < 0) throw new Error(`column ${n} missing`);
    return i;
  });
}

const DEG = Math.PI / 180;
// Unity Euler (x, y, z) degrees -> q = qy qx qz as [w, x, y, z] (data/rotation.h).
function eulerToQuat(x, y, z) {
  const hx = 0.5 * x * DEG, hy = 0.5 * y * DEG, hz = 0.5 * z * DEG;
  const cx = Math.cos(hx), sx = Math.sin(hx), cy = Math.cos(hy), sy = Math.sin(hy);
  const cz = Math.cos(hz), sz = Math.sin(hz);
  return [cy * cx * cz + sy * sx * sz, cy * sx * cz + sy * cx * sz, sy * cx * cz - cy * sx * sz,
    cy * cx * sz - sy * sx * cz];
}
// Angle between the rotations of two quaternions [w, x, y, z] (any scale), degrees.
function quatAngleDeg(a, b) {
  const [aw, ax, ay, az] = a, [bw, bx, by, bz] = b;
  // d = conj(a) * b
  const dw = aw * bw + ax * bx + ay * by + az * bz;
  const dx = aw * bx - ax * bw - ay * bz + az * by;
  const dy = aw * by + ax * bz - ay * bw - az * bx;
  const dz = aw * bz - ax * by + ay * bx - az * bw;
  return 2 * Math.atan2(Math.hypot(dx, dy, dz), Math.abs(dw)) / DEG;
}
function wrappedDiff(a, b) {
  let d = Math.abs(a - b) % 360;
  return d > 180 ? 360 - d : d;
}

// Worst-case tracker: value and where.
class Worst {
  constructor() { this.value = 0; this.where = ''; }
  add(v, where) {
    if (!(v <= this.value)) { this.value = v; this.where = where; }  // NaN counts as worst
  }
}

async function run(session, data, n, context) {
  const feeds = { glove: new ort.Tensor('float32', data, [n, context, 4]) };
  return session.run(feeds);
}

// Stream windows of raw inputs [N, 4] -> Float32Array [N, T, 4] (the server's first-frames rule).
function streamWindows(inputs, context, sanitize) {
  const n = inputs.length;
  const out = new Float32Array(n * context * 4);
  for (let k = 0; k < n; ++k) {
    const w = [];
    for (let t = 0; t < context; ++t) w.push(inputs[Math.max(0, k - context + 1 + t)]);
    const frames = sanitize ? sanitizeWindow(w) : w;
    for (let t = 0; t < context; ++t) {
      for (let i = 0; i < 4; ++i) out[(k * context + t) * 4 + i] = frames[t][i];
    }
  }
  return out;
}
// The graph's documented policy, computed here independently.
function sanitizeWindow(frames) {
  const out = [];
  for (let t = 0; t < frames.length; ++t) {
    out.push(frames[t].map((v, i) => {
      if (!Number.isFinite(v)) return t === 0 ? 0 : out[t - 1][i];
      return Math.min(1, Math.max(0, v));
    }));
  }
  return out;
}

// angles [N*J*3], rotations [N*J*4] from ONNX; expected [N][J*3] from C++; noiseAngles: the
// perturbed exports' angles (an array, maybe empty), for the noise floor.
function compareAngles(label, layoutJoints, angles, rotations, expected, rowsOf, report, noiseAngles = []) {
  const worstAngle = new Worst(), worstQuat = new Worst(), worstNorm = new Worst(), worstExcess = new Worst();
  let relaxed = 0, failures = 0;
  const triple = (a, r, j) => a.subarray((r * layoutJoints + j) * 3, (r * layoutJoints + j) * 3 + 3);
  for (let r = 0; r < expected.length; ++r) {
    const e = expected[r];
    for (let j = 0; j < layoutJoints; ++j) {
      const qe = eulerToQuat(e[3 * j], e[3 * j + 1], e[3 * j + 2]);
      const o = triple(angles, r, j);
      const qo = eulerToQuat(o[0], o[1], o[2]);
      const where = `row ${rowsOf(r)} joint ${j}: ONNX (${Array.from(o).map((v) => v.toFixed(5))}) C++ (${e.slice(3 * j, 3 * j + 3).map((v) => v.toFixed(5))})`;
      const dA = quatAngleDeg(qe, qo);
      let dQ = 0;
      worstAngle.add(dA, where);
      if (rotations) {
        const b = (r * layoutJoints + j) * 4;
        const q = [rotations[b + 3], rotations[b], rotations[b + 1], rotations[b + 2]];  // (x,y,z,w) -> [w,x,y,z]
        worstNorm.add(Math.abs(Math.hypot(...q) - 1), where);
        dQ = quatAngleDeg(qe, q);
        worstQuat.add(dQ, where);
      }
      const d = Math.max(dA, dQ);
      if (!(d <= TOL_DEG)) {
        let floor = 0;
        for (const na of noiseAngles) {
          const p = triple(na, r, j);
          floor = Math.max(floor, quatAngleDeg(qo, eulerToQuat(p[0], p[1], p[2])));
        }
        const bound = TOL_DEG + 20 * floor;
        worstExcess.add(d / bound, `${where}, noise floor ${floor.toExponential(2)} deg`);
        if (d <= bound) ++relaxed; else ++failures;
      }
    }
  }
  const ok = failures === 0 && (!rotations || worstNorm.value <= 1e-5);
  report.push({ label, rows: expected.length, angles_deg: worstAngle.value, rotations_deg: worstQuat.value,
    joints_over_1e3_within_noise: relaxed, ok });
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${label}: ${expected.length} rows; angles worst ${worstAngle.value.toExponential(2)} deg` +
    (rotations ? `, rotations worst ${worstQuat.value.toExponential(2)} deg, |q|-1 worst ${worstNorm.value.toExponential(1)}` : '') +
    (relaxed + failures ? `; ${relaxed} joint(s) over 1e-3 deg within 1e-3 + 20 x noise floor, ${failures} beyond (worst ${worstExcess.value.toFixed(2)} x its bound at ${worstExcess.where})` : '') +
    (ok ? '' : `\n     worst angle at ${worstAngle.where}\n     worst rotation at ${worstQuat.where}`));
  return ok;
}

// The reply guard (docs/onnx.md): on a model whose weights overflow for some inputs
// (onnx_test_tool overflow), every output is finite; each row is either csv's row or, where the
// model's reply is not finite, the graph's reply to the open hand (all-zero windows); both guards
// fire. The counts are printed, not compared: at the edge of float's range the two
// implementations overflow on different rows (they order and fuse their operations
// differently), and csv answers its replaced rows with the stream's last good reply.
async function overflowCheck(name, rec, session, context, raw, exp, joints) {
  const n = raw.length;
  const out = await run(session, streamWindows(raw, context, false), n, context);
  const open = (await run(session, new Float32Array(context * 4), 1, context)).angles.data;
  let finite = true;
  for (const k of ['angles', 'rotations']) for (const v of out[k].data) finite = finite && Number.isFinite(v);
  const rowWithin = (a, r, b) => {
    for (let j = 0; j < joints; ++j) {
      const o = a.subarray((r * joints + j) * 3, (r * joints + j) * 3 + 3);
      if (!(quatAngleDeg(eulerToQuat(o[0], o[1], o[2]), eulerToQuat(b[3 * j], b[3 * j + 1], b[3 * j + 2])) <= TOL_DEG)) return false;
    }
    return true;
  };
  let matched = 0, guarded = 0, neither = -1;
  for (let r = 0; r < n; ++r) {
    if (rowWithin(out.angles.data, r, exp[r])) ++matched;
    else if (rowWithin(out.angles.data, r, Array.from(open))) ++guarded;
    else if (neither < 0) neither = r;
  }
  const log = fs.readFileSync(path.join(work, 'pred', `${name}--${rec}.log`), 'utf8');
  const m = /(\d+) non-finite replies replaced/.exec(log);
  const replaced = m ? Number(m[1]) : 0;
  const pass = finite && neither < 0 && guarded > 0 && replaced > 0 && matched > 0;
  console.log(`${pass ? 'ok  ' : 'FAIL'} ${name} ${rec}: all outputs finite: ${finite}; ${matched} rows as csv, ` +
    `${guarded} replaced by the open-hand reply (csv replaced ${replaced})` + (neither < 0 ? '' : `; row ${neither} is neither`));
  return pass;
}

async function modelChecks(results) {
  let ok = true;
  const modelFiles = fs.readdirSync(path.join(work, 'models')).filter((f) => f.endsWith('.onnx') && !f.startsWith('opset')).sort();
  const recordings = fs.readdirSync(path.join(work, 'inputs')).filter((f) => f.endsWith('.csv')).sort();
  if (!recordings.some((r) => r.startsWith('real-'))) console.log('SKIPPED: real recordings (none prepared); synthetic only');
  for (const file of modelFiles) {
    const name = path.basename(file, '.onnx');
    const session = await ort.InferenceSession.create(path.join(work, 'models', file));
    const perturbed = [];
    for (const f of fs.readdirSync(path.join(work, 'models')).filter((f) => f.startsWith(`${name}.perturbed.`)).sort()) {
      perturbed.push(await ort.InferenceSession.create(path.join(work, 'models', f)));
    }
    const context = session.inputMetadata[0].shape[1];  // glove [N, T, 4]
    for (const rec of recordings) {
      const input = readCsv(path.join(work, 'inputs', rec));
      const expected = readCsv(path.join(work, 'pred', `${name}--${rec}`));
      const inCols = columns(input, ['ThumbClosure', 'IndexClosure', 'MiddleClosure', 'ThumbAbduction']);
      const raw = input.rows.map((r) => inCols.map((c) => r[c]));
      const angleNames = expected.header.filter((h) => /^Joint[123][TIMRP][xyz]$/.test(h));
      const aCols = columns(expected, angleNames);
      const exp = expected.rows.map((r) => aCols.map((c) => r[c]));
      const joints = angleNames.length / 3;
      const n = raw.length;
      const windows = streamWindows(raw, context, false);
      const out = await run(session, windows, n, context);
      const noise = [];
      for (const p of perturbed) noise.push((await run(p, windows, n, context)).angles.data);
      const label = `${name} ${rec}`;
      const isNonfinite = rec === 'nonfinite.csv';
      if (name.startsWith('overflow-')) {
        // nonfinite.csv: at T = 1 the graph's input policy is not the stream's (docs/onnx.md).
        if (!isNonfinite) ok = (await overflowCheck(name, rec, session, context, raw, exp, joints)) && ok;
        continue;
      }
      if (!isNonfinite) {
        ok = compareAngles(label, joints, out.angles.data, out.rotations.data, exp, (r) => r,
          results[name] = results[name] || [], noise) && ok;
      } else if (context > 1) {
        // The server's policy (the stream's last valid value) is the graph's wherever the window's
        // oldest frame is finite: every later non-finite cell then has its last valid value in
        // the window (the injected cells are never two in a row in one column).
        const keep = [];
        for (let k = 0; k < n; ++k) if (raw[Math.max(0, k - context + 1)].every(Number.isFinite)) keep.push(k);
        const pick = (data, width) => {
          const outArr = new Float32Array(keep.length * width);
          keep.forEach((k, i) => outArr.set(data.subarray(k * width, (k + 1) * width), i * width));
          return outArr;
        };
        ok = compareAngles(`${label} (server policy, ${keep.length} windows with a finite oldest frame)`, joints,
          pick(out.angles.data, joints * 3), pick(out.rotations.data, joints * 4), keep.map((k) => exp[k]),
          (i) => keep[i], results[name] = results[name] || [], noise.map((a) => pick(a, joints * 3))) && ok;
      }
      if (isNonfinite) {
        const ref = await run(session, streamWindows(raw, context, true), n, context);
        let same = 0;
        for (const k of ['angles', 'rotations']) {
          const a = out[k].data, b = ref[k].data;
          for (let i = 0; i < a.length; ++i) same += Object.is(a[i], b[i]) ? 0 : 1;
        }
        let finite = true;
        for (const k of ['angles', 'rotations']) for (const v of out[k].data) finite = finite && Number.isFinite(v);
        const pass = same === 0 && finite;
        console.log(`${pass ? 'ok  ' : 'FAIL'} ${name} nonfinite.csv: graph on raw windows == graph on windows sanitised by the documented rule (${same} values differ), all outputs finite: ${finite}`);
        ok = pass && ok;
      }
    }
  }
  return ok;
}

async function decodeChecks(results) {
  let ok = true;
  const dir = path.join(work, 'decode');
  for (const file of fs.readdirSync(dir).filter((f) => f.endsWith('.onnx')).sort()) {
    const base = path.basename(file, '.onnx');
    const session = await ort.InferenceSession.create(path.join(dir, file));
    const input = readCsv(path.join(dir, `${base}.in.csv`), false).rows;
    const expected = readCsv(path.join(dir, `${base}.expected.csv`), false).rows;
    const n = input.length, width = input[0].length;
    const data = new Float32Array(n * width);
    input.forEach((r, i) => r.forEach((v, c) => { data[i * width + c] = v; }));
    const out = await session.run({ encoded: new ort.Tensor('float32', data, [n, width]) });
    const joints = expected[0].length / 3;
    const res = results[base] = [];
    ok = compareAngles(`${base} (chosen cases)`, joints, out.angles.data, out.rotations.data, expected, (r) => r, res) && ok;
    if (base === 'decode-euler-sincos' || base === 'decode-euler-raw') {
      const worst = new Worst();
      let canonical = true;
      expected.forEach((e, r) => e.forEach((v, c) => {
        const o = out.angles.data[r * e.length + c];
        worst.add(wrappedDiff(v, o), `row ${r} angle ${c}: ONNX ${o} C++ ${v}`);
        canonical = canonical && o > -180 && o <= 180;
      }));
      const pass = worst.value <= TOL_DEG && canonical;
      console.log(`${pass ? 'ok  ' : 'FAIL'} ${base}: every angle within ${worst.value.toExponential(2)} deg (wrapped), all in (-180, 180]: ${canonical}` +
        (pass ? '' : `\n     at ${worst.where}`));
      ok = pass && ok;
    }
  }
  return ok;
}

(async () => {
  const results = {};
  let ok = await modelChecks(results);
  ok = (await decodeChecks(results)) && ok;
  // Worst per model kind (architecture and context, encoding, synergy: the file names say which).
  console.log('\nworst geodesic difference per model (deg): angles / rotations; joints over 1e-3 deg (all within the noise bound)');
  for (const [name, rows] of Object.entries(results)) {
    const a = Math.max(...rows.map((r) => r.angles_deg)), q = Math.max(...rows.map((r) => r.rotations_deg));
    const n = rows.reduce((s, r) => s + r.rows, 0);
    const over = rows.reduce((s, r) => s + r.joints_over_1e3_within_noise, 0);
    console.log(`  ${name.padEnd(34)} ${a.toExponential(2)} / ${q.toExponential(2)}  over ${n} rows; ${over}`);
  }
  fs.writeFileSync(path.join(work, 'parity.json'), JSON.stringify({ onnxruntime: ort.env.versions, results }, null, 1));
  const total = Object.values(results).flat();
  const failed = total.filter((r) => !r.ok).length;
  console.log(`${ok ? 'PASS' : 'FAIL'}: onnxruntime-node ${ort.env.versions.node}, ${total.length - failed} comparisons passed, ${failed} failed`);
  process.exit(ok ? 0 : 1);
})().catch((e) => { console.error(`error: ${e.stack || e}`); process.exit(1); });
