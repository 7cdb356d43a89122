// Builds dist/skyform-viewer.min.js: the viewer and the parts of three.js it uses, as ONE
// classic (non-module) minified script that skyform embeds into replay.html. Run with
// `npm ci && npm run build` in this folder; commit dist/ (the Rust build never runs npm).
import { build } from 'esbuild';
import { copyFileSync, readFileSync, statSync } from 'node:fs';

const three = JSON.parse(readFileSync('node_modules/three/package.json', 'utf8')).version;
await build({
  entryPoints: ['src/main.js'],
  bundle: true,
  minify: true,
  format: 'iife',
  target: 'es2020',
  legalComments: 'eof',
  banner: { js: `/* skyform replay viewer; bundles three.js ${three} (MIT, see THREE-LICENSE.txt) */` },
  outfile: 'dist/skyform-viewer.min.js',
});
copyFileSync('node_modules/three/LICENSE', 'dist/THREE-LICENSE.txt');
const size = statSync('dist/skyform-viewer.min.js').size;
console.log(`dist/skyform-viewer.min.js: ${size} bytes (three.js ${three})`);
