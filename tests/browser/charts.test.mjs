// The charts of the page as an instrument (issue 25, item 7; item 8's one
// place for parameters), in headless Chromium: every chart saves as PNG (a
// PNG of the chart's canvas size, under a title) and as SVG (vector: one
// path per shown series in its colour, axes whose labels carry units, a
// legend, a title), the occupation chart shows how to zoom and draws "left
// and right" as two panels that zoom together, the velocity plot has one
// colour per species, a legend of at most four entries and a few decades of
// y, no label of the page is plain "v_x^rms", and a session made from an
// edited preset is titled so. Screenshots at 1024 and 1920 px in
// $GRAN_ARTIFACTS. Environment: tests/browser/harness.mjs.
import assert from 'node:assert/strict';
import { mkdirSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';

import { artifacts, launchBrowser, serverForTests, watchConsole } from './harness.mjs';

const shared = serverForTests(['--default-session', 'none']);
const call = (...args) => shared.call(...args);

const LIGHT = '#1f4080';
const HEAVY = '#111111';

/** Clicks `selector` and resolves with the download: {name, bytes}. */
async function download(page, selector) {
  // The button's own click(), not the mouse at its place: the page reflows
  // while the status line and the analyses update, and a moved button is missed.
  const [d] = await Promise.all([page.waitForEvent('download', { timeout: 15000 }),
    page.$eval(selector, (b) => b.click())]);
  return { name: d.suggestedFilename(), bytes: readFileSync(await d.path()) };
}

/** A PNG's width and height from its IHDR chunk (after the signature). */
function pngSize(bytes) {
  assert.deepEqual([...bytes.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a],
    'the PNG signature');
  assert.equal(bytes.subarray(12, 16).toString('latin1'), 'IHDR');
  return { width: bytes.readUInt32BE(16), height: bytes.readUInt32BE(20) };
}

/**
 * An SVG download parsed by the browser's XML parser: {error, width, title,
 * lines: [{label, stroke, dash}], points: [{label, fill, stroke, n}], bars,
 * axisLabels, legend, cells: [{regime, fill}]}.
 */
function readSvg(page, text) {
  return page.evaluate((t) => {
    const doc = new DOMParser().parseFromString(t, 'image/svg+xml');
    const root = doc.documentElement;
    const q = (sel) => [...doc.querySelectorAll(sel)];
    return {
      error: doc.querySelector('parsererror')?.textContent ?? (root.localName === 'svg' ? null : root.localName),
      width: Number(root.getAttribute('width')),
      title: [...(doc.querySelector('text.title')?.children ?? [])].map((l) => l.textContent).join(' ') || null,
      lines: q('path.series').map((p) => ({ label: p.dataset.label, stroke: p.getAttribute('stroke'),
        dash: p.getAttribute('stroke-dasharray'), d: (p.getAttribute('d') ?? '').length })),
      points: q('g.series.points').map((g) => ({ label: g.dataset.label, fill: g.getAttribute('fill'),
        stroke: g.getAttribute('stroke'), n: g.querySelectorAll('circle').length })),
      bars: q('g.series.bars rect').length,
      axisLabels: q('.axis-label').map((e) => e.textContent),
      legend: q('.legend-entry text').map((e) => e.textContent),
      cells: q('rect.cell').map((r) => ({ regime: r.dataset.regime, fill: r.getAttribute('fill') })),
    };
  }, text);
}

/** Waits until `sid`'s run ends. */
async function waitIdle(sid) {
  for (let i = 0; i < 1200; i++) {
    const s = await call('GET', `/api/sessions/${sid}`);
    if (s.body.state !== 'running') return s.body;
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error(`${sid} still runs after 120 s`);
}

// An axis label names its unit in parentheses: "(cycles)", "(erg per collision)", "(0 to 1)".
const HAS_UNIT = /\([^()]+\)/;

test('the page charts: save as PNG and SVG, units, zoom, two panels, the velocity plot, edited titles',
  { timeout: 300000 }, async (t) => {
    const browser = await launchBrowser({ width: 1400, height: 1200 });
    let page = await browser.context.newPage();
    const seen = watchConsole(page);
    mkdirSync(artifacts, { recursive: true });
    try {
      await page.goto(`${shared.server.base}/`);
      await page.waitForFunction(() => document.querySelectorAll('#preset option').length > 0);

      // --- one place for parameters: the form says it creates, the sliders
      // say they change the running session, and an edited preset is titled so.
      assert.match(await page.textContent('#form-note'), /new.*session.*Create session.*change nothing/s);
      await page.selectOption('#preset', 'panels4-C');
      await page.fill('#params [data-path="box.width"]', '36');
      await page.fill('#params [data-path="drive.frequency"]', '45');
      await page.dispatchEvent('#params', 'input');
      await page.click('#create');
      await page.waitForFunction(() => window.granserve?.sessionId);
      const sid = await page.evaluate(() => window.granserve.sessionId);
      await page.waitForFunction(() => /edited/.test(document.getElementById('session-title').textContent));
      const title = await page.textContent('#session-title');
      assert.match(title, /panels4-C, edited: (Lₓ, ν|ν, Lₓ)( ·|$)/, `title "${title}"`);
      assert.equal(await page.isVisible('#live-note'), true, 'the sliders say what they change');
      assert.match(await page.textContent('#live-note'), /sliders change.*this.*session/s);
      // The server keeps the config; the title is read off it against the preset.
      const info = await call('GET', `/api/sessions/${sid}`);
      assert.equal(info.body.config.box.width, 36);
      assert.equal(info.body.config.drive.frequency, 45);

      // A live change (through the API, as a script or another tab sends it)
      // shows in the title too: the page follows the server's config.
      assert.equal((await call('PATCH', `/api/sessions/${sid}/config`,
        { restitution: { r: 0.8 } })).status, 200);
      await page.waitForFunction(() => /edited: .*\br\b/.test(document.getElementById('session-title').textContent),
        null, { timeout: 10000 });

      // An unedited preset keeps its plain name.
      const plain = await call('POST', '/api/sessions', { preset: 'panels4-C', sample_every: 1 });
      assert.equal(plain.status, 201);

      // Run the edited session: 3000 cycles, then its chart.
      assert.equal((await call('POST', `/api/sessions/${sid}/run`, { cycles: 3000, wait: true, timeout: 120 })).status, 200);
      await page.waitForFunction(() => window.granserve.points >= 2000, null, { timeout: 60000 });

      // --- the occupation chart: a zoom hint, PNG and SVG.
      assert.equal(await page.isVisible('.chart-tools .zoom-hint'), true);
      assert.match(await page.textContent('.chart-tools .zoom-hint'), /drag.*zoom.*double-click/i);
      const chart = await page.evaluate(() => {
        const u = window.granserveCharts.occupation()[0];
        return { width: u.ctx.canvas.width, height: u.ctx.canvas.height, css: u.width,
          strokes: u.series.slice(1).map((s) => s.stroke(u, 1)), x: u.axes[0].label, y: u.axes[1].label };
      });
      assert.match(chart.x, /\(cycles\)/);
      assert.match(chart.y, /\(grains\)/);
      let png = await download(page, '.chart-tools .save-png');
      assert.equal(png.name, `granserve-${sid}-occupation-left.png`);
      let size = pngSize(png.bytes);
      assert.equal(size.width, chart.width, 'the PNG is as wide as the chart canvas');
      assert.ok(size.height > chart.height, `PNG ${size.height} px high: the chart's ${chart.height} and a title`);
      let svgFile = await download(page, '.chart-tools .save-svg');
      assert.equal(svgFile.name, `granserve-${sid}-occupation-left.svg`);
      let svg = await readSvg(page, svgFile.bytes.toString('utf8'));
      assert.equal(svg.error, null);
      assert.equal(svg.width, chart.css);
      assert.match(svg.title, new RegExp(`Session ${sid} \\(panels4-C\\): occupation numbers`));
      assert.deepEqual(svg.lines.map((l) => l.label), ['left_light', 'left_heavy']);
      assert.deepEqual(svg.lines.map((l) => l.stroke), [LIGHT, HEAVY]);
      assert.deepEqual(chart.strokes, [LIGHT, HEAVY]);
      for (const l of svg.lines) assert.ok(l.d > 1000, `${l.label}: a path of ${l.d} characters`);
      assert.deepEqual(svg.legend, ['left_light', 'left_heavy']);
      assert.ok(svg.axisLabels.length === 2 && svg.axisLabels.every((a) => HAS_UNIT.test(a)), svg.axisLabels.join(' | '));

      // --- left and right: two panels, one zoom.
      await page.selectOption('#chart-view', 'both');
      await page.waitForFunction(() => document.getElementById('chart').dataset.panels === '2');
      const panels = await page.evaluate(() => window.granserveCharts.occupation().map((u) => ({
        labels: u.series.slice(1).map((s) => s.label), y: u.axes[1].label, height: u.height })));
      assert.deepEqual(panels.map((p) => p.labels), [['left_light', 'left_heavy'], ['right_light', 'right_heavy']]);
      assert.match(panels[0].y, /left \(grains\)/);
      assert.match(panels[1].y, /right \(grains\)/);
      for (const p of panels) assert.ok(p.height >= 190, `panel ${p.height} px high`);
      // Drag across the top panel: both panels show the same, narrower span.
      const over = await page.locator('#chart .chart-panel').first().locator('.u-over').boundingBox();
      await page.mouse.move(over.x + over.width * 0.3, over.y + over.height / 2);
      await page.mouse.down();
      await page.mouse.move(over.x + over.width * 0.6, over.y + over.height / 2, { steps: 5 });
      await page.mouse.up();
      const zoomed = await page.evaluate(() => window.granserveCharts.occupation()
        .map((u) => [u.scales.x.min, u.scales.x.max]));
      assert.ok(zoomed[0][1] - zoomed[0][0] < 2000, `zoomed span ${zoomed[0]}`);
      assert.deepEqual(zoomed[1], zoomed[0], 'the bottom panel follows the zoom');
      await page.dblclick('#chart .chart-panel >> nth=1 >> .u-over');
      const reset = await page.evaluate(() => window.granserveCharts.occupation()
        .map((u) => [u.scales.x.min, u.scales.x.max]));
      assert.ok(reset[0][1] - reset[0][0] > 2900, `reset span ${reset[0]}`);
      assert.deepEqual(reset[1], reset[0]);
      svgFile = await download(page, '.chart-tools .save-svg');
      assert.equal(svgFile.name, `granserve-${sid}-occupation-both.svg`);
      svg = await readSvg(page, svgFile.bytes.toString('utf8'));
      assert.equal(svg.error, null);
      assert.deepEqual(svg.lines.map((l) => l.label), ['left_light', 'left_heavy', 'right_light', 'right_heavy']);
      assert.deepEqual(svg.lines.map((l) => l.stroke), [LIGHT, HEAVY, LIGHT, HEAVY]);
      png = await download(page, '.chart-tools .save-png');
      size = pngSize(png.bytes);
      const both = await page.evaluate(() => window.granserveCharts.occupation()
        .reduce((h, u) => h + u.ctx.canvas.height, 0));
      assert.ok(size.height > both, `two panels in the PNG: ${size.height} px for ${both}`);

      // --- the analyses: units, the velocity plot, PNG and SVG of each. On
      // a page of their own: headless Chromium drops the 11th download of a tab.
      const first = page;
      page = await browser.context.newPage();
      const seen2 = watchConsole(page);
      await first.close();
      await page.goto(`${shared.server.base}/`);
      await page.click(`#sessions tr[data-id="${sid}"]`);
      await page.waitForFunction((id) => window.granserve?.sessionId === id, sid);
      await page.waitForFunction(() => window.granserve.points >= 2000, null, { timeout: 60000 });
      await page.fill('#an-threshold', '0.6');
      await page.click('#an-refresh');
      // The residence histogram and the spectrum need switches, which this
      // run may not have: they are checked when plotted; the others always are.
      for (const b of ['residence', 'spectrum', 'velocity', 'density', 'temperature', 'energy']) {
        await page.waitForFunction((id) => document.getElementById(`an-${id}`).dataset.state !== 'empty',
          b, { timeout: 60000 });
      }
      const boxes = await page.evaluate(() => window.granserveAnalysis.plotted());
      for (const b of ['velocity', 'density', 'temperature', 'energy']) {
        assert.ok(boxes.includes(b), `${b}: ${await page.textContent(`#an-${b} .an-note`)}`);
      }
      t.diagnostic(`plotted: ${boxes.join(', ')}`);
      const velocity = await page.evaluate(() => {
        const u = window.granserveAnalysis.plot('velocity');
        return { y: [u.scales.y.min, u.scales.y.max], legend: [...document.querySelectorAll('#an-velocity .an-legend li')]
          .map((li) => li.textContent), uplotLegend: document.querySelectorAll('#an-velocity .u-legend').length,
        strokes: [...new Set(u.series.slice(1).map((s) => s.stroke(u, 1)))],
        dashes: u.series.slice(1).filter((s) => s.width > 0).map((s) => (s.dash ?? []).length > 0),
        plotHeight: u.height, legendHeight: document.querySelector('#an-velocity .an-legend').getBoundingClientRect().height };
      });
      assert.ok(velocity.legend.length <= 4, `velocity legend: ${velocity.legend.join(' | ')}`);
      assert.equal(velocity.uplotLegend, 0, 'no legend of eight series');
      assert.ok(velocity.legendHeight < velocity.plotHeight / 3, `legend ${velocity.legendHeight} px, plot ${velocity.plotHeight}`);
      const decades = Math.log10(velocity.y[1] / velocity.y[0]);
      assert.ok(decades <= 4, `velocity y spans ${decades} decades`);
      assert.deepEqual(velocity.strokes.sort(), [HEAVY, LIGHT].sort(), 'one colour per species');
      assert.ok(velocity.dashes.includes(true) && velocity.dashes.includes(false), 'full solid, empty dashed');

      for (const b of boxes) {
        const u = await page.evaluate((id) => {
          const p = window.granserveAnalysis.plot(id);
          return { width: p.ctx.canvas.width, shown: p.series.slice(1).filter((s) => s.show !== false).length,
            axes: p.axes.map((a) => a.label) };
        }, b);
        for (const a of u.axes) assert.match(a, HAS_UNIT, `${b}: axis "${a}" has no unit`);
        png = await download(page, `#an-${b} .save-png`);
        assert.equal(png.name, `granserve-${sid}-${b}.png`);
        assert.equal(pngSize(png.bytes).width, u.width, `${b}: PNG width`);
        svgFile = await download(page, `#an-${b} .save-svg`);
        assert.equal(svgFile.name, `granserve-${sid}-${b}.svg`);
        svg = await readSvg(page, svgFile.bytes.toString('utf8'));
        assert.equal(svg.error, null, `${b}: ${svg.error}`);
        assert.deepEqual(svg.axisLabels, u.axes, `${b}: the SVG's axis labels\n${svgFile.bytes.toString('utf8').split('\n').filter((l) => /axis/.test(l)).map((l) => l.slice(0, 200)).join('\n')}`);
        assert.ok(svg.title.includes(sid), `${b}: title ${svg.title}`);
        // Every shown series is in the SVG: a line, points or bars.
        const drawn = new Set([...svg.lines, ...svg.points].map((e) => e.label));
        assert.ok(drawn.size + (svg.bars ? 1 : 0) >= u.shown, `${b}: ${drawn.size} of ${u.shown} series`);
        if (b === 'velocity') {
          assert.ok(svg.legend.length <= 4, `velocity SVG legend ${svg.legend}`);
          assert.ok(svg.points.length >= 2 && svg.points.every((p) => p.n > 10), 'the data as points');
          assert.ok(svg.lines.some((l) => l.dash) && svg.lines.some((l) => !l.dash), 'fits solid and dashed');
          assert.deepEqual([...new Set(svg.lines.map((l) => l.stroke))].sort(), [HEAVY, LIGHT].sort());
        }
      }

      // --- typeset labels: no plain v_x^rms, τ_s or N~ on the page, in the
      // axis labels or in the legends.
      // (The page's text holds HTML sub and sup, whose innerText is plain:
      // "dK<sub>1</sub>" reads "dK1" there, so dK1 and N2 are looked for in the
      // labels drawn on canvases only.)
      const page_ = await page.evaluate(() => document.body.innerText);
      const drawn = await page.evaluate(() => [
        ...window.granserveAnalysis.plotted().flatMap((id) => {
          const u = window.granserveAnalysis.plot(id);
          return [...u.axes.map((a) => a.label), ...u.series.map((s) => s.label)];
        }),
        ...[...document.querySelectorAll('.an-legend li')].map((li) => li.textContent),
        ...window.granserveCharts.occupation().flatMap((u) => u.axes.map((a) => a.label))].join('\n'));
      for (const bad of [/v_x/, /\^rms/, /v_rms/, /τ_s/, /N~/]) {
        assert.doesNotMatch(page_, bad, `plain label ${bad} on the page`);
        assert.doesNotMatch(drawn, bad, `plain label ${bad} on a chart`);
      }
      for (const bad of [/dK\d/, /N2\b/, /_x/]) assert.doesNotMatch(drawn, bad, `plain label ${bad} on a chart`);

      for (const width of [1024, 1920]) {
        await page.setViewportSize({ width, height: 1200 });
        await page.waitForTimeout(400);
        await page.screenshot({ path: join(artifacts, `charts-${width}.png`), fullPage: true });
      }
      t.diagnostic(`screenshots: ${join(artifacts, 'charts-1024.png')}, charts-1920.png`);
      assert.deepEqual(seen.problems, []);
      assert.deepEqual(seen2.problems, []);
    } finally {
      await browser.close();
    }
  });

test('the sweep plot and the phase diagram save as PNG and SVG', { timeout: 240000 }, async () => {
  const browser = await launchBrowser({ width: 1400, height: 1400 });
  const page = await browser.context.newPage();
  const seen = watchConsole(page);
  try {
    await page.goto(`${shared.server.base}/`);
    await page.waitForFunction(() => document.querySelectorAll('#sw-preset option').length > 0);

    // A two-point sweep of nu: its axis reads "ν = drive.frequency (Hz)".
    await page.selectOption('#sw-preset', 'panels4-B');
    await page.fill('#sw-key', 'drive.frequency');
    await page.fill('#sw-values', '45,50');
    await page.fill('#sw-seeds', '1');
    await page.fill('#sw-cycles', '300');
    await page.click('#sw-start');
    await page.waitForFunction(() => document.getElementById('sweep-view').dataset.state === 'done',
      null, { timeout: 120000 });
    const sweep = await page.evaluate(() => {
      const u = window.granserveSweep.plot();
      return { id: window.granserveSweep.status().id, x: u.axes[0].label, y: u.axes[1].label,
        width: u.ctx.canvas.width, markers: u.series.slice(1, -1).map((x, i) => x.stroke(u, i + 1)),
        counts: u.data.slice(1, -1).map((d) => d.filter((v) => v != null).length),
        mean: u.series.at(-1).stroke(u, u.series.length - 1) };
    });
    assert.match(sweep.x, /ν = drive\.frequency \(Hz\)/);
    assert.match(sweep.y, HAS_UNIT);
    let png = await download(page, '#sw-figure .save-png');
    assert.equal(png.name, `granserve-sweep-${sweep.id}-heavy_left_sd.png`);
    assert.equal(pngSize(png.bytes).width, sweep.width);
    let file = await download(page, '#sw-figure .save-svg');
    let svg = await readSvg(page, file.bytes.toString('utf8'));
    assert.equal(svg.error, null);
    assert.deepEqual(svg.axisLabels, [sweep.x, sweep.y]);
    // The markers as points only (one group per regime, in its colour), the
    // mean as a line with points.
    assert.equal(svg.points.length, sweep.markers.length + 1);
    assert.deepEqual(svg.points.slice(0, -1).map((p) => p.n), sweep.counts, 'one marker per point');
    assert.equal(sweep.counts.reduce((a, b) => a + b, 0), 2);
    assert.deepEqual(svg.lines.map((l) => l.stroke), [sweep.mean]);
    assert.deepEqual(svg.points.slice(0, -1).map((p) => p.stroke), sweep.markers);

    // A 6 x 6 phase1 diagram: one SVG rect per grid cell, in its regime's colour.
    await page.selectOption('#pd-preset', 'phase1');
    await page.fill('#pd-nx', '6');
    await page.fill('#pd-ny', '6');
    await page.click('#pd-compute');
    await page.waitForFunction(() => document.getElementById('phase-view').dataset.state === 'drawn',
      null, { timeout: 120000 });
    const canvas = await page.evaluate(() => {
      const c = document.getElementById('pd-canvas');
      return { width: c.width, height: c.height, css: c.getBoundingClientRect().width,
        legend: [...document.querySelectorAll('#pd-legend li')].map((li) => ({ regime: li.dataset.regime,
          colour: li.dataset.colour })) };
    });
    png = await download(page, '#pd-figure .save-png');
    assert.equal(png.name, 'granserve-phase-phase1-6x6.png');
    const size = pngSize(png.bytes);
    assert.equal(size.width, canvas.width);
    assert.ok(size.height > canvas.height, 'the legend and the title below and above the figure');
    file = await download(page, '#pd-figure .save-svg');
    assert.equal(file.name, 'granserve-phase-phase1-6x6.svg');
    svg = await readSvg(page, file.bytes.toString('utf8'));
    assert.equal(svg.error, null);
    assert.equal(svg.cells.length, 36);
    const colours = Object.fromEntries(canvas.legend.filter((l) => l.regime).map((l) => [l.regime, l.colour]));
    for (const c of svg.cells) assert.equal(c.fill, colours[c.regime], `a ${c.regime} cell`);
    assert.equal(svg.axisLabels.length, 2);
    for (const a of svg.axisLabels) assert.match(a, HAS_UNIT);
    assert.match(svg.axisLabels[0], /m₂\/m₁/);
    assert.match(svg.axisLabels[1], /^RMF, log scale/);  // R with a subscript MF (a tspan)
    assert.ok(svg.legend.some((l) => /symmetric|asymmetric|oscillating/.test(l)), svg.legend.join(' | '));
    assert.deepEqual(seen.problems, []);
  } finally {
    await browser.close();
  }
});
