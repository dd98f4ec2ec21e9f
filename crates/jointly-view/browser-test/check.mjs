// Opens jointly viewer pages from disk (file://) in headless Chromium and
// prints, as one JSON object on stdout, what each page exposes on
// window.jointlyViewer, its console errors, its load time, link frames at
// chosen samples and screenshot statistics. It asserts nothing itself: the
// Rust test (crates/jointly-cli/tests/view_browser.rs) compares the numbers
// with jointly's own forward kinematics and the CSVs.
//
//   node check.mjs SPEC.json
//
// SPEC: {"chromium": "/usr/bin/chromium", "pages": [{"name", "file",
//   "frames": [k…], "slider": k?, "play": bool, "shots": [{"k", "path"}], "control": bool,
//   "solver"?}], "output"?: path}
// "control" unticks the "Show" boxes one by one, recording the canvas after
// each ("toggles"); the last, with every box unticked, is the background and
// nothing else: the reference a blank screenshot is judged by.
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const spec = JSON.parse(readFileSync(process.argv[2], 'utf8'));
const profile = mkdtempSync(join(tmpdir(), 'jointly-view-chromium-'));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: spec.chromium || '/usr/bin/chromium',
  headless: true,
  viewport: { width: 1280, height: 800 },
  args: [
    '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
  ],
});

// The 3-D canvas alone (no DOM overlays) as PNG bytes.
async function canvasPNG(page) {
  const url = await page.evaluate(() => window.jointlyViewer.canvasPNG());
  return Buffer.from(url.slice(url.indexOf(',') + 1), 'base64');
}

// Pixel statistics of a PNG, computed in a blank page with a 2-D canvas.
async function pixelStats(png) {
  const page = await context.newPage();
  try {
    return await page.evaluate(async (b64) => {
      const img = new Image();
      img.src = 'data:image/png;base64,' + b64;
      await img.decode();
      const c = document.createElement('canvas');
      c.width = img.width; c.height = img.height;
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      const d = g.getImageData(0, 0, c.width, c.height).data;
      const n = d.length / 4;
      let sum = 0, sum2 = 0;
      const counts = new Map();
      for (let i = 0; i < d.length; i += 4) {
        const y = 0.299 * d[i] + 0.587 * d[i + 1] + 0.114 * d[i + 2];
        sum += y; sum2 += y * y;
        const key = (d[i] << 16) | (d[i + 1] << 8) | d[i + 2];
        counts.set(key, (counts.get(key) || 0) + 1);
      }
      let mode = 0, best = -1;
      for (const [k, v] of counts) if (v > best) { best = v; mode = k; }
      const mr = mode >> 16, mg = (mode >> 8) & 255, mb = mode & 255;
      let far = 0, checksum = 0;
      for (let i = 0; i < d.length; i += 4) {
        checksum = (checksum * 31 + d[i] * 65536 + d[i + 1] * 256 + d[i + 2]) % 2147483647;
        if (Math.abs(d[i] - mr) + Math.abs(d[i + 1] - mg) + Math.abs(d[i + 2] - mb) > 60) far++;
      }
      const mean = sum / n;
      return { width: c.width, height: c.height, variance: sum2 / n - mean * mean, farFromBackground: far / n, checksum };
    }, png.toString('base64'));
  } finally {
    await page.close();
  }
}

