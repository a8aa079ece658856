// The twist (roll) of each logged bone about its own axis (+Y, docs/skeleton.md) in the open
// hand: the mean over rows whose three closures are all below 0.02, of the angle about the bone
// from the swing-only rotation (the shortest one taking +Y to the bone) to the logged one: what a
// rig file's reference_pose would hold for its orientations to match recordings like these
// (docs/rigs.md, "The reference pose and the recordings' finger roll").
// usage: node scripts/open_hand_twist.mjs RECORDING.csv...
import { readFileSync } from 'node:fs';
const rad = (d) => d * Math.PI / 180, deg = (r) => r * 180 / Math.PI;
function R([x, y, z]) {
  [x, y, z] = [rad(x), rad(y), rad(z)];
  const [cx, sx, cy, sy, cz, sz] = [Math.cos(x), Math.sin(x), Math.cos(y), Math.sin(y), Math.cos(z), Math.sin(z)];
  const Ry = [[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]], Rx = [[1, 0, 0], [0, cx, -sx], [0, sx, cx]], Rz = [[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]];
  const mul = (a, b) => a.map((r, i) => b[0].map((_, j) => r.reduce((s, _, k) => s + a[i][k] * b[k][j], 0)));
  return mul(mul(Ry, Rx), Rz);
}
const col = (m, j) => [m[0][j], m[1][j], m[2][j]];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
for (const fn of process.argv.slice(2)) {
  const lines = readFileSync(fn, 'utf8').trim().split('\n');
  const head = lines[0].split(',').map((s) => s.trim());
  const rows = lines.slice(1).map((l) => l.split(',').map(Number));
  const c = (n) => head.indexOf(n);
  const open = rows.filter((r) => r[c('ThumbClosure')] < 0.02 && r[c('IndexClosure')] < 0.02 && r[c('MiddleClosure')] < 0.02);
  console.log(fn, rows.length, 'open', open.length);
  for (const f of 'TIMRP') {
    if (c(`Joint1${f}x`) < 0) continue;
    let out = f;
    for (const k of '123') {
      let tw = 0, n = 0;
      for (const r of open) {
        const m = R(['x', 'y', 'z'].map((a) => r[c(`Joint${k}${f}${a}`)]));
        const d = col(m, 1);
        // swing taking e_y to d, applied to e_x; twist = angle from it to m e_x about d
        const v = cross([0, 1, 0], d), s = Math.hypot(...v), cc = d[1];
        let a = [1, 0, 0];
        if (s > 1e-9) {
          const kx = v.map((x) => x / s), th = Math.atan2(s, cc);
          // Rodrigues
          const kxa = cross(kx, a), kd = dot(kx, a);
          a = a.map((x, i) => x * Math.cos(th) + kxa[i] * Math.sin(th) + kx[i] * kd * (1 - Math.cos(th)));
        }
        const b = col(m, 0);
        tw += deg(Math.atan2(dot(cross(a, b), d), dot(a, b))); n++;
      }
      out += ` ${k}: twist ${(tw / n).toFixed(1)}`;
    }
    console.log(out);
  }
}
