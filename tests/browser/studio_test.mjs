// The web studio in headless Chromium (Debian's) driven by playwright-core, against a real
// `effort serve --http` on 127.0.0.1 with a tiny model trained here: the page loads the model's
// regions, generates a motion, draws it (the canvas is not blank and changes between frames),
// plays it (the frame counter advances), fills the measured-effort table, shows the server's
// message for a bad value (frames 5000), downloads a valid .npy, opens it again, and compares
// two effort levels side by side, shows per-step progress from server-sent events, opens a BVH,
// edits it region by region (original and edit side by side) and transfers its effort onto a
// prompt; against a server with a bearer token the page asks for it, says
// why a wrong one was refused, and opens with the right one. Screenshots are kept under --artifacts.
// Usage: node studio_test.mjs --effort BIN --samples DIR --experiment YAML --web DIR
//          --modules DIR (where playwright-core is installed) --artifacts DIR [--chromium PATH]
import { spawn, spawnSync } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';

const arg = (name, fallback) => {
  const i = process.argv.indexOf('--' + name);
  if (i >= 0 && process.argv[i + 1]) return process.argv[i + 1];
  if (fallback !== undefined) return fallback;
  console.error(`studio_test: --${name} is required`);
  process.exit(2);
};
const effort = arg('effort'), artifacts = arg('artifacts'), chromiumPath = arg('chromium', '/usr/bin/chromium');
const { chromium } = createRequire(join(resolve(arg('modules')), 'package.json'))('playwright-core');
mkdirSync(artifacts, { recursive: true });

let passed = 0, failed = 0;
function check(name, cond, detail = '') {
  if (cond) passed++;
  else {
    failed++;
    console.log(`FAILED: ${name} ${detail}`);
  }
}

function run(...args) {
  const p = spawnSync(effort, args, { encoding: 'utf8' });
  if (p.status !== 0) throw new Error(`effort ${args.join(' ')} failed:\n${p.stdout}\n${p.stderr}`);
}

