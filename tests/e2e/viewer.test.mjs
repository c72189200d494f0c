// End-to-end test of `fvr view` in Debian's Chromium (headless, through playwright-core):
//   node viewer.test.mjs FVR_BINARY        (tests/e2e/run.sh installs playwright-core first)
// Starts the server on the blob phantom, opens the URL it prints (with its token), drives the
// page with the mouse and the controls, and checks the frames, the image filling the window as
// it is resized, numbers rounded for people, the saved PNG, the copied fvr render command, that
// the page breaks none of its Content-Security-Policy, and a clean shutdown.
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';
import { chromium } from 'playwright-core';

const BUDGET_MS = 85000;  // the whole test stays under 90 s
const binary = process.argv[2] ? path.resolve(process.argv[2]) : '';

let passed = 0, failed = 0;
let server = null;  // the fvr view process, killed whatever happens

function summary() {
  console.log(`${passed} passed, ${failed} failed`);
}

function pass(name, detail) {
  ++passed;
  console.log(`ok   ${name}${detail ? ` (${detail})` : ''}`);
}

function fail(name, err) {
  ++failed;
  const message = err instanceof Error ? err.message : String(err);
  console.log(`FAIL ${name}: ${message.split('\n')[0]}`);
}

class Abort extends Error {}

// Runs one check: its return value is printed as detail, a throw is a failure.
async function check(name, fn) {
  try {
    pass(name, await fn());
    return true;
  } catch (e) {
    fail(name, e);
    return false;
  }
}

function assert(cond, message) {
  if (!cond) throw new Error(message);
}

