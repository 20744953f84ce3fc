#!/usr/bin/env node
// Validates glTF 2.0 files (.glb or .gltf) with the Khronos glTF validator.
//
//   npm ci --prefix tests/tools                  # once, installs the validator
//   node tests/tools/validate-gltf.mjs [--no-warnings] FILE.glb|FILE.gltf|DIR...
//
// A directory stands for every .glb and .gltf file below it.
//
// For each file prints the issue counts and every error and warning with its
// JSON pointer; infos and hints are counted but not listed.
//
// Exit status: 0 when no file has an error (warnings are allowed unless
//                --no-warnings is given),
//              1 when some file has an error (or, with --no-warnings, a
//                warning) or cannot be read,
//              2 on bad usage,
//              3 when the validator is not installed (ctest reports this as
//                a skipped test rather than a failure).

import { readdir, readFile, stat } from 'node:fs/promises';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const EXIT_ERRORS = 1;
const EXIT_USAGE = 2;
const EXIT_NOT_INSTALLED = 3;

const toolsDir = path.dirname(fileURLToPath(import.meta.url));
const SEVERITY = ['error', 'warning', 'info', 'hint'];

function usage() {
  return [
    'usage: node validate-gltf.mjs [--no-warnings] FILE.glb|FILE.gltf|DIR [...]',
    '',
    'Runs the Khronos glTF validator on each file. Exits 1 if any file has an',
    'error; warnings are listed but allowed, unless --no-warnings is given.',
  ].join('\n');
}

// Bare imports resolve from this script's folder, so this works from any
// working directory as long as tests/tools/node_modules is installed.
async function loadValidator() {
  try {
    return (await import('gltf-validator')).default;
  } catch (err) {
    if (err && err.code === 'ERR_MODULE_NOT_FOUND') {
      const prefix = path.relative(process.cwd(), toolsDir) || '.';
      console.error(
        `validate-gltf: the gltf-validator package is not installed in ${toolsDir}.\n` +
          `Install it with:  npm ci --prefix ${prefix}`,
      );
      process.exit(EXIT_NOT_INSTALLED);
    }
    throw err;
  }
}

function plural(n, word) {
  return `${n} ${word}${n === 1 ? '' : 's'}`;
}

// Validates one file; returns its error count, plus its warning count when
// warnings fail (a read or parse failure counts as one error).
async function validateFile(validator, file, warningsFail) {
  let bytes;
  try {
    bytes = await readFile(file);
  } catch (err) {
    console.log(`${file}: cannot read: ${err.message}`);
    return 1;
  }

  let report;
  try {
    report = await validator.validateBytes(new Uint8Array(bytes), {
      uri: path.basename(file),
      maxIssues: 0, // list everything
      writeTimestamp: false,
      // .gltf files may reference buffers and images next to them.
      externalResourceFunction: (uri) =>
        readFile(path.resolve(path.dirname(file), decodeURIComponent(uri))).then(
          (data) => new Uint8Array(data),
        ),
    });
  } catch (err) {
    // The validator rejects when it cannot even detect glTF or GLB.
    console.log(`${file}: not a glTF asset: ${err}`);
    return 1;
  }

  const issues = report.issues;
  console.log(
    `${file}: ${plural(issues.numErrors, 'error')}, ${plural(issues.numWarnings, 'warning')}, ` +
      `${plural(issues.numInfos, 'info')}, ${plural(issues.numHints, 'hint')}`,
  );
  for (const m of issues.messages) {
    if (m.severity > 1) continue;
    const where = m.pointer ?? (m.offset !== undefined ? `byte ${m.offset}` : '');
    console.log(`  ${SEVERITY[m.severity]} ${m.code}${where ? ` at ${where}` : ''}: ${m.message}`);
  }
  if (issues.truncated) console.log('  (the validator truncated the issue list)');
  return issues.numErrors + (warningsFail ? issues.numWarnings : 0);
}

async function main() {
  let args = process.argv.slice(2);
  if (args.includes('-h') || args.includes('--help')) {
    console.log(usage());
    return 0;
  }
  const warningsFail = args.includes('--no-warnings');
  args = args.filter((a) => a !== '--no-warnings');
  if (args.length === 0 || args.some((a) => a.startsWith('-'))) {
    console.error(usage());
    return EXIT_USAGE;
  }

  // A directory stands for every .glb and .gltf below it, in name order, so a
  // test can name a folder whose contents are only known once it has run.
  const files = [];
  for (const arg of args) {
    if ((await stat(arg).catch(() => null))?.isDirectory()) {
      const found = (await readdir(arg, { recursive: true }))
        .filter((f) => f.endsWith('.glb') || f.endsWith('.gltf'))
        .sort();
      if (found.length === 0) {
        console.error(`validate-gltf: no .glb or .gltf file under ${arg}`);
        return EXIT_ERRORS;
      }
      files.push(...found.map((f) => path.join(arg, f)));
    } else {
      files.push(arg);
    }
  }

  const validator = await loadValidator();
  let failed = 0;
  for (const file of files) {
    if ((await validateFile(validator, file, warningsFail)) > 0) ++failed;
  }
  const problems = warningsFail ? 'errors or warnings' : 'errors';
  if (files.length > 1)
    console.log(`${plural(files.length - failed, 'file')} valid, ${failed} with ${problems}`);
  return failed > 0 ? EXIT_ERRORS : 0;
}

process.exitCode = await main();
