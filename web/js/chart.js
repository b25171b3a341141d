// The live occupation chart, drawn with uPlot: by default the paper's view,
// N_mu(t) of each species in the left compartment; on request the left and
// the rightmost compartment in two panels one above the other (one panel of
// four lines was a tangle at 3e5 cycles), or each species' share on the
// left, over all the run or its last N cycles. Points arrive one by one from
// the stream; the chart redraws at most once per animation frame. The panels
// share their time axis: a zoom (drag) or its reset (double-click) in one is
// done in both. "Save as PNG / SVG" (js/export.js) saves what is shown.
import uPlot from '../node_modules/uplot/dist/uPlot.esm.js';
import { canvasPng, fileStem, saveButtons, seriesLegend, stackCanvases, svgDocument, uplotBody, xml }
  from './export.js';
import { state } from './page_state.js';

// Species colours follow the snapshot (server/render/renderer.cpp): light dark
// blue, heavy black, then the Okabe-Ito hues.
const SPECIES_COLOURS = ['#1f4080', '#111111', '#e69f00', '#56b4e9', '#009e73', '#f0e442',
  '#0072b2', '#d55e00', '#cc79a7'];

/** What the chart can show (index.html's #chart-view): the left compartment
 *  (the paper's view), left and right in two panels, or each species' share
 *  on the left. */
const CHART_VIEWS = new Set(['left', 'both', 'fraction']);

/** What each view is called in the saved pictures' titles and file names. */
const VIEW_NAMES = { left: 'left compartment', both: 'left and right compartments',
  fraction: 'share on the left' };

export class OccupationChart {
  /** `el`: the container; `xLabel`: the time axis' label. */
  constructor(el) {
    this.el = el;
    this.plot = null;
    this.view = 'left';
    this.window = 0;  // cycles (or τ_s) shown up to the latest point; 0: all
    this.plots = [];
    this.tools = document.createElement('div');
    this.tools.className = 'chart-tools';
    const hint = document.createElement('span');
    hint.className = 'note zoom-hint';
    hint.textContent = 'Drag across the chart to zoom in on a time span; double-click it to see the whole span again.';
    this.tools.append(hint);
    saveButtons(this.tools, () => this.saved());
    el.after(this.tools);
    // For the browser tests: the panels shown (uPlot instances).
    window.granserveCharts = { ...window.granserveCharts, occupation: () => this.plots };
    this.reset({ species: ['light', 'heavy'], compartments: 2, xLabel: 't / T (cycles)' });
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(el);
  }

  /** Clears the data; keeps the view and the window. */
  reset({ species, compartments, xLabel }) {
    this.species = species.length ? species : ['light', 'heavy'];
    this.compartments = Math.max(1, compartments || 2);
    // The mean field's clock, typeset (app.js names it "τ_s").
    this.xLabel = xLabel.replace(/τ_s/g, 'τₛ');
    // Every sample is kept raw (x, left and right counts per species); the
    // series drawn are derived from it for the current view.
    this.raw = { x: [], left: this.species.map(() => []), right: this.species.map(() => []) };
    this.markers = [];
    this.stays = [];
    this.el.dataset.stays = '0';
    this.pending = false;
    this.build();
  }

  /** The residence intervals of the analysis ({start, end, side}), drawn as
   *  a strip along the top of the plot: which side the heavy grains held. */
  setStays(stays) {
    this.stays = stays ?? [];
    this.el.dataset.stays = String(this.stays.length);
    const legend = document.getElementById('stays-legend');
    if (legend) legend.hidden = this.stays.length === 0;
    this.schedule();
  }

  /** One of CHART_VIEWS. */
  setView(view) {
    if (!CHART_VIEWS.has(view) || view === this.view) return;
    this.view = view;
    this.build();
  }

  /** Shows the last `span` units of x (0: everything). */
  setWindow(span) {
    this.window = Number(span) > 0 ? Number(span) : 0;
    this.schedule();
  }

  /**
   * The panels of the view, each {side, series: [{label, s, side}]}: one
   * panel, or the left and the rightmost compartment one above the other.
   * Labels are the download's column names (left_heavy: species by name,
   * compartment by side; c0_heavy, c1_heavy, .. when there are not two
   * compartments).
   */
  layout() {
    const view = this.compartments > 1 ? this.view : 'left';
    const two = this.compartments === 2;
    const left = two ? 'left' : 'c0';
    const right = two ? 'right' : `c${this.compartments - 1}`;
    if (view === 'fraction') {
      return [{ side: 'fraction', series: this.species.map((name, s) =>
        ({ label: `${left}_${name} / ${name}`, s, side: 'fraction' })) }];
    }
    const panel = (side, prefix) => ({ side, series: this.species.map((name, s) =>
      ({ label: `${prefix}_${name}`, s, side })) });
    return view === 'both' ? [panel('left', left), panel('right', right)] : [panel('left', left)];
  }