const tmp = mkdtempSync(join(tmpdir(), 'effort_studio_'));
let server, browser;
try {
  run('data', 'prepare', '--source', arg('samples'), '--out', `${tmp}/data`);
  run('train', arg('experiment'), `data.root=${tmp}/data`, 'denoiser.dim=32', 'text.dim=16', 'train.vae.steps=4', 'train.denoiser.steps=4',
      'train.vae.batch_size=4', 'train.denoiser.batch_size=4', 'train.crop_frames=48', 'train.threads=1', '--run-dir', `${tmp}/run`);
  // `effort serve --http` on a port of its own choosing, read back from its output.
  const serve = async (...extra) => {
    const student = extra[0] === 'student';
    if (student) extra = extra.slice(1);
    const child = spawn(effort, ['serve', '--run', student ? `${tmp}/student` : `${tmp}/run`, '--address', 'none', '--http', '127.0.0.1:0', '--web-dir', arg('web'), ...extra],
                        { stdio: ['ignore', 'pipe', 'inherit'] });
    const port = await new Promise((resolve, reject) => {
      let out = '';
      child.stdout.on('data', (d) => {
        out += d;
        const m = /http on port (\d+)/.exec(out);
        if (m) resolve(Number(m[1]));
      });
      child.on('exit', (code) => reject(new Error(`effort serve exited with ${code}: ${out}`)));
      setTimeout(() => reject(new Error('effort serve did not report its port in 60 s')), 60000);
    });
    return { child, port };
  };
  let port;
  ({ child: server, port } = await serve());

  browser = await chromium.launch({
    executablePath: chromiumPath,
    headless: true,
    // WebGL on the CPU (SwiftShader); no calls out of this closed machine.
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-background-networking',
           '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic'],
  });
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 }, acceptDownloads: true });
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(`http://127.0.0.1:${port}/`);
  const status = page.getByTestId('status');
  await page.waitForFunction(() => document.querySelector('[data-testid=status]').textContent === 'ready', null, { timeout: 30000 });
  const sliders = await page.locator('[data-testid^=effort-]').count();
  check('one effort slider per region of the model', sliders === 7, `${sliders}`);
  check('a DDIM run offers no live mode and no refine', await page.getByTestId('live-box').isHidden() && await page.getByTestId('refine').isHidden());

  // Pixels of the 3D view: how many are coloured (the bones are coloured by region; the floor's
  // grid and the background are grey, and how much grid shows moves with the following camera,
  // so counting all non-background pixels cannot tell a drawn figure from a closer floor), and a
  // hash of the whole image.
  const pixels = () => page.evaluate(() => {
    const c = document.querySelector('[data-testid=viewport]');
    const off = document.createElement('canvas');
    off.width = c.width;
    off.height = c.height;
    const g = off.getContext('2d');
    g.drawImage(c, 0, 0);
    const d = g.getImageData(0, 0, off.width, off.height).data;
    let coloured = 0, hash = 2166136261;
    for (let i = 0; i < d.length; i += 4) {
      if (Math.max(d[i], d[i + 1], d[i + 2]) - Math.min(d[i], d[i + 1], d[i + 2]) > 60) coloured++;
      hash = Math.imul(hash ^ (d[i] | (d[i + 1] << 8) | (d[i + 2] << 16)), 16777619) >>> 0;
    }
    return { coloured, hash, total: d.length / 4 };
  });
  const empty = await pixels();
  // Range inputs take a value and an input event, as a drag would give them.
  const setRange = (testid, v) => page.getByTestId(testid).evaluate((el, value) => {
    el.value = value;
    el.dispatchEvent(new Event('input', { bubbles: true }));
  }, String(v));

  // Each absolute field shows the range the run's training data holds.
  const range = await page.getByTestId('peak-left_upper').getAttribute('title');
  check('the absolute peak field shows the training range', /training data: peak up to \d/.test(range || ''), range);

  await page.getByTestId('prompt').fill('a person waves both hands');
  await page.getByTestId('frames').fill('40');
  await page.getByTestId('seed').fill('7');
  await page.getByTestId('steps').fill('4');
  await setRange('effort-left_upper', 1.3);
  await page.getByTestId('generate').click();
  await page.waitForFunction(() => /^A: 40 frames/.test(document.querySelector('[data-testid=status]').textContent), null, { timeout: 60000 });
  check('generation reports its frames', /^A: 40 frames/.test(await status.textContent()));
  const bar = () => page.getByTestId('progress').evaluate((p) => ({ value: p.value, max: p.max, steps: p.dataset.steps }));
  let prog = await bar();
  check('the progress bar took one event per DDIM step', prog.value === 4 && prog.max === 4 && prog.steps === '4', JSON.stringify(prog));

  const known = await page.getByTestId('vocabulary').locator('button').allTextContents();
  check('the known vocabulary is offered', known.includes('person') && !known.includes('<unk>'), known.join(' '));
  // A word the run never saw is named under the prompt, rather than silently ignored; every word
  // named is one the offered vocabulary lacks.
  const shown = async () => page.getByTestId('unknown-words').locator('mark').allTextContents();
  let unknown = await shown();
  check('only words outside the vocabulary are named', unknown.every((w) => !known.includes(w)), unknown.join(','));
  await page.getByTestId('prompt').fill('a person waves both hands xylophonically');
  await page.getByTestId('generate').click();
  await page.waitForFunction(() => [...document.querySelectorAll('[data-testid=unknown-words] mark')].some((m) => m.textContent === 'xylophonically'), null, { timeout: 60000 });
  unknown = await shown();
  check('the unknown word is named', unknown.includes('xylophonically') && unknown.every((w) => !known.includes(w)), unknown.join(','));
  // A prompt of known words only: the warning goes.
  await page.getByTestId('prompt').fill(known.slice(0, 4).join(' '));
  await page.getByTestId('generate').click();
  await page.waitForFunction(() => document.querySelector('[data-testid=unknown-words]').hidden, null, { timeout: 60000 });
  check('the warning goes for a prompt of known words', await page.getByTestId('unknown-words').isHidden());
  await page.getByTestId('prompt').fill('a person waves both hands');
  await page.getByTestId('generate').click();
  await page.waitForFunction(() => /^A: 40 frames/.test(document.querySelector('[data-testid=status]').textContent), null, { timeout: 60000 });

  const rows = page.getByTestId('measured').locator('tbody tr');
  check('the measured table has one row per region', (await rows.count()) === 7, `${await rows.count()}`);
  const lu = await page.locator('[data-testid=measured] tbody tr[data-region=left_upper] td').allTextContents();
  check('the table holds requested and measured numbers for A', lu.length === 9 && lu.slice(1, 5).every((t) => Number.isFinite(Number(t))), lu.join('|'));
  // Each requested value says how it was asked: the slider moved is a scale, the others are
  // the overall scale (or held at the reference under the effort term).
  const asked = await page.locator('[data-testid=measured] tbody tr td[data-asked]').evaluateAll((tds) => tds.map((td) => td.dataset.asked));
  check('requested cells say how they were asked', asked.length === 14 && asked.filter((a) => a === 'scale').length === 2 &&
        asked.every((a) => ['scale', 'overall', 'held'].includes(a)), asked.join(','));

  // Frames advance while playing; paused, two frames differ and neither is blank.
  const f0 = Number(await page.getByTestId('frame').textContent());
  await page.waitForTimeout(700);
  const f1 = Number(await page.getByTestId('frame').textContent());
  check('the frame counter advances while playing', f1 !== f0, `${f0} -> ${f1}`);
  await page.getByTestId('play').click();
  const scrubTo = async (f) => {
    await setRange('scrub', f);
    await page.waitForFunction((want) => document.querySelector('[data-testid=frame]').textContent === String(want), f);
  };
  await scrubTo(0);
  const a = await pixels();
  await scrubTo(30);
  const b = await pixels();
  console.log(`viewport: ${a.coloured} coloured pixels at frame 0, ${empty.coloured} before generating, of ${a.total}`);
  check('the viewport is not blank', a.coloured > empty.coloured + 200 && a.coloured > 0.002 * a.total,
        `coloured ${a.coloured} vs ${empty.coloured} before`);
  check('the picture changes between two frames', a.hash !== b.hash, `${a.hash}`);
  await page.screenshot({ path: join(artifacts, 'studio-generated.png') });

  // The server's own message for a value out of range.
  await page.getByTestId('frames').fill('5000');
  await page.getByTestId('generate').click();
  await page.waitForFunction(() => document.querySelector('[data-testid=status]').classList.contains('error'), null, { timeout: 30000 });
  const message = await status.textContent();
  check('frames 5000 shows the server\'s message', /INVALID_ARGUMENT \(HTTP 400\)/.test(message) && /5000 is outside the allowed range/.test(message), message);
  await page.screenshot({ path: join(artifacts, 'studio-error.png') });

  // The download is a valid .npy of the motion's shape.
  const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId('download-npy').click()]);
  const saved = join(artifacts, 'motion_A.npy');
  await download.saveAs(saved);
  const npy = readFileSync(saved);
  const header = npy.subarray(10, 10 + npy.readUInt16LE(8)).toString('latin1');
  check('the download is a .npy', npy.subarray(0, 6).equals(Buffer.from([0x93, 0x4e, 0x55, 0x4d, 0x50, 0x59])), npy.subarray(0, 8).toString('hex'));
  check('the .npy holds 40 x 22 x 3 float32', /'descr': '<f4'/.test(header) && /'shape': \(40, 22, 3\)/.test(header) && npy.length === 10 + header.length + 40 * 66 * 4, header);

  // Two effort levels side by side: the same prompt and seed at 0.7 (A) and 1.3 (B).
  await page.getByTestId('frames').fill('40');
  await page.getByTestId('compare').click();
  await page.waitForFunction(() => /^B: 40 frames/.test(document.querySelector('[data-testid=status]').textContent), null, { timeout: 120000 });
  const both = await page.locator('[data-testid=measured] tbody tr[data-region=root] td').allTextContents();
  check('A and B are both in the table', both.slice(1).every((t) => Number.isFinite(Number(t))), both.join('|'));
  const reqA = Number(both[1]), reqB = Number(both[5]);
  check('B asked for more peak than A (1.3 vs 0.7)', reqB > reqA * 1.5, `${reqA} ${reqB}`);
  await scrubTo(20);
  await page.screenshot({ path: join(artifacts, 'studio-compare.png') });

  // The one steering rule (framework/motion/effort_request.h): a slider moved back to 1 names its
  // region at scale 1, as `--region right_upper=1` does; the untouched ones stay unnamed.
  await page.getByTestId('reset').click();
  await setRange('effort-right_upper', 1.5);
  await setRange('effort-right_upper', 1);
  await page.getByTestId('slot').selectOption('A');
  await page.getByTestId('generate').click();
  await page.waitForFunction(() => /^A: 40 frames/.test(document.querySelector('[data-testid=status]').textContent), null, { timeout: 60000 });
  // Each row's first two cells that say how they were asked are A's requested peak and collective.
  const namedAt1 = await page.locator('[data-testid=measured] tbody tr').evaluateAll((trs) => trs.flatMap((tr) =>
    [...tr.querySelectorAll('td[data-asked]')].slice(0, 2).map((td) => `${tr.dataset.region}:${td.dataset.asked}`)));
  check('a slider moved back to 1 names its region at scale 1', namedAt1.filter((a) => a === 'right_upper:scale').length === 2 &&
        namedAt1.filter((a) => a.endsWith(':scale')).length === 2, namedAt1.join(','));

  // A local .npy opens in the chosen slot, with its measured effort.
  await page.getByTestId('slot').selectOption('B');
  await page.getByTestId('load-motion').setInputFiles(saved);
  await page.waitForFunction(() => /^B: motion_A\.npy, 40 frames/.test(document.querySelector('[data-testid=status]').textContent), null, { timeout: 30000 });
  check('a local .npy opens', true);
  await page.getByTestId('load-motion').setInputFiles({ name: 'bad.npy', mimeType: 'application/octet-stream', buffer: Buffer.from('not numpy') });
  await page.waitForFunction(() => document.querySelector('[data-testid=status]').classList.contains('error'), null, { timeout: 10000 });
  check('a bad .npy is named in the status', /bad\.npy: not a \.npy file/.test(await status.textContent()), await status.textContent());

  // A BVH opens as the run reads it; edited with the left arm at 1.5x its own effort, the rest
  // kept, A (as the model reads it) and the edit B play side by side.
  await page.getByTestId('slot').selectOption('A');
  await page.getByTestId('load-motion').setInputFiles(join(arg('samples'), 'dataset-1_bow_old_001.bvh'));
  await page.waitForFunction(() => /^A: dataset-1_bow_old_001\.bvh, \d+ frames/.test(document.querySelector('[data-testid=status]').textContent), null, { timeout: 30000 });
  check('a BVH opens', true);
  await page.getByTestId('reset').click();
  await page.getByTestId('prompt').fill('a person bows');
  await setRange('effort-left_upper', 1.5);
  await page.getByTestId('strength').fill('0.5');
  check('keep the regions not named is on by default', await page.getByTestId('keep-unnamed').isChecked());
  await page.getByTestId('edit').click();
  await page.waitForFunction(() => /^B: edit of A/.test(document.querySelector('[data-testid=status]').textContent) ||
                                   document.querySelector('[data-testid=status]').classList.contains('error'), null, { timeout: 60000 });
  const edited = await status.textContent();
  check('the edit reports the untouched regions against A', /^B: edit of A.*the regions not named are [\d.]+ cm from A.*feet slide [\d.]+ mm\/frame/.test(edited), edited);
  prog = await bar();
  check('the edit\'s progress counts its denoised steps (2 of 4 at strength 0.5)', prog.value === 2 && prog.max === 2 && prog.steps === '2', JSON.stringify(prog));
  const captions = await page.evaluate(() => [document.getElementById('caption-A').textContent, document.getElementById('caption-B').textContent]);
  check('A is shown as the model reads it beside its edit', /as the model reads it/.test(captions[0]) && /^B: edit of A/.test(captions[1]), captions.join(' | '));
  const editAsked = await page.locator('[data-testid=measured] tbody tr').evaluateAll((trs) => trs.flatMap((tr) =>
    [...tr.querySelectorAll('td[data-asked]')].map((td) => `${tr.dataset.region}:${td.dataset.asked}`)));
  check('the edited region was asked a scale and the others were held', editAsked.length === 14 &&
        editAsked.filter((x) => x.startsWith('left_upper:')).every((x) => x.endsWith(':scale')) &&
        editAsked.filter((x) => !x.startsWith('left_upper:')).every((x) => x.endsWith(':held')), editAsked.join(','));
  await scrubTo(10);
  await page.screenshot({ path: join(artifacts, 'studio-edit.png') });

  // A's effort onto another prompt: every region asked an absolute value.
  await page.getByTestId('prompt').fill('a person waves both hands');
  await page.getByTestId('transfer').click();
  await page.waitForFunction(() => /^B: transfer of A/.test(document.querySelector('[data-testid=status]').textContent) ||
                                   document.querySelector('[data-testid=status]').classList.contains('error'), null, { timeout: 60000 });
  check('the transfer lands in B', /^B: transfer of A's effort onto "a person waves both hands"/.test(await status.textContent()), await status.textContent());
  const moved = await page.locator('[data-testid=measured] tbody tr').evaluateAll((trs) => trs.flatMap((tr) =>
    [...tr.querySelectorAll('td[data-asked]')].map((td) => td.dataset.asked)));
  check('a transfer asks every region an absolute value', moved.length === 14 && moved.every((x) => x === 'absolute'), moved.join(','));
  await page.getByTestId('transfer-relative').check();
  await page.getByTestId('transfer').click();
  await page.waitForFunction(() => document.querySelector('[data-testid=status]').classList.contains('error'), null, { timeout: 30000 });
  check('a relative transfer without A\'s text shows the server\'s message', /INVALID_ARGUMENT.*source_prompt/.test(await status.textContent()), await status.textContent());
  check('no script errors on the page', errors.length === 0, errors.join('; '));

  // A few-step student: the page regenerates as a slider is dragged, and refines at its most steps.
  server.kill('SIGTERM');
  run('distill', '--run', `${tmp}/run`, '--run-dir', `${tmp}/student`, 'train.distill.steps=4', 'train.distill.batch_size=4',
      'train.threads=1');
  ({ child: server, port } = await serve('student'));
  const live = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  live.on('pageerror', (e) => errors.push(e.message));
  await live.goto(`http://127.0.0.1:${port}/`);
  await live.waitForFunction(() => document.querySelector('[data-testid=status]').textContent === 'ready', null, { timeout: 30000 });
  check('a student says what it is', /a few-step student: 4 of at most 4 steps/.test(await live.locator('#model').textContent()), await live.locator('#model').textContent());
  check('and offers live mode and refine', await live.getByTestId('live-box').isVisible() && await live.getByTestId('refine').isVisible());
  await live.getByTestId('prompt').fill('a person waves both hands');
  await live.getByTestId('frames').fill('48');
  // A drag: ten moves of one slider in quick succession.
  await live.getByTestId('effort-left_upper').evaluate(async (el) => {
    for (let i = 1; i <= 10; i++) {
      el.value = String(1 + 0.05 * i);
      el.dispatchEvent(new Event('input', { bubbles: true }));
      await new Promise((r) => setTimeout(r, 5));
    }
  });
  await live.waitForFunction(() => /\(live, 4 steps\)/.test(document.querySelector('[data-testid=status]').textContent), null, { timeout: 30000 });
  const answers = Number(await live.getByTestId('status').getAttribute('data-live'));
  check('a drag regenerates, debounced: fewer answers than moves', answers >= 1 && answers < 10, `${answers}`);
  const liveRow = await live.locator('[data-testid=measured] tbody tr[data-region=left_upper] td').allTextContents();
  check('the measured table follows the live answer', liveRow.length === 9 && liveRow.slice(1, 5).every((t) => Number.isFinite(Number(t))), liveRow.join('|'));
  const liveRequest = await live.evaluate(() => document.querySelector('[data-testid=status]').textContent);
  check('the live answer is the dragged request', /A \(live, 4 steps\): 48 frames/.test(liveRequest), liveRequest);
  await live.getByTestId('refine').click();
  await live.waitForFunction(() => /^A: 48 frames/.test(document.querySelector('[data-testid=status]').textContent), null, { timeout: 30000 });
  check('refine samples at the most steps, step by step', (await live.getByTestId('progress').getAttribute('data-steps')) === '4',
        await live.getByTestId('progress').getAttribute('data-steps'));
  await live.screenshot({ path: join(artifacts, 'studio-live.png') });
  check('no script errors on the student page', errors.length === 0, errors.join('; '));

  // A server that requires a bearer token: the page asks for it and says why it was refused.
  server.kill('SIGTERM');
  writeFileSync(`${tmp}/token`, 'studio-s3cret\n');
  ({ child: server, port } = await serve('--token-file', `${tmp}/token`));
  const locked = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  locked.on('pageerror', (e) => errors.push(e.message));
  await locked.goto(`http://127.0.0.1:${port}/`);
  const lockedStatus = () => locked.getByTestId('status').textContent();
  await locked.waitForFunction(() => /bearer token/.test(document.querySelector('[data-testid=status]').textContent), null, { timeout: 30000 });
  let said = await lockedStatus();
  check('without a token the page asks for one and says why', /this server requires a bearer token/.test(said) && /UNAUTHENTICATED \(HTTP 401\)/.test(said), said);
  check('the token field is marked and focused', await locked.evaluate(() => document.activeElement.id === 'token' && document.getElementById('token').hasAttribute('aria-invalid')));
  await locked.getByTestId('token').fill('wrong-token');
  await locked.getByTestId('token').dispatchEvent('change');
  await locked.waitForFunction(() => /refused this bearer token/.test(document.querySelector('[data-testid=status]').textContent), null, { timeout: 30000 });
  said = await lockedStatus();
  check('a wrong token is refused, saying so', /UNAUTHENTICATED \(HTTP 401\)/.test(said), said);
  await locked.getByTestId('token').fill('studio-s3cret');
  await locked.getByTestId('token').dispatchEvent('change');
  await locked.waitForFunction(() => document.querySelector('[data-testid=status]').textContent === 'ready', null, { timeout: 30000 });
  check('the right token opens the model', (await locked.locator('[data-testid^=effort-]').count()) === 7);
  check('and the token field is no longer marked', !(await locked.evaluate(() => document.getElementById('token').hasAttribute('aria-invalid'))));
  await locked.screenshot({ path: join(artifacts, 'studio-token.png') });
  check('no script errors on the token page', errors.length === 0, errors.join('; '));
} catch (e) {
  failed++;
  console.log(`FAILED: ${e.stack || e}`);
} finally {
  if (browser) await browser.close();
  if (server) server.kill('SIGTERM');
  rmSync(tmp, { recursive: true, force: true });
}
console.log(`${passed} passed, ${failed} failed (screenshots in ${artifacts})`);
process.exit(failed ? 1 : 0);
