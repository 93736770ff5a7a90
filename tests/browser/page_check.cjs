// Opens a shared page in headless Chromium (playwright-core) from file:// with every
// non-file request aborted, waits for the 3D viewer's `load` event and reports what the
// page shows, as JSON on stdout. Run by tests/share.rs:
//   node page_check.cjs SPEC.json
// SPEC: { web_dir, chromium, page, screenshot?, print_screenshot?, pdf?, view?: {
//   target: [x, y, z] (glTF, Y-up), radius_m, fov_deg, paint_prefix } }
'use strict';
const fs = require('fs');
const path = require('path');

async function main() {
  const spec = JSON.parse(fs.readFileSync(process.argv[2], 'utf8'));
  const { chromium } = require(path.join(spec.web_dir, 'node_modules', 'playwright-core'));
  const browser = await chromium.launch({
    executablePath: spec.chromium,
    headless: true,
    args: [
      '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    ],
  });
  const out = { blocked: [], console_errors: [], dialogs: [], page_errors: [] };
  try {
    const context = await browser.newContext({ viewport: { width: 1100, height: 900 } });
    await context.route('**/*', (route) => {
      const url = route.request().url();
      if (url.startsWith('file:') || url.startsWith('data:') || url.startsWith('blob:')) {
        return route.continue();
      }
      out.blocked.push(url);
      return route.abort();
    });
    const page = await context.newPage();
    page.on('dialog', (d) => { out.dialogs.push(d.message()); d.dismiss(); });
    page.on('pageerror', (e) => out.page_errors.push(String(e)));
    page.on('console', (m) => { if (m.type() === 'error') out.console_errors.push(m.text()); });
    const t0 = Date.now();
    await page.goto('file://' + path.resolve(spec.page));
    await page.waitForFunction(
      () => document.body.dataset.modelLoaded === 'true' || document.body.dataset.modelError,
      null, { timeout: 30000 });
    out.load_ms = Date.now() - t0;
    out.loaded = await page.evaluate(() => document.body.dataset.modelLoaded === 'true');
    out.model_error = await page.evaluate(() => document.body.dataset.modelError || null);
    out.xss = await page.evaluate(() => window.__xss === undefined ? null : String(window.__xss));
    out.title = await page.title();
    out.text = await page.evaluate(() => document.body.innerText);
    out.cells = await page.evaluate(() => {
      const get = (sel) => Array.from(document.querySelectorAll(sel));
      const summary = {};
      get('#summary td[data-field]').forEach((td) => { summary[td.dataset.field] = td.textContent; });
      const configs = get('#configs tr[data-config]').map((tr) => {
        const row = {};
        tr.querySelectorAll('td[data-field]').forEach((td) => { row[td.dataset.field] = td.textContent; });
        return row;
      });
      const steps = get('ol.steps li[data-config]').map((li) => li.textContent);
      return { summary, configs, steps };
    });
    out.materials = await page.evaluate(() => {
      const v = document.getElementById('viewer');
      return v.model ? v.model.materials.map((m) => m.name) : [];
    });
    out.animations = await page.evaluate(() => document.getElementById('viewer').availableAnimations);
    if (spec.screenshot) {
      await page.screenshot({ path: spec.screenshot, fullPage: true });
    }
    if (spec.print_screenshot) {
      await page.emulateMedia({ media: 'print' });
      await page.setViewportSize({ width: 794, height: 1123 });
      await page.screenshot({ path: spec.print_screenshot, fullPage: true });
      out.print_height = await page.evaluate(() => document.documentElement.scrollHeight);
      await page.emulateMedia({ media: 'screen' });
      await page.setViewportSize({ width: 1100, height: 900 });
    }
    if (spec.pdf) {
      await page.pdf({ path: spec.pdf, format: 'A4', printBackground: true });
    }
    if (spec.view) {
      const v = spec.view;
      out.view = await page.evaluate(async (v) => {
        const mv = document.getElementById('viewer');
        mv.style.width = '600px';
        mv.style.height = '600px';
        mv.scrollIntoView();
        for (const m of mv.model.materials) {
          if (m.name.startsWith(v.paint_prefix)) {
            m.pbrMetallicRoughness.setBaseColorFactor([1, 0, 1, 1]);
            m.setEmissiveFactor([1, 0, 1]);
          }
        }
        mv.setAttribute('min-camera-orbit', 'auto 0deg 0.1m');
        mv.setAttribute('max-camera-orbit', 'auto 180deg 100m');
        mv.setAttribute('min-field-of-view', '5deg');
        mv.setAttribute('interpolation-decay', '1');
        mv.cameraTarget = v.target.map((c) => c + 'm').join(' ');
        mv.cameraOrbit = '0deg 0.5deg ' + v.radius_m + 'm';
        mv.fieldOfView = v.fov_deg + 'deg';
        mv.jumpCameraToGoal();
        await new Promise((r) => setTimeout(r, 300));
        await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
        await new Promise((r) => setTimeout(r, 300));
        const rect = mv.getBoundingClientRect();
        return { x: rect.x, y: rect.y, width: rect.width, height: rect.height,
                 fov: mv.getFieldOfView(), orbit: mv.getCameraOrbit(), target: mv.getCameraTarget() };
      }, v);
      await page.screenshot({
        path: v.screenshot,
        clip: { x: out.view.x, y: out.view.y, width: out.view.width, height: out.view.height },
      });
    }
  } finally {
    await browser.close();
  }
  process.stdout.write(JSON.stringify(out));
}

main().catch((e) => { process.stderr.write(String(e && e.stack || e) + '\n'); process.exit(1); });
