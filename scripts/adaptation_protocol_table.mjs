// The table of scripts/adaptation-protocol.sh: one row per session, adaptation set and seed, from
// its results.csv and the `eval` metrics files it names; then one summary line.
//   node scripts/adaptation_protocol_table.mjs RESULTS.csv [--summary | --by-set]
// --summary prints only the summary line (to compare variants); --by-set one line per session
// and adaptation set: the worst ratio over the seeds, then the summary line.
import fs from "node:fs";

const [file, flag] = process.argv.slice(2);
if (!file) {
  console.error("usage: node scripts/adaptation_protocol_table.mjs RESULTS.csv [--summary]");
  process.exit(2);
}
const lines = fs.readFileSync(file, "utf8").trim().split("\n");
const header = lines[0].split(",");
const read = (path) => {
  try {
    return JSON.parse(fs.readFileSync(path, "utf8"));
  } catch (e) {
    console.error(`error: ${path}: ${e.message}`);
    process.exit(1);
  }
};
const num = (m, key, path) => {
  const v = m[key];
  if (typeof v !== "number") {
    console.error(`error: ${path}: "${key}" is ${JSON.stringify(v)}, not a number`);
    process.exit(1);
  }
  return v;
};
// Mean geodesic error per finger: the mean over that finger's joints ("Joint1T" ends in its letter).
const perFinger = (m) => {
  const sums = new Map();
  for (const j of m.geod_deg_per_joint) {
    const f = j.joint.slice(-1);
    const s = sums.get(f) ?? [0, 0];
    sums.set(f, [s[0] + j.geod_deg, s[1] + 1]);
  }
  return [...sums].map(([f, [s, n]]) => [f, s / n]);
};
const f2 = (v) => v.toFixed(2);
const rows = lines.slice(1).map((l) => Object.fromEntries(l.split(",").map((c, i) => [header[i], c])));
const out = [];
out.push("| session | adapt rows | rest rows | seed | base geod (deg) | adapted geod (deg) | ratio | adapted per finger T/I/M (deg) | fingertip mm base → adapted | fine-tune CPU s |");
out.push("|---|---|---|---|---|---|---|---|---|---|");
const ratios = [];
const bySet = new Map();
let worse = 0;
let cpuMax = 0;
for (const r of rows) {
  const b = read(r.base_eval), t = read(r.tuned_eval);
  const bg = num(b, "geod_deg", r.base_eval), tg = num(t, "geod_deg", r.tuned_eval);
  const ratio = tg / bg;
  ratios.push(ratio);
  const key = `${r.session.replace(/^hand_dataset_/, "ds")} ${r.adapt}`;
  bySet.set(key, Math.max(bySet.get(key) ?? 0, ratio));
  if (tg > bg) worse += 1;
  cpuMax = Math.max(cpuMax, Number(r.finetune_cpu_s));
  const pf = perFinger(t).map(([, v]) => f2(v)).join(" / ");
  const name = r.session.replace(/^hand_dataset_/, "ds");
  out.push(`| ${name} | ${r.adapt} ${r.adapt_rows} | ${r.rest_rows} | ${r.seed} | ${f2(bg)} | ${f2(tg)} | ${ratio.toFixed(3)}x | ${pf} | ` +
           `${f2(num(b, "fingertip_mm", r.base_eval))} → ${f2(num(t, "fingertip_mm", r.tuned_eval))} | ${r.finetune_cpu_s} |`);
}
const mean = ratios.reduce((a, b) => a + b, 0) / ratios.length;
const summary = `${file}: ${ratios.length} runs, ratio mean ${mean.toFixed(3)}x, best ${Math.min(...ratios).toFixed(3)}x, ` +
                `worst ${Math.max(...ratios).toFixed(3)}x, ${ratios.filter((x) => x <= 0.8).length} at or under 0.8x, ` +
                `${worse} worse than the base; fine-tune CPU at most ${cpuMax.toFixed(2)} s`;
if (flag === "--by-set") {
  console.log([...bySet].map(([k, v]) => `${k} ${v.toFixed(3)}x`).join("; "));
} else if (flag !== "--summary") {
  console.log(out.join("\n") + "\n");
}
console.log(summary);
