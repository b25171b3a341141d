// The live occupation chart: N_mu(t) of each species in the leftmost and the
// rightmost compartment, drawn with uPlot. Points arrive one by one from the
// stream; the chart redraws at most once per animation frame.
import uPlot from '../node_modules/uplot/dist/uPlot.esm.js';

// Species colours follow the snapshot (server/render/renderer.cpp): light dark
// blue, heavy black, then the Okabe-Ito hues.
const SPECIES_COLOURS = ['#1f4080', '#111111', '#e69f00', '#56b4e9', '#009e73', '#f0e442',
  '#0072b2', '#d55e00', '#cc79a7'];

export class OccupationChart {
  /** `el`: the container; `xLabel`: the time axis' label. */
  constructor(el) {
    this.el = el;
    this.plot = null;
    this.reset({ species: ['light', 'heavy'], compartments: 2, xLabel: 't / T (cycles)' });
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(el);
  }

  /** Clears the data and sets up one series per species and compartment shown. */
  reset({ species, compartments, xLabel }) {
    this.species = species.length ? species : ['light', 'heavy'];
    this.compartments = Math.max(1, compartments || 2);
    this.shown = this.compartments > 1 ? [0, this.compartments - 1] : [0];
    this.xLabel = xLabel;
    this.data = [[]];
    for (let k = 0; k < this.shown.length * this.species.length; k++) this.data.push([]);
    this.markers = [];
    this.pending = false;
    this.build();
  }

  build() {
    if (this.plot) this.plot.destroy();
    const series = [{ label: this.xLabel, value: (u, v) => (v == null ? '–' : v.toFixed(1)) }];
    const names = this.compartments === 2 ? ['left', 'right'] : this.shown.map((c) => `#${c + 1}`);
    this.shown.forEach((c, ci) => {
      this.species.forEach((name, s) => {
        series.push({
          label: `N${s + 1} ${names[ci]}`,
          stroke: SPECIES_COLOURS[s % SPECIES_COLOURS.length],
          width: 1.5,
          dash: ci === 0 ? undefined : [6, 4],
          points: { show: false },
          value: (u, v) => (v == null ? '–' : Number(v.toPrecision(4)).toString()),
        });
      });
    });
    const opts = {
      width: this.width(),
      height: this.height(),
      series,
      scales: { x: { time: false } },
      axes: [
        { label: this.xLabel, grid: { stroke: '#eceff3' } },
        { label: 'number of grains', grid: { stroke: '#eceff3' } },
      ],
      legend: { live: true },
      cursor: { drag: { x: true, y: false } },
      hooks: { draw: [(u) => this.drawMarkers(u)] },
    };
    this.plot = new uPlot(opts, this.data, this.el);
    this.empty = document.createElement('div');
    this.empty.className = 'chart-empty';
    this.empty.textContent = 'No samples yet: run the session.';
    this.el.querySelector('.u-over')?.append(this.empty);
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
    return this.data[0].length;
  }

  /** Appends one time point: `x` and counts[compartment][species]. */
  push(x, counts) {
    this.data[0].push(x);
    let k = 1;
    for (const c of this.shown) {
      for (let s = 0; s < this.species.length; s++) {
        const v = counts[c]?.[s];
        this.data[k++].push(v ?? null);
      }
    }
    this.el.dataset.points = String(this.points);
    if (this.empty) this.empty.hidden = true;
    this.schedule();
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
}
