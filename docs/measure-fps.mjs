// Frame rate of the live view in real time (not in the browser test's virtual time),
// in Debian's headless Chromium driven by playwright-core (no browser download):
//
//   waldo view DIR --port 8765 --no-open &
//   cd "$(mktemp -d)" && npm install playwright-core@1 && \
//     node /path/to/docs/measure-fps.mjs 'http://127.0.0.1:8765/?play=1' 1280 800 8
//
// Prints, once a second, what the page reports: frames drawn per second, the timed
// frame's cost (ms) and the drawing resolution (1 = full; see docs/viewer.md).
import { chromium } from 'playwright-core';

const [url, width = '1280', height = '800', seconds = '8'] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--disable-quic',
    '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
const page = await browser.newPage({ viewport: { width: +width, height: +height } });
page.on('pageerror', (e) => console.log('page error:', e.message));
await page.goto(url);
await page.waitForFunction(() => document.body.dataset.status === 'ready');
for (let i = 0; i < +seconds; i++) {
  await page.waitForTimeout(1000);
  const s = await page.evaluate(() => JSON.parse(document.getElementById('state').textContent));
  console.log(JSON.stringify({ fps: s.fps, frame: s.frame, renderMs: s.renderMs, resolution: s.resolution }));
}
await browser.close();