const results = [];
for (const p of spec.pages) {
  const page = await context.newPage();
  const consoleErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push('pageerror: ' + e.message));
  page.on('requestfailed', (r) => consoleErrors.push('request failed: ' + r.url()));
  const r = { name: p.name, consoleErrors, requests: [] };
  page.on('request', (q) => r.requests.push(q.url()));
  const t0 = Date.now();
  try {
    await page.goto(pathToFileURL(p.file).href);
    await page.waitForFunction(() => window.jointlyViewer && (window.jointlyViewer.ready || window.jointlyViewer.error), null, { timeout: 30000 });
    r.wallLoadMs = Date.now() - t0;
    Object.assign(r, await page.evaluate(() => {
      const v = window.jointlyViewer;
      return { ready: v.ready, error: v.error, pageLoadMs: v.loadMs, links: v.links, linkNames: v.linkNames, samples: v.samples, solvers: v.solvers, jointsFirst: v.joints };
    }));
    // A page with a load budget is loaded again, up to `loadAttempts` loads
    // in all, while it is over the budget; the fastest load is reported
    // (a load on a busy machine measures the machine).
    if (r.ready && p.loadBudgetMs) {
      r.loadsMs = [r.pageLoadMs];
      while (r.loadsMs.length < (p.loadAttempts || 1) && Math.min(...r.loadsMs) >= p.loadBudgetMs) {
        await page.reload();
        await page.waitForFunction(() => window.jointlyViewer && (window.jointlyViewer.ready || window.jointlyViewer.error), null, { timeout: 30000 });
        r.loadsMs.push(await page.evaluate(() => window.jointlyViewer.loadMs));
      }
      r.pageLoadMs = Math.min(...r.loadsMs);
    }
    if (r.ready) {
      // Pick the solver as a user does: its radio button in the side panel.
      if (p.solver) await page.locator(`#panel input[name=solver][value="${p.solver}"]`).check();
      r.solver = await page.evaluate(() => window.jointlyViewer.solver);
      r.jointsLast = await page.evaluate(() => { const v = window.jointlyViewer; v.seek(v.samples - 1); return { sample: v.sample, joints: v.joints }; });
      r.frames = {};
      for (const k of p.frames || []) {
        r.frames[k] = await page.evaluate((k) => { const v = window.jointlyViewer; v.seek(k); return { sample: v.sample, links: v.linkFrames(), tip: v.tip(), joints: v.joints, errors: v.errors() }; }, k);
      }
      if (p.slider !== undefined) {
        r.slider = await page.evaluate((k) => {
          const s = document.querySelector('#panel input[type=range]');
          s.value = String(k);
          s.dispatchEvent(new Event('input', { bubbles: true }));
          const v = window.jointlyViewer;
          return { value: Number(s.value), sample: v.sample, joints: v.joints, tip: v.tip() };
        }, p.slider);
      }
      if (p.play) {
        // Play at 2x from the start for ~0.6 s, pause, and check it holds. On a stalled
        // machine the run can play to its end (5 s at 2x) before the pause click, which
        // then starts it again (seen once in CI at 4x: 3.1 s between the clicks, 2.3 s on a
        // good run): such an attempt says nothing about pausing, so it is stopped and tried
        // again, three times at most.
        await page.locator('#panel select').selectOption('2');
        const button = page.locator('#panel button');
        for (let attempt = 1; attempt <= 3; attempt++) {
          await page.evaluate(() => window.jointlyViewer.seek(0));
          const started = Date.now(); // before the click: the page starts on it
          await button.click();
          await page.waitForTimeout(600);
          const playingLabel = await button.textContent();
          const wasPlaying = await page.evaluate(() => window.jointlyViewer.playing());
          const before = await page.evaluate(() => window.jointlyViewer.sample);
          await button.click();
          const elapsed = (Date.now() - started) / 1000;
          const paused = await page.evaluate(() => window.jointlyViewer.sample);
          await page.waitForTimeout(300);
          const later = await page.evaluate(() => window.jointlyViewer.sample);
          r.play = { attempt, playingLabel, wasPlaying, elapsed, paused, later, pausedLabel: await button.textContent(),
                     stillPlaying: await page.evaluate(() => window.jointlyViewer.playing()) };
          // (played to its end before the click: the click rewound it to 0 and played)
          const ranOut = r.play.stillPlaying && paused < before;
          if (!ranOut) break;
          await button.click(); // (stop the restarted run before the next attempt)
        }
        await page.locator('#panel select').selectOption('1');
      }
      r.shots = [];
      for (const s of p.shots || []) {
        await page.evaluate((k) => window.jointlyViewer.seek(k), s.k);
        await page.evaluate(() => new Promise((res) => requestAnimationFrame(() => requestAnimationFrame(res))));
        const full = await page.screenshot({ path: s.path });
        const canvas = await canvasPNG(page);
        r.shots.push({ k: s.k, path: s.path, page: await pixelStats(full), canvas: await pixelStats(canvas) });
      }
    }
    if (r.ready && p.control) {
      // Untick the "Show" boxes one by one (each must change the picture),
      // ending with the background alone.
      r.toggles = [];
      const boxes = page.locator('#panel .toggles label');
      for (let i = 0; i < await boxes.count(); i++) {
        const label = boxes.nth(i);
        await label.locator('input').uncheck();
        r.toggles.push({ label: (await label.textContent()).trim(), ...(await pixelStats(await canvasPNG(page))) });
      }
      r.control = r.toggles[r.toggles.length - 1];
    }
  } catch (e) {
    r.failure = String(e && e.message ? e.message : e);
  }
  results.push(r);
  await page.close();
}
await context.close();
rmSync(profile, { recursive: true, force: true });
const out = JSON.stringify({ results });
if (spec.output) writeFileSync(spec.output, out); else process.stdout.write(out + '\n');
