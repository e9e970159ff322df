// The editor in a real browser: Debian's chromium, headless, driven by puppeteer-core.
//   node editor_test.mjs PROBEDEFORM ASSETS SCRATCH [--update-references] [--picture=PNG]
// Starts `probedeform edit` on a copy of the tentacle's rig and mesh, loads the page, picks
// the tip probe and the rotate gizmo in the panel, goes to frame 48, drags the gizmo's y ring
// with the mouse by about 30 degrees (the ring's pixels from the camera's projection of the
// gizmo), saves with the button, and checks
//  - the tentacle drawn as a shaded mesh of its triangles, the panel's switch to points;
//  - the saved key: 720 degrees plus the turn the drag makes, as TransformControls reckons
//    it from the pixels, about y (the branch kept), within 0.5 degrees; the other keys kept;
//  - the mesh at the preview's positions, with the normals of the deformed triangles;
//  - the preview's positions against `probedeform deform` of the saved rig at frame 48;
//  - screenshots (points before and after, the mesh after) against web/test/reference/
//    (a blurred mean difference).
// --picture=PNG also writes the mesh coloured by the tip's weight (the README's picture).
// Exit 77 (skipped, with the reason) where chromium or web/node_modules is absent.
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const [exe, assets, scratch] = process.argv.slice(2);
const update = process.argv.includes('--update-references');
const picture = process.argv.find((a) => a.startsWith('--picture='))?.slice('--picture='.length);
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

