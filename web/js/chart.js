// The live occupation chart, drawn with uPlot: by default the paper's view,
// N_mu(t) of each species in the left compartment; on request also the
// rightmost compartment (dashed) or each species' share on the left, over
// all the run or its last N cycles. Points arrive one by one from the
// stream; the chart redraws at most once per animation frame.
import uPlot from '../node_modules/uplot/dist/uPlot.esm.js';

// Species colours follow the snapshot (server/render/renderer.cpp): light dark
// blue, heavy black, then the Okabe-Ito hues.
const SPECIES_COLOURS = ['#1f4080', '#111111', '#e69f00', '#56b4e9', '#009e73', '#f0e442',
  '#0072b2', '#d55e00', '#cc79a7'];

/** What the chart can show (index.html's #chart-view): the left compartment
 *  (the paper's view), left and right, or each species' share on the left. */
const CHART_VIEWS = new Set(['left', 'both', 'fraction']);

export class OccupationChart {
  /** `el`: the container; `xLabel`: the time axis' label. */
  constructor(el) {
    this.el = el;
    this.plot = null;
    this.view = 'left';
    this.window = 0;  // cycles (or τ_s) shown up to the latest point; 0: all
    this.reset({ species: ['light', 'heavy'], compartments: 2, xLabel: 't / T (cycles)' });
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(el);
  }

  /** Clears the data; keeps the view and the window. */
  reset({ species, compartments, xLabel }) {
    this.species = species.length ? species : ['light', 'heavy'];
    this.compartments = Math.max(1, compartments || 2);
    this.xLabel = xLabel;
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
   * The series of the view: [{label, species, side, dash}]. Labels are the
   * download's column names (left_heavy: species by name, compartment by
   * side; c0_heavy, c1_heavy, .. when there are not two compartments).
   */
  layout() {
    const view = this.compartments > 1 ? this.view : 'left';
    const two = this.compartments === 2;
    const left = two ? 'left' : 'c0';
    const out = [];
    this.species.forEach((name, s) => {
      if (view === 'fraction') {
        out.push({ label: `${left}_${name} / ${name}`, s, side: 'fraction' });
        return;
      }
      out.push({ label: `${left}_${name}`, s, side: 'left' });
    });
    if (view === 'both') {
      const right = two ? 'right' : `c${this.compartments - 1}`;
      this.species.forEach((name, s) => out.push({ label: `${right}_${name}`, s, side: 'right', dash: [6, 4] }));
    }
    return out;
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
    if (this.plot) this.plot.destroy();
    this.series = this.layout();
    this.data = [this.raw.x.slice()];
    for (const e of this.series) {
      this.data.push(this.raw.x.map((_, i) => this.value(e, i)));
    }
    const fraction = this.series[0]?.side === 'fraction';
    const series = [{ label: this.xLabel, value: (u, v) => (v == null ? '–' : v.toFixed(1)) }];
    for (const e of this.series) {
      series.push({
        label: e.label,
        stroke: SPECIES_COLOURS[e.s % SPECIES_COLOURS.length],
        width: 1.5,
        dash: e.dash,
        points: { show: false },
        value: (u, v) => (v == null ? '–' : Number(v.toPrecision(fraction ? 3 : 4)).toString()),
      });
    }
    const dashed = this.series.map((e) => (e.dash ? 'dashed' : 'solid'));
    const opts = {
      width: this.width(),
      height: this.height(),
      series,
      scales: {
        x: { time: false, range: (u, lo, hi) => this.xRange(lo, hi) },
        ...(fraction ? { y: { range: [0, 1] } } : {}),
      },
      axes: [
        { label: this.xLabel, grid: { stroke: '#eceff3' } },
        { label: fraction ? 'fraction in the left compartment' : 'number of grains',
          grid: { stroke: '#eceff3' } },
      ],
      // The legend's marker shows the line's dash (solid left, dashed right).
      legend: { live: true, markers: { dash: (u, i) => (i > 0 ? dashed[i - 1] : 'solid') } },
      cursor: { drag: { x: true, y: false } },
      hooks: { draw: [(u) => this.drawMarkers(u)] },
    };
    this.plot = new uPlot(opts, this.data, this.el);
    this.el.dataset.view = this.view;
    this.empty = document.createElement('div');
    this.empty.className = 'chart-empty';
    this.empty.textContent = 'No samples yet: run the session.';
    this.empty.hidden = this.points > 0;
    this.el.querySelector('.u-over')?.append(this.empty);
    if (this.points > 0) this.schedule();  // the legend shows the latest values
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

  resize() {
    if (this.plot) this.plot.setSize({ width: this.width(), height: this.height() });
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
    this.data[0].push(x);
    this.series.forEach((e, k) => this.data[k + 1].push(this.value(e, i)));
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
      this.plot.setData(this.data);
      // Away from the cursor the legend shows the latest values.
      if (this.plot.cursor.left == null || this.plot.cursor.left < 0) {
        this.plot.setLegend({ idx: this.points - 1 });
      }
    });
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
