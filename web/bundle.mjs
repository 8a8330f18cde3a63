// Makes the three.js bundle that `uavpursuit replay` inlines (docs/design.md "Replay"): only the parts of
// three.js the viewer uses (every `THREE.Name` in viewer/replay.js, and the OrbitControls addon), tree-shaken
// and minified by esbuild into one classic script that sets the global `__uavpThree`, gzip-compressed and
// base64-encoded (the page inflates it with the browser's DecompressionStream: a third of the bytes to read).
// Run by scripts/setup.sh after `npm ci`; writes node_modules/.uavp/three-bundle.txt (only when it changes):
// line 1 names the three.js version and the exports, which the replay checks against the viewer compiled into
// the binary; line 2 is the base64 of the gzip of the script (three.js's MIT licence text at its end).
// Usage: node web/bundle.mjs [OUT]
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const web = path.dirname(fileURLToPath(import.meta.url));
const out = process.argv[2] || path.join(web, 'node_modules', '.uavp', 'three-bundle.txt');
const require = createRequire(path.join(web, 'package.json'));
const esbuild = require('esbuild');
const version = JSON.parse(fs.readFileSync(path.join(web, 'node_modules', 'three', 'package.json'), 'utf8')).version;
const viewer = fs.readFileSync(path.join(web, 'viewer', 'replay.js'), 'utf8');
const names = [...new Set([...viewer.matchAll(/\bTHREE\.([A-Za-z_$][\w$]*)/g)].map((m) => m[1]))].filter((n) => n !== 'OrbitControls').sort();
if (names.length === 0) throw new Error('bundle: no THREE.Name in viewer/replay.js');
const entry = `export { ${names.join(', ')} } from 'three';\nexport { OrbitControls } from 'three/addons/controls/OrbitControls.js';\n`;
const r = await esbuild.build({
  stdin: { contents: entry, resolveDir: web, sourcefile: 'three-entry.js', loader: 'js' },
  bundle: true, minify: true, format: 'iife', globalName: '__uavpThree', target: 'es2020',
  legalComments: 'eof', write: false, logLevel: 'warning',
});
const exports = [...names, 'OrbitControls'].sort();
const header = `/* uavpursuit replay: three.js ${version} (MIT licence, at the end), exports ${exports.join(',')} */`;
const script = r.outputFiles[0].text;
// Deterministic: zlib's gzip header carries no time or name here, and the same text gives the same bytes.
const text = header + '\n' + zlib.gzipSync(Buffer.from(script), { level: 9 }).toString('base64') + '\n';
const old = fs.existsSync(out) ? fs.readFileSync(out, 'utf8') : null;
if (old !== text) {
  fs.mkdirSync(path.dirname(out), { recursive: true });
  fs.writeFileSync(out + '.tmp', text);
  fs.renameSync(out + '.tmp', out);
}
console.log(`bundle: three.js ${version}, ${exports.length} exports, ${(script.length / 1000).toFixed(0)} kB, ${(text.length / 1000).toFixed(0)} kB as gzip+base64 -> ${path.relative(process.cwd(), out) || out}${old === text ? ' (unchanged)' : ''}`);