  /** The y axis' label of a panel, with its unit. */
  yLabel(side) {
    if (side === 'fraction') return 'share on the left (0 to 1)';
    const two = this.compartments === 2;
    const where = side === 'left' ? (two ? 'left' : 'first') : (two ? 'right' : 'last');
    return `N, ${where} (grains)`;
  }

  value(entry, i) {
    const l = this.raw.left[entry.s][i], r = this.raw.right[entry.s][i];
    if (entry.side === 'left') return l;
    if (entry.side === 'right') return r;
    // The share of species s on the left, of those in the two shown
    // compartments (all of them when there are two).
    if (l == null || r == null) return null;
    return l + r > 0 ? l / (l + r) : null;
  }

  build() {
    for (const p of this.plots) p.destroy();
    this.el.textContent = '';
    this.panels = this.layout();
    this.series = this.panels.flatMap((p) => p.series);
    this.data = this.panels.map((p) => [this.raw.x.slice(),
      ...p.series.map((e) => this.raw.x.map((_, i) => this.value(e, i)))]);
    const stacked = this.panels.length > 1;
    this.plots = this.panels.map((panel, k) => {
      const box = document.createElement('div');
      box.className = 'chart-panel';
      box.dataset.side = panel.side;
      this.el.append(box);
      return new uPlot(this.options(panel, k, stacked), this.data[k], box);
    });
    this.plot = this.plots[0];
    this.el.dataset.view = this.view;
    this.el.dataset.panels = String(this.plots.length);
    this.empty = document.createElement('div');
    this.empty.className = 'chart-empty';
    this.empty.textContent = 'No samples yet: run the session.';
    this.empty.hidden = this.points > 0;
    this.el.querySelector('.u-over')?.append(this.empty);
    if (this.points > 0) this.schedule();  // the legend shows the latest values
  }

  /** uPlot's options for panel `k` of the view. */
  options(panel, k, stacked) {
    const fraction = panel.side === 'fraction';
    const series = [{ label: this.xLabel, value: (u, v) => (v == null ? '–' : v.toFixed(1)) }];
    for (const e of panel.series) {
      series.push({
        label: e.label,
        stroke: SPECIES_COLOURS[e.s % SPECIES_COLOURS.length],
        width: 1.5,
        points: { show: false },
        value: (u, v) => (v == null ? '–' : Number(v.toPrecision(fraction ? 3 : 4)).toString()),
      });
    }
    return {
      width: this.width(),
      height: stacked ? this.panelHeight() : this.height(),
      series,
      scales: {
        x: { time: false, range: (u, lo, hi) => this.xRange(lo, hi) },
        ...(fraction ? { y: { range: [0, 1] } } : {}),
      },
      axes: [
        { label: this.xLabel, grid: { stroke: '#eceff3' } },
        { label: this.yLabel(panel.side), grid: { stroke: '#eceff3' } },
      ],
      legend: { live: true },
      // One cursor for the stacked panels, and one zoom (below).
      cursor: { drag: { x: true, y: false }, sync: { key: 'granserve-occupation', setSeries: false } },
      hooks: {
        draw: [(u) => this.drawMarkers(u)],
        setScale: [(u, key) => this.shareZoom(u, key)],
      },
    };
  }

  /** Puts the x range of the panel the user zoomed on the other panels. */
  shareZoom(from, key) {
    if (key !== 'x' || this.sharing || this.plots.length < 2) return;
    this.sharing = true;
    const { min, max } = from.scales.x;
    for (const p of this.plots) {
      if (p !== from && (p.scales.x.min !== min || p.scales.x.max !== max)) p.setScale('x', { min, max });
    }
    this.sharing = false;
  }

  /** The x range: the last `window` units up to the latest point, or all. */
  xRange(lo, hi) {
    if (this.window > 0 && this.points > 0) {
      const last = this.raw.x[this.points - 1];
      return [Math.max(this.raw.x[0], last - this.window), Math.max(last, this.raw.x[0] + 1e-9)];
    }
    return lo === hi ? [lo, lo + 1] : [lo, hi];
  }

  width() {
    return Math.max(300, this.el.clientWidth || 600);
  }

  height() {
    return Math.max(220, Math.min(380, Math.round(this.width() * 0.45)));
  }

  /** A stacked panel's height: two of them a little taller than one chart. */
  panelHeight() {
    return Math.max(190, Math.round(this.height() * 0.62));
  }

  resize() {
    const height = this.plots.length > 1 ? this.panelHeight() : this.height();
    for (const p of this.plots) p.setSize({ width: this.width(), height });
  }

  /** Number of points received since the last reset(). */
  get points() {
    return this.raw.x.length;
  }

  /** Appends one time point: `x` and counts[compartment][species]. */
  push(x, counts) {
    const i = this.raw.x.length;
    this.raw.x.push(x);
    const last = this.compartments - 1;
    for (let s = 0; s < this.species.length; s++) {
      this.raw.left[s].push(counts[0]?.[s] ?? null);
      this.raw.right[s].push(counts[last]?.[s] ?? null);
    }
    this.panels.forEach((p, k) => {
      this.data[k][0].push(x);
      p.series.forEach((e, j) => this.data[k][j + 1].push(this.value(e, i)));
    });
    this.el.dataset.points = String(this.points);
    if (this.empty) this.empty.hidden = true;
    this.schedule();
  }

