// demo.test.mjs: the paste-box page (docs/demo) in headless Chromium.
//
//   node tests/browser/demo.test.mjs SDFC_BINARY [OUT_DIR]
//
// Serves docs/demo from a small HTTP server on 127.0.0.1 and, for every
// example (BROWSER_EXAMPLES="a.sdf b.sdf" to pick), in a WebGL 2 and in a
// WebGL 1 page:
//   - pastes the snippet of `sdfc --emit-glsl X.sdf` into the text area and
//     presses Render: no compile error, an empty #log;
//   - sets the example's camera, takes the canvas pixels and compares them
//     with the CPU render of the same camera and size (256×256): at least
//     99.5% of the pixels within 8/255 per channel (tests/imgdiff.py).  The
//     page draws what a paste box can know (the distance, sdfColor, one
//     light, the background; no shadows, AO, fog or reflections), so the
//     CPU side renders the example with its camera, its first light's
//     direction and colour and its background, without those effects and
//     with materials reduced to their colour.
// And a paste that does not compile shows its log in #log, in both modes.
// Time (docs/glsl.md): the page runs the clock of a snippet whose needs line
// asks for sdfc_time; two pictures at different times differ for
// examples/animation.sdf and are equal for a still scene (the examples
// are compared with the CPU at time 0).
// Images of every run (page PNG, CPU PNG, diff on failure, a screenshot of
// the whole page) go to OUT_DIR.  Prints `N passed, M failed`.
import { createRequire } from 'node:module';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { serve } from './serve.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const DEMO = path.join(ROOT, 'docs/demo');
const SDFC = process.argv[2] || process.env.SDFC;
const OUT = path.resolve(process.argv[3] || path.join(ROOT, 'build/test-logs/browser'));
const SIZE = 256;
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic',
  '--no-first-run', '--disable-background-networking', '--disable-component-update',
  '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'];

if (!SDFC) {
  console.log('usage: node tests/browser/demo.test.mjs SDFC_BINARY [OUT_DIR]');
  process.exit(2);
}
const { chromium } = createRequire(path.join(DEMO, 'package.json'))('playwright-core');

let passed = 0;
let failed = 0;
function check(cond, what, detail = '') {
  if (cond) passed++;
  else failed++;
  console.log(`${cond ? 'ok  ' : 'FAIL'} ${what}${detail ? ': ' + detail : ''}`);
  return cond;
}

// ---- the examples and their "demo view" -----------------------------------

function vec(text) {
  const m = text && text.match(/^\s*\[([^\]]*)\]\s*$/);
  if (!m) return null;
  const v = m[1].split(',').map(Number);
  return v.every(Number.isFinite) ? v : null;
}

// The value of `key:` in the first `kind { ... }` block of the source.
function blockField(src, kind, key) {
  const block = src.match(new RegExp(`\\b${kind}\\s*\\{([^{}]*)\\}`));
  if (!block) return null;
  const f = block[1].match(new RegExp(`\\b${key}\\s*:\\s*([^;]*);`));
  return f ? f[1].trim() : null;
}