function withTimeout(promise, ms, what) {
  let timer;
  return Promise.race([
    promise,
    new Promise((_, reject) => {
      timer = setTimeout(() => reject(new Error(`${what}: no result within ${ms / 1000} s`)), ms);
    }),
  ]).finally(() => clearTimeout(timer));
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function freePort() {
  return new Promise((resolve, reject) => {
    const srv = net.createServer();
    srv.unref();
    srv.on('error', reject);
    srv.listen(0, '127.0.0.1', () => {
      const { port } = srv.address();
      srv.close(() => resolve(port));
    });
  });
}

const shellQuote = (s) => `'${String(s).replace(/'/g, `'\\''`)}'`;

// --- Images ------------------------------------------------------------------------------

// A PNG decoder for what fvr writes: non-interlaced grey, grey-alpha, RGB or RGBA, 8 or 16 bit.
function decodePng(buf) {
  const signature = Buffer.from([137, 80, 78, 71, 13, 10, 26, 10]);
  assert(buf.length > 8 && buf.subarray(0, 8).equals(signature), 'not a PNG file');
  let off = 8, ihdr = null;
  const idat = [];
  while (off + 8 <= buf.length) {
    const len = buf.readUInt32BE(off), type = buf.toString('latin1', off + 4, off + 8);
    const data = buf.subarray(off + 8, off + 8 + len);
    off += 12 + len;
    if (type === 'IHDR')
      ihdr = { width: data.readUInt32BE(0), height: data.readUInt32BE(4), depth: data[8],
        colour: data[9], interlace: data[12] };
    else if (type === 'IDAT') idat.push(data);
    else if (type === 'IEND') break;
  }
  assert(ihdr, 'PNG without IHDR');
  const channels = { 0: 1, 2: 3, 4: 2, 6: 4 }[ihdr.colour];
  assert(channels, `PNG colour type ${ihdr.colour} not handled`);
  assert(ihdr.depth === 8 || ihdr.depth === 16, `PNG bit depth ${ihdr.depth} not handled`);
  assert(ihdr.interlace === 0, 'interlaced PNG not handled');
  const bpp = (channels * ihdr.depth) / 8, stride = ihdr.width * bpp;
  const raw = zlib.inflateSync(Buffer.concat(idat));
  assert(raw.length >= ihdr.height * (stride + 1), 'PNG data too short');
  const out = Buffer.alloc(ihdr.height * stride);
  const zero = Buffer.alloc(stride);
  for (let y = 0; y < ihdr.height; ++y) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    const cur = out.subarray(y * stride, (y + 1) * stride);
    const prev = y > 0 ? out.subarray((y - 1) * stride, y * stride) : zero;
    for (let i = 0; i < stride; ++i) {
      const a = i >= bpp ? cur[i - bpp] : 0, b = prev[i], c = i >= bpp ? prev[i - bpp] : 0;
      let v = line[i];
      if (filter === 1) v += a;
      else if (filter === 2) v += b;
      else if (filter === 3) v += (a + b) >> 1;
      else if (filter === 4) {
        const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      } else assert(filter === 0, `PNG row filter ${filter}`);
      cur[i] = v & 255;
    }
  }
  return { width: ihdr.width, height: ihdr.height, depth: ihdr.depth, colour: ihdr.colour,
    data: out };
}

function grey8(png) {
  assert(png.colour === 0 && png.depth === 8, `expected an 8-bit grey PNG, got colour type ${png.colour}, ${png.depth} bit`);
  return png.data;
}

function stats(p) {
  let s = 0, s2 = 0;
  for (const v of p) { s += v; s2 += v * v; }
  const mean = s / p.length;
  return { mean, std: Math.sqrt(Math.max(0, s2 / p.length - mean * mean)) };
}

function meanAbsDiff(a, b) {
  assert(a.length === b.length, `frames of ${a.length} and ${b.length} pixels`);
  let s = 0;
  for (let i = 0; i < a.length; ++i) s += Math.abs(a[i] - b[i]);
  return s / a.length;
}

function mode(p) {
  const h = new Array(256).fill(0);
  for (const v of p) ++h[v];
  return h.indexOf(Math.max(...h));
}

// Centroid of the content: pixels weighted by their distance from the background grey, which
// makes it work for dense-dark (default) and dense-bright (inverted) images alike.
function centroid(p, width, background) {
  let sw = 0, sx = 0, sy = 0;
  for (let i = 0; i < p.length; ++i) {
    const w = Math.abs(p[i] - background);
    if (w <= 8) continue;
    sw += w;
    sx += w * (i % width);
    sy += w * Math.floor(i / width);
  }
  assert(sw > 0, 'no content to take the centroid of');
  return { x: sx / sw, y: sy / sw };
}

const fraction = (p, value) => p.reduce((n, v) => n + (v === value ? 1 : 0), 0) / p.length;
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];

// --- The test ----------------------------------------------------------------------------

async function main() {
  if (!binary || !fs.existsSync(binary)) {
    fail('usage: node viewer.test.mjs FVR_BINARY', `'${process.argv[2] || ''}' is not a file`);
    return;
  }
  const started = Date.now();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'fvr-e2e-'));
  let exited = null, browser = null;
  const serverLog = [];
  const pageErrors = [];
  const showServerLog = () => {
    const text = serverLog.join('').trim();
    if (text) console.log('server output:\n' + text.split('\n').slice(-20).join('\n'));
  };

  try {
    // Step 1: the server, on a free port; its URL (with the token) is its first line
    const port = await freePort();
    const base = `http://127.0.0.1:${port}`;
    server = spawn(binary, ['view', '--phantom', 'blobs', '--size-3d', '64', '--port', String(port),
      '--quiet'], { stdio: ['ignore', 'pipe', 'pipe'] });
    exited = new Promise((resolve) => {
      server.on('exit', (code, signal) => resolve({ code, signal }));
      server.on('error', (e) => resolve({ code: null, signal: null, error: e }));
    });
    let hasExited = null;
    exited.then((r) => { hasExited = r; });
    let pageUrl = null;
    server.stdout.on('data', (d) => {
      serverLog.push(d.toString());
      const m = /(http:\/\/\S+\?token=[0-9a-f]+)/.exec(serverLog.join(''));
      if (m && !pageUrl) pageUrl = m[1];
    });
    server.stderr.on('data', (d) => serverLog.push(d.toString()));

    const up = await check('server prints its URL and answers it within 30 s', async () => {
      const deadline = Date.now() + 30000;
      for (;;) {
        if (hasExited) throw new Error(`the server exited first (${JSON.stringify(hasExited.code ?? hasExited.signal ?? String(hasExited.error))})`);
        if (pageUrl) {
          assert(pageUrl.startsWith(base + '/?token='), `printed URL ${pageUrl}`);
          try {
            const res = await fetch(pageUrl, { signal: AbortSignal.timeout(2000) });
            if (res.ok) {
              const html = await res.text();
              assert(/<canvas[^>]+id="canvas"/.test(html), 'GET / is not the viewer page');
              return `${((Date.now() - started) / 1000).toFixed(1)} s`;
            }
          } catch (e) {
            if (e instanceof Error && e.message.startsWith('GET /')) throw e;
          }
        }
        if (Date.now() > deadline) throw new Error('no answer within 30 s');
        await sleep(200);
      }
    });
    if (!up) { showServerLog(); throw new Abort(); }

    await check('without the token the page is refused (403)', async () => {
      const res = await fetch(base + '/', { signal: AbortSignal.timeout(5000) });
      assert(res.status === 403, `GET / without the token: HTTP ${res.status}`);
      const csp = (await fetch(pageUrl, { signal: AbortSignal.timeout(5000) }))
        .headers.get('content-security-policy') || '';
      assert(/frame-ancestors 'none'/.test(csp), `Content-Security-Policy: ${csp}`);
      return 'HTTP 403';
    });

    await check('server serves /app.js and /style.css', async () => {
      const types = [];
      for (const p of ['/app.js', '/style.css']) {
        const res = await fetch(base + p, { signal: AbortSignal.timeout(5000) });
        assert(res.ok, `GET ${p}: HTTP ${res.status}`);
        const body = await res.text();
        assert(body.length > 100, `GET ${p}: ${body.length} bytes`);
        types.push(res.headers.get('content-type') || '?');
      }
      return types.join(', ');
    });

    // Step 2: the page, up to its first full frame
    browser = await chromium.launch({
      executablePath: '/usr/bin/chromium',
      headless: true,
      args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking',
        '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic'],
      timeout: 30000,
    });
    const context = await browser.newContext({ acceptDownloads: true,
      viewport: { width: 1280, height: 900 }, deviceScaleFactor: 1 });
    const page = await context.newPage();
    page.setDefaultTimeout(15000);
    page.on('pageerror', (e) => pageErrors.push(e.message));
    // What the Content-Security-Policy blocks is reported, not thrown: collect it
    await page.addInitScript(() => {
      window.cspViolations = [];
      document.addEventListener('securitypolicyviolation', (e) =>
        window.cspViolations.push(`${e.violatedDirective} ${e.blockedURI}`));
    });

    const pixels = () => page.evaluate(() => Array.from(window.fvrViewer.pixels()));
    const frame = () => page.evaluate(() => window.fvrViewer.lastFrame);
    const state = () => page.evaluate(() => window.fvrViewer.state());
    const settle = (what) =>
      withTimeout(page.evaluate(() => window.fvrViewer.settled()), 20000, `full frame after ${what}`);
    // The canvas's displayed box and the space the page gives it (CSS pixels), and the frame.
    const layout = () => page.evaluate(() => {
      const c = document.getElementById('canvas').getBoundingClientRect();
      const a = document.getElementById('stage-area');
      const f = window.fvrViewer.lastFrame;
      return { w: c.width, h: c.height, spaceW: a.clientWidth - 2, spaceH: a.clientHeight - 2,
        frameW: f ? f.width : 0, frameH: f ? f.height : 0, dpr: window.devicePixelRatio };
    });
    // The displayed image fills the space in one direction and fits it in the other, its aspect
    // that of the frame.
    const assertFills = (l, what) => {
      assert(l.w <= l.spaceW + 0.5 && l.h <= l.spaceH + 0.5,
        `${what}: image ${l.w} x ${l.h} overflows ${l.spaceW} x ${l.spaceH}`);
      assert(Math.abs(l.w - l.spaceW) <= 1 || Math.abs(l.h - l.spaceH) <= 1,
        `${what}: image ${l.w} x ${l.h} leaves space in ${l.spaceW} x ${l.spaceH}`);
      assert(Math.abs(l.w / l.h - l.frameW / l.frameH) < 0.01,
        `${what}: shown ${l.w} x ${l.h}, frame ${l.frameW} x ${l.frameH}`);
    };
    // Waits until the page has laid the image out for the viewport (its resize observer runs
    // after the resize) and, with `rendered`, until a full frame of the displayed size is shown.
    const laidOut = (rendered) => page.waitForFunction((r) => {
      const c = document.getElementById('canvas').getBoundingClientRect();
      const a = document.getElementById('stage-area');
      const sw = a.clientWidth - 2, sh = a.clientHeight - 2;
      const fits = c.width <= sw + 0.5 && c.height <= sh + 0.5 &&
        (Math.abs(c.width - sw) <= 1 || Math.abs(c.height - sh) <= 1);
      const f = window.fvrViewer.lastFrame;
      return fits && (!r || (f && f.level === 0 &&
        Math.abs(f.width - c.width * window.devicePixelRatio) <= 1));
    }, rendered, { timeout: 15000 });
    const canvasCentre = async () => {
      const box = await page.locator('#canvas').boundingBox();
      const scale = await page.evaluate(() => {
        const c = document.getElementById('canvas');
        return c.width / c.getBoundingClientRect().width;
      });
      return { x: box.x + box.width / 2, y: box.y + box.height / 2, scale };
    };

    const shown = await check('page loads and shows a full frame (fvrViewer.ready)', async () => {
      await page.goto(pageUrl, { waitUntil: 'load' });
      await page.waitForFunction(() => !!window.fvrViewer, null, { timeout: 10000 });
      const f = await withTimeout(page.evaluate(() => window.fvrViewer.ready), 30000,
        'fvrViewer.ready');
      assert(f && f.level === 0, `first frame level ${f && f.level}`);
      const n = (await pixels()).length;
      assert(n === f.width * f.height, `${n} pixels for ${f.width} x ${f.height}`);
      return `${f.width}x${f.height}, window ${f.window.map((v) => v.toPrecision(4)).join(',')}`;
    });
    if (!shown) { showServerLog(); throw new Abort(); }

    await check('first frame is not blank (pixel std-dev > 5)', async () => {
      const { mean, std } = stats(await pixels());
      assert(std > 5, `std-dev ${std.toFixed(2)}`);
      return `mean ${mean.toFixed(1)}, std-dev ${std.toFixed(1)}`;
    });

    await check('the image fits the window, rendered at its displayed size', async () => {
      await laidOut(true);
      const l = await layout();
      assertFills(l, 'at 1280 x 900');
      assert(l.spaceW > 600 && l.spaceH > 600, `space ${l.spaceW} x ${l.spaceH} at 1280 x 900`);
      assert(Math.abs(l.frameW - l.w * l.dpr) <= 1 && Math.abs(l.frameH - l.h * l.dpr) <= 1,
        `frame ${l.frameW} x ${l.frameH}, displayed ${l.w} x ${l.h}`);
      return `${l.frameW}x${l.frameH} in ${l.spaceW}x${l.spaceH}`;
    });

    await check('resizing the window resizes the image and its frames', async () => {
      const before = await layout(), s0 = await state();
      await page.setViewportSize({ width: 900, height: 600 });
      await laidOut(true);
      await settle('the resize');
      const after = await layout(), s1 = await state();
      assertFills(after, 'at 900 x 600');
      assert(after.h < before.h - 100, `displayed height ${before.h} -> ${after.h}`);
      assert(Math.abs(after.frameW - after.w * after.dpr) <= 1, `frame ${after.frameW}, shown ${after.w}`);
      // The same field of view in fewer pixels
      const fov0 = s0.pixel_spacing * Math.max(s0.width, s0.height);
      const fov1 = s1.pixel_spacing * Math.max(s1.width, s1.height);
      assert(Math.abs(fov1 - fov0) < 1e-9 * fov0, `field of view ${fov0} -> ${fov1}`);
      await page.setViewportSize({ width: 1280, height: 900 });
      await laidOut(true);
      await settle('the resize back');
      assertFills(await layout(), 'back at 1280 x 900');
      return `${before.w.toFixed(0)}x${before.h.toFixed(0)} -> ${after.w.toFixed(0)}x${after.h.toFixed(0)} px, frames ${before.frameW} -> ${after.frameW}`;
    });

    await check('resolution 256 gives a 256-pixel frame, shown at the window\'s size', async () => {
      await page.selectOption('#resolution', '256');
      const f = await settle('the resolution change');
      assert(Math.max(f.width, f.height) === 256, `frame ${f.width} x ${f.height}`);
      const s = await state();
      assert(s.width === f.width && s.height === f.height, 'state and frame sizes differ');
      const big = await layout();
      assertFills(big, '256 at 1280 x 900');
      await page.setViewportSize({ width: 800, height: 560 });
      await laidOut(false);
      const small = await layout();
      assertFills(small, '256 at 800 x 560');
      assert(small.frameW === f.width, `the frame changed to ${small.frameW} wide`);
      assert(small.h < big.h - 50, `displayed height ${big.h} -> ${small.h}`);
      await page.setViewportSize({ width: 1280, height: 900 });
      await laidOut(false);
      return `${f.width}x${f.height} shown ${big.h.toFixed(0)} px high, then ${small.h.toFixed(0)}`;
    });

    // Step 3: rotate, pan, window
    await check('left-drag 120 px right rotates the view (image changes)', async () => {
      const before = await pixels(), s0 = await state();
      const c = await canvasCentre();
      await page.mouse.move(c.x - 60, c.y);
      await page.mouse.down();
      await page.mouse.move(c.x + 60, c.y, { steps: 12 });
      await page.mouse.up();
      await settle('the drag');
      const after = await pixels(), s1 = await state();
      const mad = meanAbsDiff(before, after);
      const angle = Math.acos(Math.min(1, dot(s0.direction, s1.direction))) * 180 / Math.PI;
      const towardsRight = dot(s1.direction, cross(s0.direction, s0.up));
      assert(mad > 2, `mean abs difference ${mad.toFixed(2)}`);
      assert(Math.abs(angle - 60 * c.scale) < 1, `view turned ${angle.toFixed(2)} degrees, not 60`);
      assert(towardsRight > 0, 'the view direction turned left, against the pointer');
      return `mean abs difference ${mad.toFixed(1)}, turned ${angle.toFixed(1)} degrees`;
    });

    await check('shift-drag 40 px right pans (content centroid moves right 20-60 screen px)', async () => {
      const before = await pixels(), f0 = await frame(), s0 = await state();
      const bg = mode(before);
      const c0 = centroid(before, f0.width, bg);
      const c = await canvasCentre();
      await page.keyboard.down('Shift');
      await page.mouse.move(c.x - 20, c.y);
      await page.mouse.down();
      await page.mouse.move(c.x + 20, c.y, { steps: 8 });
      await page.mouse.up();
      await page.keyboard.up('Shift');
      await settle('the pan');
      const after = await pixels(), f1 = await frame(), s1 = await state();
      const c1 = centroid(after, f1.width, bg);
      const dx = c1.x - c0.x, dy = c1.y - c0.y;
      // 40 CSS pixels are 40 * scale frame pixels
      assert(dx >= 20 * c.scale && dx <= 60 * c.scale,
        `centroid moved ${dx.toFixed(1)} px right, expected ${(40 * c.scale).toFixed(1)}`);
      assert(Math.abs(dy) < 10, `centroid moved ${dy.toFixed(1)} px down`);
      const right = cross(s0.direction, s0.up);
      const moved = dot([s1.center[0] - s0.center[0], s1.center[1] - s0.center[1],
        s1.center[2] - s0.center[2]], right) / s0.pixel_spacing;
      assert(Math.abs(moved + 40 * c.scale) < 1e-6 * 40 + 1e-9, `centre moved ${moved} px along right`);
      return `centroid moved ${dx.toFixed(1)} px right, ${dy.toFixed(1)} px down`;
    });

    await check('lowering #hi changes the window (more saturated pixels)', async () => {
      const before = await pixels(), f0 = await frame(), s0 = await state();
      assert(Array.isArray(f0.window), 'the frame has no window');
      const [lo, hi] = f0.window;
      const target = lo + 0.4 * (hi - lo);
      const dense = s0.invert ? 255 : 0;
      await page.evaluate((t) => {
        const el = document.getElementById('hi');
        el.value = String(t);
        el.dispatchEvent(new Event('input', { bubbles: true }));
        el.dispatchEvent(new Event('change', { bubbles: true }));
      }, target);
      const f1 = await settle('the window change');
      const s1 = await state();
      assert(Array.isArray(s1.window) && Math.abs(s1.window[1] - target) <= 1e-9 * Math.abs(hi - lo),
        `state window ${JSON.stringify(s1.window)}, set hi ${target}`);
      assert(Array.isArray(f1.window) && f1.window[1] === s1.window[1] && f1.window[0] === s1.window[0],
        `frame window ${JSON.stringify(f1.window)}, asked ${JSON.stringify(s1.window)}`);
      const after = await pixels();
      const sat0 = fraction(before, dense), sat1 = fraction(after, dense);
      assert(sat1 > sat0 + 0.002, `saturated ${(100 * sat0).toFixed(2)} % -> ${(100 * sat1).toFixed(2)} %`);
      return `saturated ${(100 * sat0).toFixed(2)} % -> ${(100 * sat1).toFixed(2)} %`;
    });

    await check('numbers on the page are rounded for people', async () => {
      const ids = ['status', 'ms', 'fps', 'size-readout', 'view-readout', 'lo-value', 'hi-value'];
      const texts = await page.evaluate((list) =>
        list.map((id) => document.getElementById(id).textContent), ids);
      const all = texts.join(' | ');
      assert(!/\d{8,}/.test(all), `a run of 8 or more digits: ${all}`);
      for (const t of texts)
        for (const n of t.match(/\d+(\.\d+)?(e[+-]?\d+)?/g) || []) {
          const mantissa = n.split('e')[0].replace('.', '').replace(/^0+/, '');
          const significant = (n.includes('.') ? mantissa : mantissa.replace(/0+$/, '')).length;
          assert(significant <= 4, `${n} in '${t}' has ${significant} significant digits`);
        }
      // The readouts show the state's numbers, rounded
      const s = await state();
      const close = (text, x) => Math.abs(Number(text) - x) <= 5e-4 * Math.abs(x);
      const ps = /, (\S+) per px/.exec(texts[3]);
      assert(ps && close(ps[1], s.pixel_spacing), `size readout '${texts[3]}', ps ${s.pixel_spacing}`);
      const centre = /centre \(([^)]*)\)/.exec(texts[4]);
      assert(centre && centre[1].split(', ').every((t, i) => close(t, s.center[i]) ||
        Math.abs(s.center[i]) < 1e-12), `view readout '${texts[4]}', centre ${s.center}`);
      assert(close(texts[6], s.window[1]), `high window ${texts[6]}, state ${s.window[1]}`);
      // The command keeps every number exact, in its shortest form
      const command = await page.evaluate(() => window.fvrViewer.command());
      const numbers = command.match(/-?\d[\d.e+-]*/g);
      for (const n of numbers) for (const x of n.split(/,/))
        if (x) assert(String(Number(x)) === x, `'${x}' in the command is not the shortest form`);
      return texts.slice(3, 5).join('; ');
    });

    await check('the hot colour map colours the display, not the frame', async () => {
      const grey = await pixels();
      await page.selectOption('#colormap', 'hot');
      const coloured = await page.evaluate(() => {
        const c = document.getElementById('canvas');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let differ = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i] !== d[i + 1]) ++differ;
        return differ / (d.length / 4);
      });
      const after = await pixels();
      await page.selectOption('#colormap', 'gray');
      assert(coloured > 0.05, `only ${(100 * coloured).toFixed(1)} % of the pixels are coloured`);
      assert(after.length === grey.length && after.every((v, i) => v === grey[i]),
        'the colour map changed the grey frame');
      return `${(100 * coloured).toFixed(1)} % of the pixels coloured, grey frame unchanged`;
    });

    await check('the depth cue and shading toggles and sliders relight the frame', async () => {
      const before = await pixels();
      const slide = (id, value) => page.evaluate(([i, v]) => {
        const e = document.getElementById(i);
        e.value = v;
        e.dispatchEvent(new Event('input', { bubbles: true }));
        e.dispatchEvent(new Event('change', { bubbles: true }));
      }, [id, value]);
      await page.check('#depthcue');
      await slide('cue', '0.6');
      await page.check('#shading');
      await page.fill('#light', '1,-0.5,0.8');
      await page.dispatchEvent('#light', 'change');
      await slide('ambient', '0.2');
      await settle('the lighting change');
      const s = await state();
      assert(s.depth_cue === 0.6 && s.shade === '1,-0.5,0.8,0.2',
        `state depth_cue ${s.depth_cue}, shade ${s.shade}`);
      const after = await pixels();
      assert(after.length === before.length, 'the frame size changed');
      let differ = 0;
      for (let i = 0; i < after.length; ++i) if (Math.abs(after[i] - before[i]) > 2) ++differ;
      assert(differ > 0.05 * after.length, `only ${differ} of ${after.length} pixels changed`);
      return `${(100 * differ / after.length).toFixed(1)} % of the pixels changed`;
    });

    // Step 4: save and copy the command; the command must reproduce the saved PNG
    let saved = null;
    await check('Save PNG downloads fvr-view.png', async () => {
      const [download] = await Promise.all([
        page.waitForEvent('download', { timeout: 20000 }),
        page.click('#save'),
      ]);
      assert(download.suggestedFilename() === 'fvr-view.png',
        `file name ${download.suggestedFilename()}`);
      const file = path.join(tmp, 'saved.png');
      await download.saveAs(file);
      saved = fs.readFileSync(file);
      const png = decodePng(saved);
      const f = await frame();
      assert(png.width === f.width && png.height === f.height,
        `PNG ${png.width} x ${png.height}, frame ${f.width} x ${f.height}`);
      return `${saved.length} bytes, ${png.width}x${png.height}`;
    });

    await check('saved PNG has the displayed frame\'s pixels', async () => {
      assert(saved, 'nothing was saved');
      const grey = grey8(decodePng(saved));
      const shownPixels = await pixels();
      assert(grey.length === shownPixels.length, 'sizes differ');
      let differ = 0;
      for (let i = 0; i < grey.length; ++i) if (grey[i] !== shownPixels[i]) ++differ;
      assert(differ === 0, `${differ} pixels differ`);
      return `${grey.length} pixels equal`;
    });

    await check('Copy command reproduces the saved PNG with fvr render', async () => {
      await page.click('#copy');
      const command = (await page.inputValue('#command')).trim();
      assert(command === (await page.evaluate(() => window.fvrViewer.command())),
        'the #command field and fvrViewer.command() differ');
      const shape = /^fvr render (.+ )?--view-dir \S+,\S+,\S+ --up \S+,\S+,\S+ --center \S+,\S+,\S+ --size \d+x\d+ --pixel-spacing \S+ --window [^\s,]+,[^\s,]+( --invert)?( --filter \S+)?( --depth-cue \S+)?( --shade \S+)?( --tolerance \S+)? -o view\.png$/;
      assert(shape.test(command), `unexpected command: ${command}`);
      assert(!/--window auto/.test(command), 'the command has --window auto');
      assert(/ --depth-cue 0\.6 --shade 1,-0\.5,0\.8,0\.2 /.test(command),
        `the command lacks the lighting: ${command}`);
      const out = path.join(tmp, 'render.png');
      const line = shellQuote(binary) + command.slice('fvr'.length)
        .replace(/ -o view\.png$/, ` -o ${shellQuote(out)} --quiet`);
      const r = spawnSync('/bin/sh', ['-c', line], { encoding: 'utf8', timeout: 30000 });
      assert(r.status === 0, `fvr render exited ${r.status}: ${(r.stderr || '').trim()}`);
      assert(saved, 'nothing was saved to compare with');
      const rendered = fs.readFileSync(out);
      if (rendered.equals(saved)) return `identical files, ${rendered.length} bytes`;
      const a = decodePng(saved), b = decodePng(rendered);
      assert(a.width === b.width && a.height === b.height, `sizes ${a.width}x${a.height} and ${b.width}x${b.height}`);
      assert(a.colour === b.colour && a.depth === b.depth, 'PNG formats differ');
      let differ = 0;
      for (let i = 0; i < a.data.length; ++i) if (a.data[i] !== b.data[i]) ++differ;
      assert(differ === 0, `${differ} of ${a.data.length} samples differ`);
      return 'same pixels, different file bytes';
    });

    await check('no JavaScript errors in the page', async () => {
      assert(pageErrors.length === 0, pageErrors.join('; '));
    });

    await check('nothing broke the Content-Security-Policy', async () => {
      const v = await page.evaluate(() => window.cspViolations);
      assert(v.length === 0, v.join('; '));
    });

    // Step 5: a clean shutdown with the page still connected
    await check('SIGINT stops the server with exit code 0 within 5 s', async () => {
      server.kill('SIGINT');
      const r = await withTimeout(exited, 5000, 'server exit after SIGINT');
      assert(r.code === 0, `exit code ${r.code}, signal ${r.signal}`);
      return 'exit 0';
    });
  } catch (e) {
    if (!(e instanceof Abort)) fail('test harness', e);
  } finally {
    if (server && server.exitCode === null && server.signalCode === null) {
      server.kill('SIGKILL');
      await withTimeout(exited, 5000, 'server kill').catch(() => {});
    }
    if (browser) await withTimeout(browser.close(), 10000, 'browser close').catch(() => {});
    fs.rmSync(tmp, { recursive: true, force: true });
  }
}

const watchdog = setTimeout(() => {
  fail('time limit', `the test ran past ${BUDGET_MS / 1000} s`);
  if (server && server.exitCode === null && server.signalCode === null) server.kill('SIGKILL');
  summary();
  process.exit(1);  // playwright closes the browser on exit
}, BUDGET_MS);

main()
  .catch((e) => fail('test harness', e))
  .finally(() => {
    clearTimeout(watchdog);
    summary();
    process.exit(failed > 0 || passed === 0 ? 1 : 0);
  });
