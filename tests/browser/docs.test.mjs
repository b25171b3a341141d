// The documentation in the product (issue #25, item 10): the page's links
// open docs.html, which renders docs/*.md with marked, its figures loaded
// from /docs/figures, its links between documents kept inside the viewer;
// a preset's claims link to its section of the reproduction; the API
// reference is rendered from /api/openapi.json, one entry per operation.
import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';

import { artifacts, launchBrowser, serverForTests, watchConsole } from './harness.mjs';

const shared = serverForTests();

test('docs/reproduction.md opens from the page with its figures', { timeout: 120000 }, async () => {
  const browser = await launchBrowser({ width: 1280, height: 900 });
  try {
    const page = await browser.context.newPage();
    const { problems } = watchConsole(page);
    await page.goto(shared.server.base);
    const href = await page.getAttribute('nav.docs a:has-text("reproduction")', 'href');
    assert.equal(href, '/docs.html?doc=reproduction.md');
    await page.goto(`${shared.server.base}${href}`);
    await page.waitForSelector('main.doc h1');
    assert.equal(await page.textContent('main.doc h1'), "Reproduction of the paper's figures");
    // Tables and code are rendered, not shown as markdown.
    assert.ok(await page.locator('main.doc table').count() >= 3);
    assert.equal(await page.locator('main.doc p:has-text("| ---")').count(), 0);
    // Every figure loads (lazy images: scroll each into view first).
    const images = await page.locator('main.doc img').count();
    assert.ok(images >= 4, `${images} figures`);
    for (let i = 0; i < images; i += 1) {
      const img = page.locator('main.doc img').nth(i);
      await img.scrollIntoViewIfNeeded();
      await page.waitForFunction((el) => el.complete, await img.elementHandle());
      const w = await img.evaluate((el) => el.naturalWidth);
      assert.ok(w > 0, `figure ${await img.getAttribute('src')} did not load`);
    }
    // Links to other documents stay in the viewer.
    const mdLinks = await page.$$eval('main.doc a[href]', (as) => as.map((a) => a.getAttribute('href'))
      .filter((h) => /\.md(#|$)/.test(h) && !h.startsWith('/docs.html')));
    assert.deepEqual(mdLinks, []);
    mkdirSync(artifacts, { recursive: true });
    await page.screenshot({ path: join(artifacts, 'docs-reproduction.png') });
    assert.deepEqual(problems, []);
  } finally {
    await browser.close();
  }
});

test("a preset's claims link to its section, and the API reference lists every operation",
  { timeout: 120000 }, async () => {
    const browser = await launchBrowser({ width: 1024, height: 900 });
    try {
      const page = await browser.context.newPage();
      const { problems } = watchConsole(page);
      await page.goto(shared.server.base);
      await page.waitForFunction(() => document.querySelectorAll('#preset option').length > 0);
      await page.selectOption('#preset', 'panels4-C');
      const href = await page.getAttribute('#preset-reproduces a', 'href');
      assert.equal(href, '/docs.html?doc=reproduction.md&section=panels4');
      await page.goto(`${shared.server.base}${href}`);
      await page.waitForSelector('main.doc h3.target');
      assert.match(await page.textContent('main.doc h3.target'), /^panels4 \(m2\/m1 = 8/);

      await page.goto(`${shared.server.base}/docs.html?api`);
      await page.waitForSelector('main.doc .api-op');
      const doc = (await shared.call('GET', '/api/openapi.json')).body;
      let operations = 0;
      for (const item of Object.values(doc.paths)) {
        for (const m of ['get', 'post', 'put', 'patch', 'delete']) operations += item[m] ? 1 : 0;
      }
      assert.equal(await page.locator('main.doc .api-op').count(), operations);
      const frames = page.locator('#get-apisessionsidframes');
      assert.match(await frames.textContent(), /MJPEG/);
      assert.ok(await frames.locator('td code:has-text("pace")').count() === 1);
      assert.deepEqual(problems, []);
    } finally {
      await browser.close();
    }
  });