// A drag of the rotate gizmo's y ring (world space) that turns it by about `degrees`, and the
// turn it makes as TransformControls computes it from the pixels the mouse goes through: the
// pointer's rays met with the plane through the gizmo facing the camera (its normal the
// camera's direction), the offset from the press along y x eye (eye: from the gizmo to the
// camera), 20 / (distance to the camera) radians per unit of offset. The press is on the ring
// where its tangent is along y x eye; the path follows the ring in whole pixels until the
// turn reaches `degrees`.
const tolerance = 0.5;  // degrees, saved key against the turn the drag makes
const sub = (a, b) => a.map((v, i) => v - b[i]);
const dot = (a, b) => a.reduce((s, v, i) => s + v * b[i], 0);
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const unit = (a) => a.map((v) => v / Math.hypot(...a));
// Two frames drawn: the gizmo and the pictures as the page now is.
const drawn = (page) => page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
async function ringDrag(page, gizmo, degrees) {
  const { centre, ringRadius, camera, forward } = gizmo;
  const eye = unit(sub(camera, centre)), across = unit(cross([0, 1, 0], eye));
  const onPlane = async ([x, y]) => {
    const { origin, direction } = await page.evaluate((px, py) => window.editor.rayAt(px, py), x, y);
    const t = dot(sub(centre, origin), forward) / dot(direction, forward);
    return origin.map((o, i) => o + t * direction[i]);
  };
  const ringPixel = async (theta) => (await page.evaluate((p) => window.editor.screenPointOf(p),
    [centre[0] + ringRadius * Math.cos(theta), centre[1], centre[2] + ringRadius * Math.sin(theta)])).map(Math.round);
  // On the ring's half towards the camera (drawn, and nearer than the other rings' pickers),
  // where its tangent (-sin, 0, cos) is -(y x eye): the turn grows as theta falls.
  const theta0 = Math.atan2(-across[0], across[2]) + Math.PI;
  const path = [await ringPixel(theta0)];
  await page.mouse.move(...path[0]);
  const hovered = await page.evaluate(() => window.editor.gizmoGeometry().axis);
  const start = await onPlane(path[0]);
  const speed = 20 / Math.hypot(...sub(camera, centre));
  const turn = async (pixel) => (dot(sub(await onPlane(pixel), start), across) * speed * 180) / Math.PI;
  let made = 0;
  for (let step = 1; step <= 90 && made < degrees; ++step) {
    const pixel = await ringPixel(theta0 - (step * Math.PI) / 180);
    if (pixel[0] === path.at(-1)[0] && pixel[1] === path.at(-1)[1]) continue;
    path.push(pixel);
    made = await turn(pixel);
  }
  return { path, hovered, degrees: made };
}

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
  const answer = await fetch(new URL('api/faces', url));
  const faceBytes = Buffer.from(await answer.arrayBuffer());
  check(answer.status === 200 && faceBytes.length === 12 * 3872, `api/faces: ${answer.status}, ${faceBytes.length} bytes`);
  const faces = new Uint32Array(faceBytes.buffer, faceBytes.byteOffset, Math.floor(faceBytes.length / 4));
  const shown = await page.evaluate(() => window.editor.surface());
  check(shown.triangles === 3872 && shown.shown === 'mesh', `the tentacle is drawn as a shaded mesh of its 3,872 triangles (${shown.triangles}, ${shown.shown})`);
  check(!(await page.$eval('#display-row', (e) => e.hidden)), 'the panel offers points or mesh');
  // The pictures before and after with the points; the mesh after, at the end.
  await page.select('#display', 'points');
  check((await page.evaluate(() => window.editor.surface())).shown === 'points', 'the panel switches to points');
  const shots = {};
  shots.before = await page.screenshot({ type: 'png' });

  // The tip probe at frame 48 (its key of 720 degrees about y), the gizmo in rotate mode
  // through the panel, then the y ring dragged with the mouse.
  await page.select('#probe', '1');
  await page.select('#mode', 'rotate');
  await page.evaluate(async () => {
    window.editor.setFrame(48);
    await window.editor.idle();
  });
  await drawn(page);
  const gizmo = await page.evaluate(() => window.editor.gizmoGeometry());
  const drag = await ringDrag(page, gizmo, 30);
  check(drag.hovered === 'Y', `the mouse at (${drag.path[0]}) is over the y ring (the gizmo says ${drag.hovered})`);
  await page.mouse.down();
  for (const [x, y] of drag.path.slice(1)) await page.mouse.move(x, y);
  check(await page.evaluate(() => window.editor.gizmoGeometry().dragging), 'the gizmo is dragging');
  await page.mouse.up();
  await page.mouse.move(5, 5);  // off the gizmo: no ring highlighted in the picture
  await page.evaluate(() => window.editor.idle());
  await page.click('#save');
  await page.waitForFunction(() => document.getElementById('status').textContent.startsWith('saved'), { timeout: 10000 });
  check(await page.$eval('#status', (e) => e.textContent.endsWith('rig.json')), 'the page says it saved the rig');
  await page.evaluate(() => window.editor.idle());
  shots.after = await page.screenshot({ type: 'png' });
  const preview = await page.evaluate(() => window.editor.preview());

  const saved = JSON.parse(fs.readFileSync(rigPath, 'utf8'));
  const keys = saved.probes[1].keys;
  const last = keys.find((k) => k.frame === 48).pose.rotate;
  check(Math.abs(drag.degrees - 30) < 3, `the drag from (${drag.path[0]}) to (${drag.path.at(-1)}) turns by ${drag.degrees.toFixed(3)} degrees (aimed at 30)`);
  const off = Math.abs(last.degrees - (720 + drag.degrees));
  check(off < tolerance && Math.abs(last.axis[1] - 1) < 1e-9,
    `frame 48: ${JSON.stringify(last)} is 720 + ${drag.degrees.toFixed(3)} degrees about y (off by ${off.toExponential(1)}, within ${tolerance})`);
  check(JSON.stringify(keys[0]) === JSON.stringify({ frame: 1, pose: { rotate: { axis: [0, 1, 0], degrees: 0 } } }), 'frame 1 unchanged');
  check(saved.weights.power === 2 && saved.probes[0].name === 'base', 'what the editor did not touch is kept');

  // The mesh after the turn: the preview's positions, its normals computed again from them
  // (each vertex: the sum of its triangles' area-weighted normals, as three.js computes them).
  await page.select('#display', 'mesh');
  await drawn(page);
  const mesh = await page.evaluate(() => window.editor.surface());
  check(mesh.shown === 'mesh' && mesh.positions.length === preview.length &&
    mesh.positions.every((v, i) => v === preview[i]),
    'the mesh is drawn at the preview\'s positions');
  let normalOff = 0;
  {
    const sums = new Float64Array(mesh.positions.length);
    const at = (i) => mesh.positions.slice(3 * i, 3 * i + 3);
    for (let t = 0; t < faces.length; t += 3) {
      const [a, b, c] = [at(faces[t]), at(faces[t + 1]), at(faces[t + 2])];
      const n = cross(sub(c, b), sub(a, b));
      for (const v of faces.slice(t, t + 3)) for (let k = 0; k < 3; ++k) sums[3 * v + k] += n[k];
    }
    for (let v = 0; v < sums.length; v += 3) {
      const n = unit([sums[v], sums[v + 1], sums[v + 2]]);
      for (let k = 0; k < 3; ++k) normalOff = Math.max(normalOff, Math.abs(n[k] - mesh.normals[v + k]));
    }
  }
  check(normalOff < 1e-4, `the mesh's normals are the deformed triangles' (largest difference ${normalOff.toExponential(1)})`);
  shots.mesh = await page.screenshot({ type: 'png' });
  if (picture) {  // the README's picture: the mesh coloured by the tip's weight
    await page.select('#colour', 'weight:1');
    await page.evaluate(() => window.editor.idle());
    await drawn(page);
    const shot = await page.screenshot({ type: 'png' });
    fs.writeFileSync(picture, shot);
    console.log(`wrote ${picture} (${shot.length} bytes)`);
  }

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

  // Without triangles the page shows points: a server without api/faces (404), or one whose
  // answer is not triangles of the points (said beside the count of points). The first page
  // closed (its drawing would slow the others), the others small.
  await page.close();
  for (const [what, answer, said] of [['404', { status: 404, body: 'no such request' }, ''],
    ['an index past the points', { status: 200, body: Buffer.from(new Uint32Array([0, 1, 1938]).buffer) },
      'no surface: api/faces: 12 bytes are not triangles']]) {
    const other = await browser.newPage();
    await other.setViewport({ width: 480, height: 300 });
    other.on('pageerror', (error) => check(false, `page error (faces: ${what}): ${error.message}`));
    await other.setRequestInterception(true);
    other.on('request', (r) => (r.url().endsWith('/api/faces') ? r.respond({ contentType: 'application/octet-stream', ...answer }) : r.continue()));
    await other.goto(url);
    await other.waitForSelector('body[data-ready="true"]', { timeout: 30000 });
    const state = await other.evaluate(() => ({ ...window.editor.surface(), row: document.getElementById('display-row').hidden,
      subset: document.getElementById('subset').textContent }));
    check(state.shown === 'points' && state.triangles === 0 && state.row && state.positions.length === 3 * 1938 &&
      (said ? state.subset.includes(said) : !state.subset.includes('surface')), `faces ${what}: points, no switch ("${state.subset}")`);
    await other.close();
  }
} catch (error) {
  check(false, String(error.stack ?? error));
} finally {
  if (browser) await browser.close().catch(() => {});
  if (server && server.exitCode === null) server.kill('SIGTERM');
}
process.exit(failed ? 1 : 0);