// What the page can show of a scene: its camera, its first light's
// direction and its background (sdfc's defaults where absent).
function demoView(src) {
  const noComments = src.replace(/\/\*[\s\S]*?\*\//g, '').replace(/\/\/.*$/gm, '');
  const get = (kind, key, def) => {
    const t = blockField(noComments, kind, key);
    if (t === null) return def;
    const v = key === 'fov' ? (Number.isFinite(Number(t)) ? Number(t) : null) : vec(t);
    if (v === null) throw new Error(`${kind} ${key}: '${t}' is not a literal the test can read`);
    return v;
  };
  return {
    from: get('camera', 'from', [0, 1, 5]),
    at: get('camera', 'at', [0, 0, 0]),
    fov: get('camera', 'fov', 45),
    light: get('light', 'dir', [-1, -2, -1]),
    lightColor: get('light', 'color', [1, 1, 1]),
    background: get('render', 'background', [0.7, 0.8, 1.0]),
    body: noComments.replace(/\b(camera|light|render)\s*\{[^{}]*\}/g, ''),
  };
}

// The example as the page draws it, for the CPU: same shapes and colours,
// the view above, no effects, and materials reduced to what sdfColor
// carries (no specular highlight, reflection or emission).
function demoScene(v) {
  const l = (a) => `[${a.join(', ')}]`;
  const body = v.body
    .replace(/\bspecular\s*:[^;]*;/g, 'specular: 0;')
    .replace(/\breflect\s*:[^;]*;/g, 'reflect: 0;')
    .replace(/\bemission\s*:[^;]*;/g, 'emission: [0, 0, 0];');
  return `${body}
camera { from: ${l(v.from)}; at: ${l(v.at)}; fov: ${v.fov}; }
light  { dir: ${l(v.light)}; color: ${l(v.lightColor)}; }
render { size: [${SIZE}, ${SIZE}]; background: ${l(v.background)}; bounces: 0; }
`;
}

function run(args) {
  return execFileSync(SDFC, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
}

function imgdiff(a, b, diff) {
  try {
    const out = execFileSync('python3', [path.join(ROOT, 'tests/imgdiff.py'), a, b,
      '--tol', '8', '--min-frac', '0.995', '--diff', diff], { encoding: 'utf8' });
    return { ok: true, text: out.trim() };
  } catch (e) {
    return { ok: false, text: String(e.stdout || e.message).trim() };
  }
}

// ---- the browser ----------------------------------------------------------

async function openPage(context, base, mode) {
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  const q = `?size=${SIZE}x${SIZE}${mode === 'webgl1' ? '&webgl=1' : ''}`;
  await page.goto(`${base}/index.html${q}`);
  await page.waitForFunction(() => window.sdfcDemo !== undefined, null, { timeout: 30000 });
  return { page, errors };
}

// Pastes text into the box and presses Render; the page's status and log.
async function paste(page, text) {
  await page.fill('#code', text);
  await page.click('#render');
  return page.evaluate(() => ({
    status: document.getElementById('status').textContent,
    log: document.getElementById('log').textContent,
  }));
}

async function canvasPng(page, file) {
  const url = await page.evaluate(() => window.sdfcDemo.canvas().toDataURL('image/png'));
  fs.writeFileSync(file, Buffer.from(url.split(',')[1], 'base64'));
}

async function main() {
  fs.mkdirSync(OUT, { recursive: true });
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'sdfc-browser-'));
  const server = await serve({ '/': DEMO });
  const context = await chromium.launchPersistentContext(path.join(tmp, 'profile'), {
    executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS,
    viewport: { width: 900, height: 700 },
  });
  try {
    let scenes = process.env.BROWSER_EXAMPLES
      ? process.env.BROWSER_EXAMPLES.split(/\s+/).filter(Boolean)
      : fs.readdirSync(path.join(ROOT, 'examples')).filter((f) => f.endsWith('.sdf')).sort()
        .map((f) => path.join('examples', f));
    // a quick run (SDFC_FAST=1): the first three
    if (process.env.SDFC_FAST === '1') scenes = scenes.slice(0, 3);
    // Without its modules (a copy of the page with no node_modules), the
    // page says what to run instead of staying blank.
    {
      const bare = path.join(tmp, 'bare');
      fs.mkdirSync(bare);
      for (const f of ['index.html', 'demo.js']) fs.copyFileSync(path.join(DEMO, f), path.join(bare, f));
      const plain = await serve({ '/': bare });
      const page = await context.newPage();
      await page.goto(plain.url);
      await page.waitForFunction(() => document.getElementById('log').textContent !== '', null,
        { timeout: 10000 }).catch(() => {});
      const log = await page.evaluate(() => document.getElementById('log').textContent);
      check(log.includes('could not load its modules') && log.includes('make demo'),
        'without node_modules the page says to run make demo', log.split('\n')[0]);
      await page.screenshot({ path: path.join(OUT, 'page.no-modules.png') });
      await page.close();
      await plain.close();
    }
    for (const mode of ['webgl2', 'webgl1']) {
      const { page, errors } = await openPage(context, server.url, mode);
      // (a canvas hands out only the kind of context it already has)
      const kind = await page.evaluate(() => {
        const c = window.sdfcDemo.canvas();
        return c.getContext('webgl2') ? 'webgl2' : c.getContext('webgl') ? 'webgl1' : 'none';
      });
      check(await page.evaluate(() => window.sdfcDemo.mode) === mode && kind === mode,
        `${mode}: the page runs on a ${mode} context`, kind);
      // A paste brings the scene's own view: its camera and background
      // hints are applied (nothing pinned them yet on this fresh page).
      {
        const snip = run(['--emit-glsl', path.join(ROOT, 'examples/menger.sdf')]);
        const hint = snip.match(/^\/\/ camera: from \[([^\]]*)\] at \[([^\]]*)\] fov (\S+)$/m);
        const r = await paste(page, snip);
        const cam = await page.evaluate(() => window.sdfcDemo.camera());
        const want = hint ? { from: hint[1].split(',').map(Number), at: hint[2].split(',').map(Number),
          fov: Number(hint[3]) } : null;
        const near = (a, b) => a.every((c, i) => Math.abs(c - b[i]) < 1e-4);
        check(r.status.startsWith('compiled') && want && near(cam.from, want.from) && near(cam.at, want.at) &&
          Math.abs(cam.fov - want.fov) < 1e-4,
          `${mode}: a pasted snippet is seen from its scene's camera`, JSON.stringify(cam));
      }
      for (const scene of scenes) {
        const name = path.basename(scene, '.sdf');
        const file = path.resolve(ROOT, scene);
        let snippet, view, cpu;
        try {
          snippet = run(['--emit-glsl', file]);
          view = demoView(fs.readFileSync(file, 'utf8'));
          // (examples import stdlib modules only, so the copy may live elsewhere)
          const variant = path.join(tmp, `${name}.sdf`);
          cpu = path.join(OUT, `${name}.cpu.png`);
          fs.writeFileSync(variant, demoScene(view));
          run([variant, '--size', `${SIZE}x${SIZE}`, '--quiet', '-o', cpu]);
          // the field's Lipschitz bound, which a paste does not carry: the
          // full shader of the same scene states it
          const full = run(['--emit-glsl=full', variant]);
          const lip = full.match(/const float sdfc_LIPSCHITZ = ([-+0-9.eE]+);/);
          view.lipschitz = lip ? Number(lip[1]) : 1;
          // and, when it clips rays to the scene's box as the CPU does, the box
          const box = ['LO', 'HI'].map((k) => {
            const m = full.match(new RegExp(`const vec3 sdfc_(?:BOX|BOUNDS)_${k} = vec3\\(([^)]*)\\);`));
            return m ? m[1].split(',').map(Number) : null;
          });
          view.box = box[0] && box[1] ? box : null;
        } catch (e) {
          check(false, `${mode} ${name}: sdfc`, String(e.stderr || e.message).trim().split('\n')[0]);
          continue;
        }
        const r = await paste(page, snippet);
        if (!check(r.log === '' && r.status.startsWith('compiled'), `${mode} ${name}: the snippet compiles`,
          r.log.split('\n').slice(0, 3).join(' | '))) continue;
        await page.evaluate((v) => {
          // L and the box of the CPU render (its clip box depends on the
          // camera and the image size, so it is the full shader's, not the
          // snippet's camera-free `// bounds:` hint, that matches it)
          window.sdfcDemo.setTime(0);       // the CPU render's time
          window.sdfcDemo.setView({ background: v.background, light: v.light,
            lightColor: v.lightColor, lipschitz: v.lipschitz, box: v.box || null });
          window.sdfcDemo.setCamera(v.from, v.at, v.fov);
        }, view);
        const shot = path.join(OUT, `${name}.${mode}.png`);
        await canvasPng(page, shot);
        const cmp = imgdiff(cpu, shot, path.join(OUT, `${name}.${mode}.diff.png`));
        check(cmp.ok, `${mode} ${name}: the picture matches the CPU render`, cmp.text.split('\n')[0]);
        if (scene === scenes[0]) await page.screenshot({ path: path.join(OUT, `page.${mode}.png`) });
      }

      // Time: a moving snippet runs the page's clock; at two times its
      // pictures differ, a still one's do not.
      for (const [scene, moves] of [['examples/animation.sdf', true], ['examples/sphere.sdf', false]]) {
        const name = path.basename(scene, '.sdf');
        const r = await paste(page, run(['--emit-glsl', path.join(ROOT, scene)]));
        // no clip box (the examples above pinned theirs): a moving scene has none
        await page.evaluate(() => window.sdfcDemo.setView({ box: null }));
        await page.evaluate(() => window.sdfcDemo.play());
        const t1 = await page.evaluate(() => window.sdfcDemo.time());
        await page.waitForTimeout(300);
        const t2 = await page.evaluate(() => window.sdfcDemo.time());
        const reads = await page.evaluate(() => window.sdfcDemo.moving());
        check(r.log === '' && reads === moves && t2 > t1,
          `${mode} ${name}: the page ${moves ? 'animates' : 'does not animate'} it (sdfc_time ${t1.toFixed(2)} -> ${t2.toFixed(2)})`);
        const shots = [];
        for (const t of [0, 0.5]) {
          await page.evaluate((tt) => window.sdfcDemo.setTime(tt), t);
          const file = path.join(OUT, `${name}.${mode}.time${t}.png`);
          await canvasPng(page, file);
          shots.push(fs.readFileSync(file));
        }
        check(shots[0].length > 0 && shots[0].equals(shots[1]) !== moves,
          `${mode} ${name}: the pictures at time 0 and 0.5 ${moves ? 'differ' : 'are the same'}`);
      }

      // Orbit controls: a drag across the canvas turns the camera about its
      // target and the picture follows.
      await paste(page, 'float sdf(vec3 p) { return length(p - vec3(0.6, 0.0, 0.0)) - 0.5; }\n');
      await page.evaluate(() => window.sdfcDemo.setCamera([0, 1, 5], [0, 0, 0], 45));
      const before = await page.evaluate(() => window.sdfcDemo.canvas().toDataURL('image/png'));
      const rect = await page.evaluate(() => {
        const r = window.sdfcDemo.canvas().getBoundingClientRect();
        return { x: r.x, y: r.y, w: r.width, h: r.height };
      });
      await page.mouse.move(rect.x + rect.w / 2, rect.y + rect.h / 2);
      await page.mouse.down();
      for (let k = 1; k <= 10; k++) await page.mouse.move(rect.x + rect.w / 2 + 8 * k, rect.y + rect.h / 2);
      await page.mouse.up();
      const cam = await page.evaluate(() => window.sdfcDemo.camera());
      const after = await page.evaluate(() => window.sdfcDemo.canvas().toDataURL('image/png'));
      const r0 = Math.hypot(...cam.from.map((c, i) => c - cam.at[i]));
      check(Math.abs(cam.from[0]) > 0.5 && Math.abs(r0 - Math.hypot(1, 5)) < 1e-3 && after !== before,
        `${mode}: dragging orbits the camera about its target`, `from ${cam.from.map((c) => c.toFixed(3))}`);

      // Every entry name the docs show works on the page: the snippet says
      // `// entry: NAME` and the page calls it.
      const docsEntries = [...fs.readFileSync(path.join(ROOT, 'docs/cli.md'), 'utf8')
        .matchAll(/--glsl-entry ([A-Za-z_][A-Za-z0-9_]*)/g)].map((m) => m[1])
        .filter((n) => n !== 'NAME');                    // the placeholder of the prose
      for (const name of new Set(docsEntries)) {
        const snip = run(['--emit-glsl', '--glsl-entry', name, path.join(ROOT, 'examples/torus.sdf')]);
        const re = await paste(page, snip);
        check(re.log === '' && re.status.startsWith('compiled'),
          `${mode}: --glsl-entry ${name} (docs/cli.md) compiles on the page`, re.log.split('\n')[0]);
      }
      check(docsEntries.length > 0, 'docs/cli.md shows an entry name');

      // A paste that does not compile: its log is in the page, at the
      // snippet's own line, and the last good picture stays.
      await page.evaluate(() => window.sdfcDemo.setCamera([0, 1, 5], [0, 0, 0], 45));
      const lastGood = await page.evaluate(() => window.sdfcDemo.canvas().toDataURL('image/png'));
      const bad = 'float sdf(vec3 p) {\n    return length(p) - undefined_radius;\n}\n';
      const r = await paste(page, bad);
      check(r.status.startsWith('compile error') && r.log.includes('undefined_radius'),
        `${mode}: a bad paste shows its compile log`, r.log.split('\n')[0]);
      check(/\b0?:2\b|:2:|line 2\b/.test(r.log.split('\n').find((l) => l.includes('undefined_radius')) || ''),
        `${mode}: the error is at the snippet's line 2`, r.log.split('\n')[0]);
      await page.evaluate(() => window.sdfcDemo.setCamera([0, 1, 5], [0, 0, 0], 45));
      const kept = await page.evaluate(() => window.sdfcDemo.canvas().toDataURL('image/png'));
      check(kept === lastGood, `${mode}: a bad paste keeps the last good picture`);
      await page.screenshot({ path: path.join(OUT, `page.${mode}.bad-paste.png`) });
      const good = await paste(page, 'float sdf(vec3 p) { return length(p) - 1.0; }\n');
      check(good.log === '' && good.status.startsWith('compiled'), `${mode}: a good paste clears the log`);
      check(errors.length === 0, `${mode}: no uncaught errors in the page`, errors.join(' | '));
      await page.close();
    }
  } finally {
    await context.close();
    await server.close();
    fs.rmSync(tmp, { recursive: true, force: true });
  }
  console.log(`${passed} passed, ${failed} failed`);
  process.exit(failed ? 1 : 0);
}

main().catch((e) => {
  console.log(`FAIL: ${e.stack || e}`);
  console.log(`${passed} passed, ${failed + 1} failed`);
  process.exit(1);
});
