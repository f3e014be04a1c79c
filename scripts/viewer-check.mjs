// Drives the `cylstereo view` page in headless Chromium (Debian's, through playwright-core;
// no browser is downloaded) for tests/view_cli.rs.
//
//   node scripts/viewer-check.mjs BASE_URL OUT_DIR SCENARIO...
//
// Scenarios (each writes OUT_DIR/NAME.png, the canvas, and OUT_DIR/NAME.json, the page state):
//   mono, anaglyph, sbs  the view at ?mode=…&yaw=30&pitch=10&fov=80
//   6dof, 6dof-moved     the mesh from the capture point, then after holding D (walk right)
//   empty                the page's message (OUT_DIR/empty.json: {message, visible})
//   xr                   WebXR through IWER's emulated Meta Quest 3 (stereo on): the canvas
//                        while presenting, and each eye's matrices
// CHROMIUM overrides the browser binary (default /usr/bin/chromium), VIEW_SIZE=WxH the page;
// PAGE_SHOTS=1 also saves NAME.page.png, the whole page with its toolbar (README screenshots).
import { chromium } from 'playwright-core';
import { readFileSync, writeFileSync, existsSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, join } from 'node:path';

const [base, out, ...scenarios] = process.argv.slice(2);
const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
if (!existsSync(executablePath)) {
  console.error(`${executablePath} not found: apt-get install chromium (done by .ci/run)`);
  process.exit(2);
}
const require = createRequire(import.meta.url);
const iwer = readFileSync(join(dirname(require.resolve('iwer/package.json')), 'build/iwer.min.js'), 'utf8');

const browser = await chromium.launch({
  executablePath,
  headless: true,
  args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist', '--no-sandbox'],
});
// The canvas is about VIEW_SIZE (default 480x320; the toolbar takes the rest of the page).
const [vw, vh] = (process.env.VIEW_SIZE || '480x320').split('x').map(Number);
const VIEW = { width: vw, height: vh };
const QUERY = 'yaw=30&pitch=10&fov=80';

async function page(initScript) {
  const context = await browser.newContext({ viewport: { width: VIEW.width, height: VIEW.height + 40 }, deviceScaleFactor: 1 });
  const p = await context.newPage();
  const logs = [];
  p.on('console', (m) => logs.push(`${m.type()}: ${m.text()}`));
  p.on('pageerror', (e) => logs.push(`pageerror: ${e}`));
  if (initScript) await p.addInitScript({ content: initScript });
  return { p, logs };
}

const getState = (p) => p.evaluate(() => window.cylstereoViewer.state());

async function waitFrames(p, n) {
  const start = (await getState(p)).frames;
  await p.waitForFunction((s) => window.cylstereoViewer.state().frames >= s, start + n, { timeout: 20000 });
}

async function ready(p, logs, url) {
  await p.goto(url);
  try {
    await p.waitForFunction(() => window.cylstereoViewer && (window.cylstereoViewer.state().ready || window.cylstereoViewer.state().error), null, { timeout: 30000 });
  } catch (e) {
    throw new Error(`${url} never got ready: ${e}\n${logs.join('\n')}`);
  }
  const s = await getState(p);
  if (s.error) throw new Error(`${url}: ${s.error}\n${logs.join('\n')}`);
  await waitFrames(p, 3);
}

// The canvas's own pixels (its drawing buffer, kept by preserveDrawingBuffer), not a page
// screenshot: while presenting, the emulator sizes the buffer apart from the element.
async function shot(p, name) {
  const url = await p.evaluate(() => window.cylstereoViewer.snapshot());
  writeFileSync(join(out, `${name}.png`), Buffer.from(url.split(',')[1], 'base64'));
  if (process.env.PAGE_SHOTS) await p.screenshot({ path: join(out, `${name}.page.png`) });
  writeFileSync(join(out, `${name}.json`), JSON.stringify(await getState(p)));
}

try {
  for (const sc of scenarios) {
    if (sc === 'mono' || sc === 'anaglyph' || sc === 'sbs') {
      const { p, logs } = await page();
      await ready(p, logs, `${base}/?mode=${sc}&${QUERY}`);
      await shot(p, sc);
      await p.context().close();
    } else if (sc === '6dof') {
      const { p, logs } = await page();
      await ready(p, logs, `${base}/?mode=6dof&yaw=0&pitch=-10&fov=80`);
      await shot(p, '6dof');
      await p.locator('canvas').click();
      await p.keyboard.down('KeyD');
      await p.waitForTimeout(500);
      await p.keyboard.up('KeyD');
      await waitFrames(p, 3);
      await shot(p, '6dof-moved');
      await p.context().close();
    } else if (sc === 'empty') {
      const { p } = await page();
      await p.goto(`${base}/`);
      await p.waitForSelector('#message.shown', { timeout: 30000 });
      const message = await p.locator('#message').textContent();
      const visible = await p.locator('#message').isVisible();
      writeFileSync(join(out, 'empty.json'), JSON.stringify({ message, visible }));
      await p.context().close();
    } else if (sc === 'xr') {
      const install = `${iwer}
        const device = new IWER.XRDevice(IWER.metaQuest3);
        device.stereoEnabled = true;
        device.installRuntime({ forceInstall: true });`;
      const { p, logs } = await page(install);
      await ready(p, logs, `${base}/?mode=mono`);
      const button = p.locator('#VRButton');
      await button.waitFor({ timeout: 10000 });
      const label = await button.textContent();
      if (!/ENTER VR/i.test(label)) throw new Error(`VR button says "${label}"\n${logs.join('\n')}`);
      await button.click();
      await p.waitForFunction(() => window.cylstereoViewer.state().presenting, null, { timeout: 20000 });
      await waitFrames(p, 5);
      await shot(p, 'xr');
      await p.context().close();
    } else {
      throw new Error(`unknown scenario ${sc}`);
    }
  }
} finally {
  await browser.close();
}
