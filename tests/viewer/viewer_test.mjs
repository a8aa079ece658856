// The viewer's checks (docs/viewer.md) on the page viewer_test.sh wrote, in headless chromium
// (software WebGL):
//   node viewer_test.mjs WORK VIEWER_SRC PREDICT FK_TOOL
// Every failure is listed; exit 1 if there was one. Screenshots go to WORK/open.png, WORK/fist.png.
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';

const [WORK, VIEWER_SRC, PREDICT, FK_TOOL] = process.argv.slice(2);
const puppeteer = createRequire(path.join(VIEWER_SRC, 'package.json'))('puppeteer-core');
const failures = [];
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
}

function readCsv(file) {
  const lines = fs.readFileSync(file, 'utf8').trim().split('\n');
  const header = lines[0].split(',').map((s) => s.trim());
  return { header, rows: lines.slice(1).map((l) => l.split(',').map(Number)) };
}
const rec = readCsv(path.join(WORK, 'rec.csv'));
const pred = readCsv(path.join(WORK, 'pred.csv'));
const angleCols = rec.header.map((h, i) => [h, i]).filter(([h]) => /^Joint\d[TIMRP][xyz]$/.test(h));
const inputCol = (name) => rec.header.indexOf(name);
const predAngleIdx = angleCols.map(([h]) => pred.header.indexOf(h));
const N = rec.rows.length;
const maxDiff = (a, b) => (a.length !== b.length ? Infinity : Math.max(...a.map((v, i) => Math.abs(v - b[i]))));

// The most open and the most closed frames by the three closures.
const closure = (r) => r[inputCol('ThumbClosure')] + r[inputCol('IndexClosure')] + r[inputCol('MiddleClosure')];
let openFrame = 0, fistFrame = 0;
rec.rows.forEach((r, i) => {
  if (closure(r) < closure(rec.rows[openFrame])) openFrame = i;
  if (closure(r) > closure(rec.rows[fistFrame])) fistFrame = i;
});
const sampled = [...new Set([0, 1, 137, Math.floor(N / 2), N - 1, openFrame, fistFrame])];

