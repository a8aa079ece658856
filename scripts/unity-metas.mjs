#!/usr/bin/env node
// Writes the .meta file Unity needs beside every file and folder of the Unity package
// (apps/unity), for those that have none yet, and says which it added. A git or tarball package is
// immutable in a Unity project: Unity cannot write a missing .meta there and ignores the file
// ("has no meta file, but it's in an immutable folder"), so the package ships them.
//
//   node scripts/unity-metas.mjs           add the missing ones (run it after adding a file)
//   node scripts/unity-metas.mjs --check   change nothing; exit 1 listing every problem
//   node scripts/unity-metas.mjs --prune   also delete .meta files whose file is gone
//
// The GUID of a new .meta is the MD5 of "com.handretarget/" + the package-relative path, so the
// same path always gets the same GUID. An existing .meta is never rewritten: a file moved with its
// .meta keeps its GUID, and with it every scene and prefab reference to it. Skipped, as Unity
// skips them: names starting with '.', and folders ending in '~' (Samples~, Documentation~) with
// all they contain. The package root itself has no .meta.
import { createHash } from 'node:crypto';
import { existsSync, readdirSync, readFileSync, statSync, unlinkSync, writeFileSync } from 'node:fs';
import { dirname, join, relative, resolve, sep } from 'node:path';
import { fileURLToPath } from 'node:url';

export const PACKAGE_NAME = 'com.handretarget';
export const DEFAULT_ROOT = join(dirname(fileURLToPath(import.meta.url)), '..', 'apps', 'unity');

export function guidFor(relPath) {
  return createHash('md5').update(`${PACKAGE_NAME}/${relPath}`).digest('hex');
}

function skipped(name) { return name.startsWith('.') || name.endsWith('~'); }

// Every package-relative path (POSIX separators) that needs a .meta, folders included, sorted.
export function assetPaths(root) {
  const out = [];
  const walk = (dir) => {
    for (const name of readdirSync(dir).sort()) {
      if (skipped(name) || name.endsWith('.meta')) continue;
      const full = join(dir, name);
      out.push(relative(root, full).split(sep).join('/'));
      if (statSync(full).isDirectory()) walk(full);
    }
  };
  walk(root);
  return out;
}

// Every .meta under the package outside skipped folders (package-relative, POSIX).
export function metaPaths(root) {
  const out = [];
  const walk = (dir) => {
    for (const name of readdirSync(dir).sort()) {
      if (skipped(name)) continue;
      const full = join(dir, name);
      if (statSync(full).isDirectory()) walk(full);
      else if (name.endsWith('.meta')) out.push(relative(root, full).split(sep).join('/'));
    }
  };
  walk(root);
  return out;
}

function importerBlock(relPath, isDir) {
  const common = '  externalObjects: {}\n';
  const tail = '  userData: \n  assetBundleName: \n  assetBundleVariant: \n';
  if (isDir) return 'folderAsset: yes\nDefaultImporter:\n' + common + tail;
  if (relPath === 'package.json') return 'PackageManifestImporter:\n' + common + tail;
  if (relPath.endsWith('.cs'))
    return 'MonoImporter:\n' + common + '  serializedVersion: 2\n  defaultReferences: []\n  executionOrder: 0\n' +
           '  icon: {instanceID: 0}\n' + tail;
  if (relPath.endsWith('.asmdef')) return 'AssemblyDefinitionImporter:\n' + common + tail;
  if (/\.(md|txt|json|csv|xml|yaml|html)$/.test(relPath)) return 'TextScriptImporter:\n' + common + tail;
  return 'DefaultImporter:\n' + common + tail;
}

export function metaText(relPath, isDir) {
  return `fileFormatVersion: 2\nguid: ${guidFor(relPath)}\n` + importerBlock(relPath, isDir);
}

// The GUID a .meta declares, or null.
export function readGuid(text) {
  const m = /^guid: *(\S*) *$/m.exec(text);
  return m ? m[1] : null;
}

// Problems with the package's .meta files: missing, orphaned, without a 32-hex GUID, duplicated.
export function problems(root) {
  const out = [];
  const assets = assetPaths(root);
  const wanted = new Set(assets.map((p) => p + '.meta'));
  for (const p of assets) if (!existsSync(join(root, p + '.meta'))) out.push(`${p}: no .meta (run node scripts/unity-metas.mjs)`);
  const seen = new Map();
  for (const m of metaPaths(root)) {
    if (!wanted.has(m)) { out.push(`${m}: orphaned .meta, its file or folder is gone (node scripts/unity-metas.mjs --prune deletes it)`); continue; }
    const guid = readGuid(readFileSync(join(root, m), 'utf8'));
    if (guid === null) { out.push(`${m}: no 'guid:' line`); continue; }
    if (!/^[0-9a-f]{32}$/.test(guid)) { out.push(`${m}: GUID '${guid}' is not 32 lowercase hex digits`); continue; }
    if (seen.has(guid)) out.push(`${m}: GUID ${guid} is also the GUID of ${seen.get(guid)}`);
    else seen.set(guid, m);
  }
  return out;
}

function main(args) {
  const check = args.includes('--check');
  const prune = args.includes('--prune');
  const rootArg = args.find((a) => !a.startsWith('--'));
  const root = rootArg ?? DEFAULT_ROOT;
  if (!existsSync(join(root, 'package.json'))) {
    console.error(`error: ${root}: no package.json, not a Unity package folder`);
    return 2;
  }
  if (check) {
    const found = problems(root);
    for (const p of found) console.error(`error: ${p}`);
    if (found.length === 0) console.log(`${assetPaths(root).length} files and folders, each with one .meta, GUIDs unique`);
    return found.length === 0 ? 0 : 1;
  }
  let added = 0;
  for (const p of assetPaths(root)) {
    const meta = join(root, p + '.meta');
    if (existsSync(meta)) continue;
    writeFileSync(meta, metaText(p, statSync(join(root, p)).isDirectory()), { flag: 'wx' });
    console.log(`added ${p}.meta`);
    ++added;
  }
  const wanted = new Set(assetPaths(root).map((p) => p + '.meta'));
  for (const m of metaPaths(root)) {
    if (wanted.has(m)) continue;
    if (prune) { unlinkSync(join(root, m)); console.log(`deleted orphaned ${m}`); }
    else console.log(`orphaned ${m} (its file or folder is gone; --prune deletes it)`);
  }
  console.log(added === 0 ? 'no .meta missing' : `added ${added} .meta file${added === 1 ? '' : 's'}`);
  return 0;
}

if (process.argv[1] && fileURLToPath(import.meta.url) === resolve(process.argv[1])) process.exitCode = main(process.argv.slice(2));
