#!/usr/bin/env node
// Checks the Unity package (apps/unity) without Unity. One check per invocation (a ctest each):
//
//   metas       every file and folder (but '~' folders and dot files) has one .meta, no .meta is
//               orphaned, every GUID is 32 hex digits and unique (scripts/unity-metas.mjs); and
//               the same check finds each kind of defect planted in a copy of the package
//   schemas     package.json and every .asmdef against tests/unity-package/schemas (Ajv); the
//               schemas themselves must refuse a set of known-bad manifests
//   layout      sample paths exist (each with a README.md), the version equals CMakeLists.txt's
//               and the README's install lines, every .cs belongs to an assembly, every asmdef
//               reference resolves
//   assemblies  each assembly compiled ALONE with mcs at -langversion 7.2 (C# that Unity 2020.2's
//               C# 8 compiler accepts), against only what its asmdef references: the package's
//               own assemblies, built first, and the stand-ins in tests/unity for UnityEngine,
//               UnityEditor (Editor assemblies only), XR Hands and Inference Engine; the core,
//               noEngineReferences, against no UnityEngine at all
//   nunit       the test assemblies (and what they reference) compiled as above, then run by
//               NUnit 2.6's console runner under Mono (the tests use only NUnit API common to
//               2.6 and Unity's 3.5)
//   tarball     scripts/package-unity.sh's tarball unpacks to exactly the package's files
//               (.meta included) under package/, byte for byte, the same bytes on a second run
//
// usage: node check_package.mjs CHECK SOURCE_DIR WORK_DIR
// Exit 77 with "SKIPPED: ..." when a tool it needs (mcs, mono, nunit-console, ajv) is missing.
import { execFileSync, spawnSync } from 'node:child_process';
import { createRequire } from 'node:module';
import { cpSync, existsSync, mkdirSync, readdirSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { basename, dirname, join, relative, sep } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const [check, srcDir, workDir] = process.argv.slice(2);
if (!check || !srcDir || !workDir) {
  console.error('usage: node check_package.mjs metas|schemas|layout|assemblies|nunit|tarball SOURCE_DIR WORK_DIR');
  process.exit(2);
}
const here = dirname(fileURLToPath(import.meta.url));
const pkg = join(srcDir, 'apps', 'unity');
const stubs = join(srcDir, 'tests', 'unity');
const metas = await import(pathToFileURL(join(srcDir, 'scripts', 'unity-metas.mjs')).href);

const failures = [];
const fail = (msg) => failures.push(msg);
function finish(okMessage) {
  for (const f of failures) console.error(`FAIL: ${f}`);
  if (failures.length) process.exit(1);
  console.log(okMessage);
}
function skip(why) { console.log(`SKIPPED: ${why}`); process.exit(77); }
function have(tool) { return spawnSync('sh', ['-c', `command -v ${tool}`]).status === 0; }
const posix = (p) => p.split(sep).join('/');

// Every file under dir (package-relative POSIX paths), dot files and dot folders excluded.
function files(dir, root = dir) {
  const out = [];
  for (const name of readdirSync(dir).sort()) {
    if (name.startsWith('.')) continue;
    const full = join(dir, name);
    if (statSync(full).isDirectory()) out.push(...files(full, root));
    else out.push(posix(relative(root, full)));
  }
  return out;
}

// The package's assemblies: asmdef path, parsed JSON, and the .cs files it compiles (those whose
// nearest enclosing folder with an .asmdef is its folder).
function assemblies() {
  const all = files(pkg);
  const defs = all.filter((f) => f.endsWith('.asmdef')).map((f) => ({
    path: f, dir: dirname(f), json: JSON.parse(readFileSync(join(pkg, f), 'utf8')), sources: [],
  }));
  const byDir = new Map(defs.map((d) => [d.dir, d]));
  const orphans = [];
  for (const f of all.filter((x) => x.endsWith('.cs'))) {
    let d = dirname(f);
    while (!byDir.has(d) && d !== '.') d = dirname(d);
    if (byDir.has(d)) byDir.get(d).sources.push(f); else orphans.push(f);
  }
  return { defs, orphans };
}

// What an external assembly name is compiled against here. The test runner assemblies give the
// tests nothing beyond NUnit (a precompiled reference), so they map to no file.
const external = {
  'Unity.XR.Hands': ['XRHandsStub.dll'],
  'Unity.InferenceEngine': ['InferenceEngineStub.dll'],
  'Unity.InferenceEngine.ONNX.Editor': ['InferenceEngineOnnxEditorStub.dll'],
  'UnityEngine.TestRunner': [],
  'UnityEditor.TestRunner': [],
};
const nunitDll = '/usr/lib/cli/nunit.framework-2.6.3/nunit.framework.dll';
const precompiled = { 'nunit.framework.dll': nunitDll };

function checkMetas() {
  for (const p of metas.problems(pkg)) fail(p);
  // The check must be able to fail: a copy of the package with one defect of each kind.
  rmSync(workDir, { recursive: true, force: true });
  const copy = join(workDir, 'package');
  mkdirSync(workDir, { recursive: true });
  cpSync(pkg, copy, { recursive: true });
  const guidOf = (f) => metas.readGuid(readFileSync(join(copy, f), 'utf8'));
  rmSync(join(copy, 'README.md.meta'));                                             // missing
  writeFileSync(join(copy, 'Gone.cs.meta'), metas.metaText('Gone.cs', false));      // orphaned
  const cs = readFileSync(join(copy, 'Runtime', 'GloveRecording.cs.meta'), 'utf8');
  writeFileSync(join(copy, 'Runtime', 'GloveRecording.cs.meta'), cs.replace(/^guid: .*$/m, 'guid: 12345'));  // not 32 hex
  const dup = guidOf('CHANGELOG.md.meta');
  const lic = readFileSync(join(copy, 'LICENSE.md.meta'), 'utf8');
  writeFileSync(join(copy, 'LICENSE.md.meta'), lic.replace(/^guid: .*$/m, `guid: ${dup}`));              // duplicate
  const found = metas.problems(copy).join('\n');
  for (const [what, needle] of [['a missing .meta', 'README.md: no .meta'], ['an orphaned .meta', 'Gone.cs.meta: orphaned'],
                                ['a GUID that is not 32 hex', "GUID '12345' is not 32"], ['a duplicate GUID', `GUID ${dup} is also`]])
    if (!found.includes(needle)) fail(`the .meta check misses ${what} (found: ${found || 'nothing'})`);
  finish(`metas: ${metas.assetPaths(pkg).length} files and folders, each with one .meta; GUIDs 32 hex and unique; 4 planted defects found`);
}

async function checkSchemas() {
  const require = createRequire(join(here, 'package.json'));
  let Ajv;
  try {
    Ajv = require('ajv');
  } catch {
    skip('ajv not installed (scripts/install-deps.sh runs npm ci in tests/unity-package)');
  }
  const ajv = new Ajv({ allErrors: true, strict: true });
  const load = (f) => JSON.parse(readFileSync(join(here, 'schemas', f), 'utf8'));
  const packageSchema = ajv.compile(load('package.schema.json'));
  const asmdefSchema = ajv.compile(load('asmdef.schema.json'));
  const errors = (v) => ajv.errorsText(v.errors, { separator: '; ' });
  const validate = (v, file) => { if (!v(JSON.parse(readFileSync(join(pkg, file), 'utf8')))) fail(`${file}: ${errors(v)}`); };

  validate(packageSchema, 'package.json');
  const asmdefs = files(pkg).filter((f) => f.endsWith('.asmdef'));
  for (const f of asmdefs) validate(asmdefSchema, f);

  // The schemas must be able to fail: each of these is wrong in one way and must be refused.
  const good = JSON.parse(readFileSync(join(pkg, 'package.json'), 'utf8'));
  const badPackages = {
    'uppercase name': { ...good, name: 'com.HandRetarget' },
    'name without a dot': { ...good, name: 'handretarget' },
    'reserved com.unity. name': { ...good, name: 'com.unity.handretarget' },
    'version 1.0': { ...good, version: '1.0' },
    'unity 2020': { ...good, unity: '2020' },
    'unityRelease 11': { ...good, unityRelease: '11' },
    'no displayName': (({ displayName, ...rest }) => rest)(good),
    'misspelt property': { ...good, displayname: 'x' },
    'sample outside Samples~': { ...good, samples: [{ displayName: 'a', description: 'b', path: 'Samples/A' }] },
    'sample without description': { ...good, samples: [{ displayName: 'a', path: 'Samples~/A' }] },
  };
  for (const [what, doc] of Object.entries(badPackages))
    if (packageSchema(doc)) fail(`package schema accepts a manifest with ${what}`);
  const badAsmdefs = {
    'no name': { references: [] },
    'both include and exclude platforms': { name: 'A', includePlatforms: ['Editor'], excludePlatforms: ['Android'] },
    'unknown platform': { name: 'A', includePlatforms: ['Editr'] },
    'versionDefine without define': { name: 'A', versionDefines: [{ name: 'com.unity.xr.hands', expression: '1.1.0' }] },
    'define constraint with a space': { name: 'A', defineConstraints: ['MY SYMBOL'] },
    'misspelt property': { name: 'A', noEngineReference: true },
    'reference that is no name': { name: 'A', references: ['GUID:xyz'] },
  };
  for (const [what, doc] of Object.entries(badAsmdefs))
    if (asmdefSchema(doc)) fail(`asmdef schema accepts one with ${what}`);
  finish(`schemas: package.json and ${asmdefs.length} .asmdef files valid; ${Object.keys(badPackages).length + Object.keys(badAsmdefs).length} bad documents refused`);
}

function checkLayout() {
  const manifest = JSON.parse(readFileSync(join(pkg, 'package.json'), 'utf8'));
  const cmake = readFileSync(join(srcDir, 'CMakeLists.txt'), 'utf8');
  const m = /project\(handretarget VERSION ([0-9.]+)/.exec(cmake);
  if (!m) fail('CMakeLists.txt: no project(handretarget VERSION x.y.z)');
  else if (manifest.version !== m[1]) fail(`apps/unity/package.json: version ${manifest.version}, CMakeLists.txt's project version is ${m[1]}`);
  for (const s of manifest.samples ?? []) {
    const dir = join(pkg, s.path);
    if (!existsSync(dir) || !statSync(dir).isDirectory()) fail(`package.json: sample '${s.displayName}': ${s.path} is not a folder`);
    else if (!existsSync(join(dir, 'README.md'))) fail(`package.json: sample '${s.displayName}': ${s.path} has no README.md`);
  }
  const listed = new Set((manifest.samples ?? []).map((s) => s.path));
  if (existsSync(join(pkg, 'Samples~')))
    for (const d of readdirSync(join(pkg, 'Samples~')))
      if (!listed.has(`Samples~/${d}`)) fail(`Samples~/${d} is not listed in package.json's samples`);
  for (const f of ['README.md', 'CHANGELOG.md', 'LICENSE.md', 'Documentation~'])
    if (!existsSync(join(pkg, f))) fail(`apps/unity/${f} is missing`);
  if (!readFileSync(join(pkg, 'CHANGELOG.md'), 'utf8').includes(`[${manifest.version}]`))
    fail(`CHANGELOG.md has no entry for [${manifest.version}]`);
  // The install lines name the version; they must follow it.
  const readme = readFileSync(join(pkg, 'README.md'), 'utf8');
  for (const m of readme.matchAll(/com\.handretarget-([0-9][^ `]*?)\.tgz|\?path=\/apps\/unity#v([0-9][^ `"]*)/g))
    if ((m[1] ?? m[2]) !== manifest.version) fail(`apps/unity/README.md: '${m[0]}' names version ${m[1] ?? m[2]}, package.json has ${manifest.version}`);
  if (!readme.includes(`com.handretarget-${manifest.version}.tgz`)) fail(`apps/unity/README.md does not name com.handretarget-${manifest.version}.tgz`);

  const { defs, orphans } = assemblies();
  for (const f of orphans) fail(`${f}: in no assembly (no .asmdef in its folder or above)`);
  const names = new Map();
  for (const d of defs) {
    if (names.has(d.json.name)) fail(`${d.path}: assembly name ${d.json.name} is also ${names.get(d.json.name)}'s`);
    names.set(d.json.name, d.path);
    if (basename(d.path, '.asmdef') !== d.json.name) fail(`${d.path}: file name differs from its assembly name ${d.json.name}`);
    if (d.sources.length === 0) fail(`${d.path}: no .cs files`);
  }
  for (const d of defs)
    for (const r of d.json.references ?? [])
      if (!names.has(r) && !(r in external)) fail(`${d.path}: reference ${r} is neither a package assembly nor a known Unity one`);
  const core = defs.find((d) => d.json.name === 'HandRetarget.Runtime');
  if (!core || core.json.noEngineReferences !== true) fail('Runtime/HandRetarget.Runtime.asmdef must set noEngineReferences: true');
  finish(`layout: version ${manifest.version} agrees; ${(manifest.samples ?? []).length} samples; ${defs.length} assemblies cover every .cs`);
}

// Compiles every assembly (or those named in only, with what they reference) in dependency order
// into workDir; returns name -> dll path.
function compileAll(only = null) {
  for (const t of ['mcs', 'mono']) if (!have(t)) skip(`${t} not found (Debian: apt-get install mono-mcs mono-runtime)`);
  rmSync(workDir, { recursive: true, force: true });
  mkdirSync(workDir, { recursive: true });
  const out = (f) => join(workDir, f);
  const mcs = (args, what) => {
    const r = spawnSync('mcs', args, { encoding: 'utf8' });
    if (r.status !== 0) { fail(`${what} does not compile:\n${r.stdout}${r.stderr}`); return false; }
    return true;
  };
  const sys = ['-r:System.Numerics.dll', '-r:System.Numerics.Vectors.dll'];
  const common = ['-langversion:7.2', '-warn:4', '-warnaserror', '-nologo', '-target:library'];
  // The stand-ins, each against the engine (and editor) only.
  mcs([...common, `-out:${out('UnityEngine.dll')}`, join(stubs, 'UnityEngineStub.cs')], 'UnityEngineStub.cs');
  mcs([...common, `-r:${out('UnityEngine.dll')}`, `-out:${out('UnityEditor.dll')}`, join(stubs, 'UnityEditorStub.cs')], 'UnityEditorStub.cs');
  mcs([...common, `-r:${out('UnityEngine.dll')}`, `-out:${out('XRHandsStub.dll')}`, join(stubs, 'XRHandsStub.cs')], 'XRHandsStub.cs');
  mcs([...common, `-r:${out('UnityEngine.dll')}`, `-out:${out('InferenceEngineStub.dll')}`, join(stubs, 'InferenceEngineStub.cs')], 'InferenceEngineStub.cs');
  mcs([...common, `-r:${out('UnityEngine.dll')}`, `-r:${out('UnityEditor.dll')}`, `-out:${out('InferenceEngineOnnxEditorStub.dll')}`,
       join(stubs, 'InferenceEngineOnnxEditorStub.cs')], 'InferenceEngineOnnxEditorStub.cs');
  if (failures.length) return null;

  const { defs } = assemblies();
  const byName = new Map(defs.map((d) => [d.json.name, d]));
  const built = new Map();
  const building = new Set();
  const build = (d) => {
    if (built.has(d.json.name)) return built.get(d.json.name);
    if (building.has(d.json.name)) { fail(`${d.path}: references form a cycle`); return null; }
    building.add(d.json.name);
    const refs = [];
    for (const r of d.json.references ?? []) {
      if (byName.has(r)) { const dll = build(byName.get(r)); if (!dll) return null; refs.push(dll); }
      else for (const f of external[r] ?? []) refs.push(out(f));
    }
    if (d.json.overrideReferences) for (const p of d.json.precompiledReferences ?? []) refs.push(precompiled[p] ?? p);
    const editorOnly = (d.json.includePlatforms ?? []).length === 1 && d.json.includePlatforms[0] === 'Editor';
    if (!d.json.noEngineReferences) refs.push(out('UnityEngine.dll'));
    if (editorOnly) refs.push(out('UnityEditor.dll'));
    // Compiled as if every versionDefine's package were installed, so the gated code is checked.
    const defines = [...(d.json.defineConstraints ?? []), ...(d.json.versionDefines ?? []).map((v) => v.define)]
      .filter((s) => !s.startsWith('!')).map((s) => `-define:${s}`);
    const dll = out(`${d.json.name}.dll`);
    const args = [...common, ...sys, ...defines, ...refs.map((r) => `-r:${r}`), `-out:${dll}`, ...d.sources.map((s) => join(pkg, s))];
    building.delete(d.json.name);
    if (!mcs(args, `${d.json.name} (${d.path})`)) { built.set(d.json.name, null); return null; }
    console.log(`compiled ${d.json.name}: ${d.sources.length} files against ${refs.map((r) => basename(r)).join(', ') || 'no assembly but the .NET profile'}`);
    built.set(d.json.name, dll);
    return dll;
  };
  for (const d of defs) if (!only || only.includes(d.json.name)) build(d);
  return failures.length ? null : built;
}

function checkAssemblies() {
  const built = compileAll();
  // The core really has no engine: nothing of it may name UnityEngine.
  const core = assemblies().defs.find((d) => d.json.name === 'HandRetarget.Runtime');
  for (const s of core?.sources ?? [])
    if (/^\s*using\s+Unity/m.test(readFileSync(join(pkg, s), 'utf8'))) fail(`${s}: the engine-free core uses a Unity namespace`);
  finish(`assemblies: ${built ? built.size : 0} compiled alone`);
}

function checkNunit() {
  if (!have('nunit-console')) skip('nunit-console not found (Debian: apt-get install nunit-console libnunit-cil-dev)');
  if (!existsSync(nunitDll)) skip(`${nunitDll} not found (Debian: apt-get install libnunit-cil-dev)`);
  const tests = ['HandRetarget.Tests', 'HandRetarget.Editor.Tests'];
  const built = compileAll(tests);
  if (!built) finish('');
  let total = 0;
  for (const name of tests) {
    const xml = join(workDir, `${name}.xml`);
    const r = spawnSync('nunit-console', ['-nologo', '-noshadow', `-xml=${xml}`, built.get(name)], { encoding: 'utf8', cwd: workDir });
    process.stdout.write(r.stdout);
    if (r.status !== 0) { fail(`${name}: nunit-console exit ${r.status}\n${r.stderr}`); continue; }
    const text = readFileSync(xml, 'utf8');
    const m = /<test-results [^>]*total="(\d+)" errors="(\d+)" failures="(\d+)" not-run="(\d+)"/.exec(text);
    if (!m) { fail(`${name}: no totals in ${xml}`); continue; }
    const [, tests, errors, failed, notRun] = m.map(Number);
    console.log(`${name}: ${tests} tests, ${errors} errors, ${failed} failures, ${notRun} not run`);
    if (tests === 0) fail(`${name}: no tests ran`);
    if (errors || failed || notRun) fail(`${name}: ${errors} errors, ${failed} failures, ${notRun} not run`);
    total += tests;
  }
  finish(`nunit: ${total} tests passed`);
}

function checkTarball() {
  rmSync(workDir, { recursive: true, force: true });
  mkdirSync(workDir, { recursive: true });
  const manifest = JSON.parse(readFileSync(join(pkg, 'package.json'), 'utf8'));
  const tgz = join(workDir, `com.handretarget-${manifest.version}.tgz`);
  execFileSync('bash', [join(srcDir, 'scripts', 'package-unity.sh'), workDir], { stdio: 'inherit' });
  if (!existsSync(tgz)) { fail(`scripts/package-unity.sh wrote no ${tgz}`); finish(''); }
  const listed = execFileSync('tar', ['-tzf', tgz], { encoding: 'utf8' }).split('\n').filter((l) => l && !l.endsWith('/'));
  const expected = files(pkg).map((f) => `package/${f}`);
  const a = new Set(listed), b = new Set(expected);
  for (const f of expected) if (!a.has(f)) fail(`the tarball lacks ${f}`);
  for (const f of listed) if (!b.has(f)) fail(`the tarball has ${f}, which is not a package file`);
  if (listed.length !== a.size) fail('the tarball lists a file twice');
  const unpacked = join(workDir, 'unpacked');
  mkdirSync(unpacked);
  execFileSync('tar', ['-xzf', tgz, '-C', unpacked]);
  for (const f of files(pkg))
    if (existsSync(join(unpacked, 'package', f)) && !readFileSync(join(unpacked, 'package', f)).equals(readFileSync(join(pkg, f))))
      fail(`package/${f} in the tarball differs from apps/unity/${f}`);
  const metaCount = listed.filter((f) => f.endsWith('.meta')).length;
  if (metaCount === 0) fail('the tarball has no .meta files');
  // Packing twice gives the same bytes (no timestamps or owners of this checkout inside).
  const first = readFileSync(tgz);
  execFileSync('bash', [join(srcDir, 'scripts', 'package-unity.sh'), workDir], { stdio: 'ignore' });
  if (!first.equals(readFileSync(tgz))) fail('two runs of scripts/package-unity.sh wrote different tarballs');
  finish(`tarball: ${listed.length} files under package/ (${metaCount} .meta), identical to apps/unity, reproducible`);
}

switch (check) {
  case 'metas': checkMetas(); break;
  case 'schemas': await checkSchemas(); break;
  case 'layout': checkLayout(); break;
  case 'assemblies': checkAssemblies(); break;
  case 'nunit': checkNunit(); break;
  case 'tarball': checkTarball(); break;
  default: console.error(`error: unknown check '${check}' (metas, schemas, layout, assemblies, nunit, tarball)`); process.exit(2);
}