const browser = await puppeteer.launch({
  executablePath: process.env.CHROMIUM,
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1200, height: 720 });
  const consoleErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(e.message));
  page.on('requestfailed', (r) => consoleErrors.push(`request failed: ${r.url()}`));
  const requests = [];
  page.on('request', (r) => requests.push(r.url()));
  await page.goto('file://' + path.join(WORK, 'page', 'index.html'));
  await page.evaluate(() => window.handretarget.ready);

  check((await page.evaluate(() => window.handretarget.frameCount)) === N, `frameCount equals the ${N} CSV rows`);

  const cppTips = (file) => JSON.parse(execFileSync(FK_TOOL, [file, ...sampled.map(String)], { encoding: 'utf8' }));
  const tipsRec = cppTips(path.join(WORK, 'rec.csv')), tipsPred = cppTips(path.join(WORK, 'pred.csv'));
  let worstRec = 0, worstPred = 0, worstTipRec = 0, worstTipPred = 0;
  for (const [k, i] of sampled.entries()) {
    const got = await page.evaluate((f) => {
      window.handretarget.setFrame(f);
      const h = window.handretarget;
      return { rec: h.angles('recorded'), pred: h.angles('predicted'), base: h.angles('baseline'),
               tipsRec: h.fingertips('recorded'), tipsPred: h.fingertips('predicted') };
    }, i);
    worstRec = Math.max(worstRec, maxDiff(got.rec, angleCols.map(([, c]) => rec.rows[i][c])));
    worstPred = Math.max(worstPred, maxDiff(got.pred, predAngleIdx.map((c) => pred.rows[i][c])));
    worstTipRec = Math.max(worstTipRec, maxDiff(got.tipsRec.flat(), tipsRec[k].flat()));
    worstTipPred = Math.max(worstTipPred, maxDiff(got.tipsPred.flat(), tipsPred[k].flat()));
  }
  check(worstRec <= 1e-3, `angles("recorded") equal the file within 1e-3 deg on ${sampled.length} frames (worst ${worstRec.toExponential(2)})`);
  check(worstPred <= 1e-3, `angles("predicted") equal handretarget-predict csv within 1e-3 deg (worst ${worstPred.toExponential(2)})`);
  check(worstTipRec <= 0.01 && worstTipPred <= 0.01,
        `page fingertips equal the C++ forward kinematics within 0.01 mm (worst ${Math.max(worstTipRec, worstTipPred).toExponential(2)} mm)`);

  // Open hand vs fist: mean fingertip distance from the palm's centre, the layout's fingers.
  const palmDistance = (f) => page.evaluate((frame) => {
    const h = window.handretarget;
    h.setFrame(frame);
    const s = window.HR_DATA.meta.skeleton;
    const c = s.palm_min_mm.map((v, k) => (v + s.palm_max_mm[k]) / 2);
    const tips = h.fingertips('recorded').slice(0, window.HR_DATA.meta.layout.length);
    return tips.reduce((a, t) => a + Math.hypot(t[0] - c[0], t[1] - c[1], t[2] - c[2]), 0) / tips.length;
  }, f);
  const dOpen = await palmDistance(openFrame), dFist = await palmDistance(fistFrame);
  check(dOpen > dFist + 20, `open-hand frame ${openFrame}: fingertips ${dOpen.toFixed(1)} mm from the palm centre, fist frame ${fistFrame}: ${dFist.toFixed(1)} mm`);

  // Screenshots: the WebGL canvas of both frames, not blank, and different.
  const snapshot = async (frame, file) => {
    await page.evaluate((f) => window.handretarget.setFrame(f), frame);
    await page.screenshot({ path: path.join(WORK, file) });
    return page.evaluate(() => {
      const gl = document.querySelector('#scene canvas');
      const c = document.createElement('canvas');
      c.width = 160;
      c.height = 90;
      const g = c.getContext('2d');
      g.drawImage(gl, 0, 0, c.width, c.height);
      return Array.from(g.getImageData(0, 0, c.width, c.height).data);
    });
  };
  const a = await snapshot(openFrame, 'open.png'), b = await snapshot(fistFrame, 'fist.png');
  const bg = [a[0], a[1], a[2]];
  const notBackground = (px) => {
    let n = 0;
    for (let i = 0; i < px.length; i += 4) if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 30) ++n;
    return n / (px.length / 4);
  };
  let differ = 0;
  for (let i = 0; i < a.length; i += 4) if (Math.abs(a[i] - b[i]) + Math.abs(a[i + 1] - b[i + 1]) + Math.abs(a[i + 2] - b[i + 2]) > 30) ++differ;
  const fa = notBackground(a), fb = notBackground(b), fd = differ / (a.length / 4);
  check(fa > 0.03 && fb > 0.03, `screenshots not blank: ${(100 * fa).toFixed(1)}% and ${(100 * fb).toFixed(1)}% of pixels are hand`);
  check(fd > 0.01, `the two frames' screenshots differ in ${(100 * fd).toFixed(1)}% of pixels`);

  // Ghost overlay renders too.
  await page.evaluate(() => window.handretarget.setGhosts(true));
  await page.screenshot({ path: path.join(WORK, 'ghosts.png') });
  await page.evaluate(() => window.handretarget.setGhosts(false));

  // Live mode: the sliders' values through the ONNX export in onnxruntime-web vs `csv` on a
  // one-row file with the same inputs (a fresh stream: what the live mode holds steady).
  const settings = [[0, 0, 0, 0], [1, 1, 1, 1], [0.25, 0.6, 0.9, 0.4], [0.8, 0.1, 0.5, 0.95]];
  let worstLive = 0;
  for (const [k, g] of settings.entries()) {
    const got = await page.evaluate((v) => window.handretarget.setGlove(v).then(() => window.handretarget.angles('predicted')), g);
    const inFile = path.join(WORK, `live${k}.csv`), outFile = path.join(WORK, `live${k}-pred.csv`);
    fs.writeFileSync(inFile, `ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n${g.join(',')}\n`);
    execFileSync(PREDICT, ['csv', '--model', path.join(WORK, 'model.hrm'), '--in', inFile, '--out', outFile]);
    const want = readCsv(outFile);
    const wantAngles = angleCols.map(([h]) => want.rows[0][want.header.indexOf(h)]);
    worstLive = Math.max(worstLive, maxDiff(got, wantAngles));
  }
  check(worstLive <= 1e-3, `live sliders: onnxruntime-web gives the predictor's angles within 1e-3 deg on ${settings.length} settings (worst ${worstLive.toExponential(2)})`);
  await page.screenshot({ path: path.join(WORK, 'live.png') });

  const remote = requests.filter((u) => !u.startsWith('file://') && !u.startsWith('data:') && !u.startsWith('blob:'));
  check(remote.length === 0, `nothing fetched from the network (${remote.length} requests: ${remote.slice(0, 3).join(' ')})`);
  check(consoleErrors.length === 0, `no console error (${consoleErrors.slice(0, 3).join(' | ')})`);
} finally {
  await browser.close();
}
if (failures.length) {
  console.log(`${failures.length} check(s) failed`);
  process.exit(1);
}
console.log('all viewer checks passed');