  /** Keeps every k-th point (the first one included) and redraws. */
  keepEvery(k) {
    const keep = (a) => a.filter((_, i) => i % k === 0);
    this.raw.x = keep(this.raw.x);
    this.raw.left = this.raw.left.map(keep);
    this.raw.right = this.raw.right.map(keep);
    this.build();
  }

  /** A vertical line where the session's parameters changed. */
  mark(x, label) {
    this.markers.push({ x, label });
    this.schedule();
  }

  schedule() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.plots.forEach((p, k) => {
        p.setData(this.data[k]);
        // Away from the cursor the legend shows the latest values.
        if (p.cursor.left == null || p.cursor.left < 0) p.setLegend({ idx: this.points - 1 });
      });
    });
  }

  /** What "save as PNG / SVG" saves: the panels shown, titled by session and view. */
  saved() {
    if (!this.plots.length) return null;
    const cur = state.current;
    const title = `${cur ? `Session ${cur.id}${cur.preset ? ` (${cur.preset})` : ''}: ` : ''}` +
      `occupation numbers, ${VIEW_NAMES[this.view]}`;
    const legend = this.plots.flatMap((p) => seriesLegend(p));
    const name = fileStem(cur?.id, 'occupation', this.view);
    return {
      name,
      png: () => canvasPng(stackCanvases(this.plots.map((p) => p.ctx.canvas)),
        { title, legend, cssWidth: this.plot.width }),
      svg: () => {
        let y = 0;
        const body = this.plots.map((p) => {
          const g = `<g class="panel" transform="translate(0 ${y})">${uplotBody(p, (u, box) => this.markersSvg(u, box))}</g>`;
          y += p.height;
          return g;
        }).join('\n');
        return svgDocument({ width: this.plot.width, height: y, title, body, legend });
      },
    };
  }

  /** The live changes and the stays strip as SVG (what drawMarkers paints). */
  markersSvg(u, box) {
    const out = [];
    const x = (v) => box.left + u.valToPos(v, 'x');
    for (const s of this.stays ?? []) {
      const a = Math.max(box.left, x(s.start));
      const b = Math.min(box.left + box.width, x(s.end));
      if (!(b > a)) continue;
      out.push(`<rect x="${a.toFixed(1)}" y="${box.top}" width="${(b - a).toFixed(1)}" height="6" ` +
        `fill="${s.side === 'left' ? 'rgba(31,64,128,0.55)' : 'rgba(120,120,120,0.45)'}"/>`);
    }
    for (const m of this.markers) {
      const px = x(m.x);
      if (px < box.left || px > box.left + box.width) continue;
      out.push(`<line x1="${px.toFixed(1)}" y1="${box.top}" x2="${px.toFixed(1)}" y2="${box.top + box.height}" ` +
        'stroke="#b03a2e" stroke-dasharray="3 3"/>' + (m.label ? `<text x="${(px + 4).toFixed(1)}" ` +
        `y="${box.top + 12}" fill="#b03a2e" font-size="11">${xml(m.label)}</text>` : ''));
    }
    return out.join('');
  }

  drawMarkers(u) {
    this.drawStays(u);
    if (!this.markers.length) return;
    const ctx = u.ctx;
    ctx.save();
    ctx.strokeStyle = '#b03a2e';
    ctx.fillStyle = '#b03a2e';
    ctx.setLineDash([3, 3]);
    ctx.font = `${Math.round(11 * devicePixelRatio)}px system-ui, sans-serif`;
    for (const m of this.markers) {
      const px = u.valToPos(m.x, 'x', true);
      if (px < u.bbox.left || px > u.bbox.left + u.bbox.width) continue;
      ctx.beginPath();
      ctx.moveTo(px, u.bbox.top);
      ctx.lineTo(px, u.bbox.top + u.bbox.height);
      ctx.stroke();
      if (m.label) ctx.fillText(m.label, px + 4, u.bbox.top + 12 * devicePixelRatio);
    }
    ctx.restore();
  }

  drawStays(u) {
    if (!this.stays?.length) return;
    const ctx = u.ctx;
    const h = Math.round(6 * devicePixelRatio);
    const left = u.bbox.left, right = u.bbox.left + u.bbox.width;
    ctx.save();
    for (const s of this.stays) {
      const a = Math.max(left, u.valToPos(s.start, 'x', true));
      const b = Math.min(right, u.valToPos(s.end, 'x', true));
      if (!(b > a)) continue;
      ctx.fillStyle = s.side === 'left' ? 'rgba(31,64,128,0.55)' : 'rgba(120,120,120,0.45)';
      ctx.fillRect(a, u.bbox.top, b - a, h);
    }
    ctx.restore();
  }
}
