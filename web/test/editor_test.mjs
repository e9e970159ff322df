// The editor in a real browser: Debian's chromium, headless, driven by puppeteer-core.
//   node editor_test.mjs PROBEDEFORM ASSETS SCRATCH [--update-references]
// Starts `probedeform edit` on a copy of the tentacle's rig, loads the page, turns the tip
// probe by 30 degrees about its key's axis at frame 48 (through the page's hook that takes
// the gizmo's own path: the handle turned, objectChange, the drag's end; a mouse drag of the
// gizmo's ring is not used, its pixels depend on the camera), saves, and checks
//  - the saved key: 720 + 30 degrees about y (the branch kept), every other key unchanged;
//  - the preview's positions against `probedeform deform` of the saved rig at frame 48;
//  - screenshots before and after against web/test/reference/ (a blurred mean difference).
// Exit 77 (skipped, with the reason) where chromium or web/node_modules is absent.
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const [exe, assets, scratch] = process.argv.slice(2);
const update = process.argv.includes('--update-references');
const skip = (why) => { console.log(`SKIPPED: ${why}`); process.exit(77); };
const chromium = ['/usr/bin/chromium', '/usr/bin/chromium-browser'].find((p) => fs.existsSync(p));
if (!chromium) skip('no chromium (apt-get install chromium)');
let puppeteer;
try {
  puppeteer = (await import('puppeteer-core')).default;
} catch {
  skip('no puppeteer-core in web/node_modules (npm ci in web/)');
}

fs.rmSync(scratch, { recursive: true, force: true });
fs.mkdirSync(scratch, { recursive: true });
const rigPath = path.join(scratch, 'rig.json');
fs.copyFileSync(path.join(assets, 'rigs/tentacle_swirl.json'), rigPath);
const input = path.join(assets, 'tentacle.ply');

let server = null, browser = null, failed = false;
const check = (ok, what) => {
  console.log(`${ok ? 'ok' : 'FAILED'}: ${what}`);
  if (!ok) failed = true;
};

try {
  server = spawn(exe, ['edit', rigPath, input], { stdio: ['ignore', 'ignore', 'pipe'] });
  const url = await new Promise((resolve, reject) => {
    let log = '';
    const timer = setTimeout(() => reject(new Error(`no URL from edit within 20 s: ${log}`)), 20000);
    server.stderr.on('data', (chunk) => {
      log += chunk;
      const found = log.match(/open (http:\/\/127\.0\.0\.1:\d+\/[0-9a-f]{32}\/)/);
      if (found) { clearTimeout(timer); resolve(found[1]); }
    });
    server.on('exit', (code) => reject(new Error(`edit exited with ${code}: ${log}`)));
  });

  browser = await puppeteer.launch({
    executablePath: chromium, headless: true,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-gpu'],
  });
  const page = await browser.newPage();
  await page.setViewport({ width: 960, height: 600 });
  page.on('pageerror', (error) => check(false, `page error: ${error.message}`));
  await page.goto(url);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 30000 });
  check((await page.$eval('#subset', (e) => e.textContent)).includes('1,938 points'), 'the page says how many points it shows');
  await page.evaluate(() => window.editor.idle());
  const shots = {};
  shots.before = await page.screenshot({ type: 'png' });

  await page.evaluate(async () => {
    window.editor.select(1);
    window.editor.setFrame(48);
    await window.editor.idle();
    window.editor.rotateSelected([0, 1, 0], 30);
    await window.editor.idle();
    await window.editor.save();
  });
  shots.after = await page.screenshot({ type: 'png' });
  const preview = await page.evaluate(() => window.editor.preview());
  check(await page.$eval('#status', (e) => e.textContent.startsWith('saved')), 'the page says it saved');

  const saved = JSON.parse(fs.readFileSync(rigPath, 'utf8'));
  const keys = saved.probes[1].keys;
  const last = keys.find((k) => k.frame === 48).pose.rotate;
  check(Math.abs(last.degrees - 750) < 1e-6 && Math.abs(last.axis[1] - 1) < 1e-9, `frame 48: ${JSON.stringify(last)} is 750 degrees about y`);
  check(JSON.stringify(keys[0]) === JSON.stringify({ frame: 1, pose: { rotate: { axis: [0, 1, 0], degrees: 0 } } }), 'frame 1 unchanged');
  check(saved.weights.power === 2 && saved.probes[0].name === 'base', 'what the editor did not touch is kept');

  const out = path.join(scratch, 'deformed.xyz');
  const run = spawnSync(exe, ['deform', rigPath, input, '-o', out, '--frame', '48', '--backend', 'simd', '--quiet']);
  check(run.status === 0, `probedeform deform of the saved rig: ${run.stderr}`);
  const reference = fs.readFileSync(out, 'utf8').trim().split('\n').filter((l) => !l.startsWith('#'))
    .flatMap((l) => l.trim().split(/\s+/).slice(0, 3).map(Number));
  let largest = 0;
  for (let i = 0; i < reference.length; ++i) largest = Math.max(largest, Math.abs(reference[i] - preview[i]));
  check(reference.length === preview.length && largest < 1e-5, `preview = deform at frame 48 (largest difference ${largest})`);

  // Screenshots: each blurred by a 4x reduction, then the mean difference of the channels.
  for (const [name, shot] of Object.entries(shots)) {
    const file = path.join(here, 'reference', `${name}.png`);
    fs.writeFileSync(path.join(scratch, `${name}.png`), shot);
    if (update || !fs.existsSync(file)) {
      fs.writeFileSync(file, shot);
      console.log(`wrote ${file}`);
      continue;
    }
    const difference = await page.evaluate(async (a, b) => {
      const load = (data) => new Promise((resolve) => {
        const image = new Image();
        image.onload = () => resolve(image);
        image.src = `data:image/png;base64,${data}`;
      });
      const pixels = (image) => {
        const canvas = document.createElement('canvas');
        canvas.width = image.width / 4;
        canvas.height = image.height / 4;
        const context = canvas.getContext('2d');
        context.drawImage(image, 0, 0, canvas.width, canvas.height);
        return context.getImageData(0, 0, canvas.width, canvas.height).data;
      };
      const [pa, pb] = [pixels(await load(a)), pixels(await load(b))];
      let sum = 0;
      for (let i = 0; i < pa.length; ++i) sum += Math.abs(pa[i] - pb[i]);
      return sum / pa.length / 255;
    }, fs.readFileSync(file).toString('base64'), Buffer.from(shot).toString('base64'));
    check(difference < 0.01, `screenshot ${name} against ${path.relative(process.cwd(), file)}: mean difference ${difference.toFixed(4)}`);
  }
  if (Buffer.from(shots.before).equals(Buffer.from(shots.after))) check(false, 'the picture changed after the turn');
} catch (error) {
  check(false, String(error.stack ?? error));
} finally {
  if (browser) await browser.close().catch(() => {});
  if (server && server.exitCode === null) server.kill('SIGTERM');
}
process.exit(failed ? 1 : 0);
