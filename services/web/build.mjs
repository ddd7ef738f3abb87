// Bundles the studio into one folder the server serves: index.html, studio.css and studio.js
// (three.js included, minified). Usage: node build.mjs --out DIR
import { createRequire } from 'node:module';
import { copyFileSync, mkdirSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const i = process.argv.indexOf('--out');
if (i < 0 || !process.argv[i + 1]) {
  console.error('usage: node build.mjs --out DIR');
  process.exit(2);
}
const out = process.argv[i + 1];
let esbuild;
try {
  esbuild = createRequire(join(here, 'package.json'))('esbuild');
} catch (e) {
  console.error(`build.mjs: esbuild is not installed in ${here}/node_modules; run 'npm ci' there (tools/setup.sh does)`);
  process.exit(1);
}
mkdirSync(out, { recursive: true });
await esbuild.build({
  entryPoints: [join(here, 'src/studio.js')],
  bundle: true,
  minify: true,
  format: 'iife',
  target: 'es2020',
  outfile: join(out, 'studio.js'),
  logLevel: 'warning',
});
copyFileSync(join(here, 'src/index.html'), join(out, 'index.html'));
copyFileSync(join(here, 'src/studio.css'), join(out, 'studio.css'));
console.log(`web studio bundled into ${out}`);
