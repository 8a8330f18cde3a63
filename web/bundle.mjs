// Makes the three.js bundle that `uavpursuit replay` inlines (docs/design.md "Replay"): only the parts of
// three.js the viewer uses (every `THREE.Name` in viewer/replay.js, and the OrbitControls addon), tree-shaken
// and minified by esbuild into one classic script that sets the global `__uavpThree`. Run by scripts/setup.sh
// after `npm ci`; writes node_modules/.uavp/three-bundle.js (only when its text changes). Its first line names
// the three.js version and the exports, which the replay checks against the viewer compiled into the binary.
// Usage: node web/bundle.mjs [OUT]
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const web = path.dirname(fileURLToPath(import.meta.url));
const out = process.argv[2] || path.join(web, 'node_modules', '.uavp', 'three-bundle.js');
const require = createRequire(path.join(web, 'package.json'));
const esbuild = require('esbuild');
const version = JSON.parse(fs.readFileSync(path.join(web, 'node_modules', 'three', 'package.json'), 'utf8')).version;
const viewer = fs.readFileSync(path.join(web, 'viewer', 'replay.js'), 'utf8');
const names = [...new Set([...viewer.matchAll(/\bTHREE\.([A-Za-z_$][\w$]*)/g)].map((m) => m[1]))].sort();
if (names.length === 0) throw new Error('bundle: no THREE.Name in viewer/replay.js');
const entry = `export { ${names.join(', ')} } from 'three';\nexport { OrbitControls } from 'three/addons/controls/OrbitControls.js';\n`;
const r = await esbuild.build({
  stdin: { contents: entry, resolveDir: web, sourcefile: 'three-entry.js', loader: 'js' },
  bundle: true, minify: true, format: 'iife', globalName: '__uavpThree', target: 'es2020',
  legalComments: 'eof', write: false, logLevel: 'warning',
});
const exports = [...names, 'OrbitControls'].sort();
const header = `/* uavpursuit replay: three.js ${version} (MIT licence, at the end), exports ${exports.join(',')} */\n`;
const text = header + r.outputFiles[0].text;
const old = fs.existsSync(out) ? fs.readFileSync(out, 'utf8') : null;
if (old !== text) {
  fs.mkdirSync(path.dirname(out), { recursive: true });
  fs.writeFileSync(out + '.tmp', text);
  fs.renameSync(out + '.tmp', out);
}
console.log(`bundle: three.js ${version}, ${exports.length} exports, ${(text.length / 1000).toFixed(0)} kB -> ${path.relative(process.cwd(), out) || out}${old === text ? ' (unchanged)' : ''}`);
