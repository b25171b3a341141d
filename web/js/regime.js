// The regime badge beside the chart: GET .../analysis/regime on the samples
// so far, refreshed while the session runs. Its cost is bounded: a new call
// waits at least REFRESH_MS after the last one ended and five times as long
// as the last one took (so it never takes more than a sixth of the server's
// time for this page), and only when there are new samples. The regime
// drops the first 10 % of the samples as transient (its `discard`), and its
// switches and mean stay are those of that stretch: the residence panel of
// the analyses below uses the same stretch, so the two agree.
import { api } from './api.js';
import { fmt, fmtCount, TRANSIENT_DISCARD as DISCARD } from './physics.js';

const REFRESH_MS = 3000;
// The regime needs 32 samples after the discard: no call before.
const MIN_SAMPLES = Math.ceil(32 / (1 - DISCARD));

export class RegimeBadge {
  constructor(el) {
    this.el = el;
    this.id = null;
    this.model = 'edmd';
    this.samples = 0;        // the session's samples now
    this.analysed = -1;      // the samples the badge shows
    this.busy = false;
    this.nextAt = 0;         // performance.now() before which no call starts
    this.log = [];           // the last calls' {start, end, wait} in ms (the test)
    setInterval(() => this.tick(), 500);
  }

  show(id, model) {
    this.id = id;
    this.model = model;
    this.samples = 0;
    this.analysed = -1;
    this.nextAt = 0;
    this.el.hidden = id === null;
    this.el.dataset.regime = '';
    this.el.innerHTML = id === null ? '' : '<span class="note">regime: waiting for samples</span>';
  }

  update(info) {
    if (Number.isFinite(info?.samples)) this.samples = info.samples;
    this.tick();
  }

  async tick() {
    if (this.id === null || this.busy || this.samples === this.analysed) return;
    if (performance.now() < this.nextAt) return;
    if (this.samples < MIN_SAMPLES) {
      this.el.innerHTML = `<span class="note">regime: from ${MIN_SAMPLES} samples on (${fmtCount(this.samples)} so far)</span>`;
      return;
    }
    const id = this.id;
    const samples = this.samples;
    this.busy = true;
    const t0 = performance.now();
    try {
      const r = await api.analysis(id, 'regime', { discard: DISCARD });
      if (this.id === id) this.render(r);
    } catch (e) {
      if (this.id === id) {
        this.el.dataset.regime = '';
        this.el.innerHTML = `<span class="note">regime: ${escapeHtml(e.message)}</span>`;
      }
    } finally {
      const end = performance.now();
      const wait = Math.max(REFRESH_MS, 5 * (end - t0));
      this.nextAt = end + wait;
      this.log.push({ start: t0, end, wait });
      if (this.log.length > 64) this.log.shift();
      this.analysed = samples;
      this.busy = false;
    }
  }

  render(r) {
    const f = r.features ?? {};
    const unit = this.model === 'meanfield' ? 'τ<sub>s</sub>' : 'cycles';
    const parts = [`<b class="regime-label">${escapeHtml(r.regime)}</b>` +
      ` <span class="note">(confidence ${fmt(r.confidence, 2)})</span>`];
    if (Number.isFinite(f.switches)) parts.push(`${fmtCount(f.switches)} switch${f.switches === 1 ? '' : 'es'}`);
    if (Number.isFinite(f.residence_mean)) {
      parts.push(`mean stay ${fmtCount(Math.round(f.residence_mean))} ${unit} ` +
        '<span class="note">(ML, the last stay censored)</span>');
    }
    this.el.dataset.regime = r.regime;
    this.el.dataset.switches = String(f.switches ?? '');
    this.el.dataset.samples = String(r.samples ?? '');
    this.el.innerHTML = `${parts.join(' · ')}<br><span class="note regime-reason">` +
      `${escapeHtml(r.reason)}; on the last ${fmtCount(f.samples_analysed)} of ` +
      `${fmtCount(r.samples)} samples (the first ${fmt(100 * DISCARD, 2)} % dropped as transient)</span>`;
  }
}

function escapeHtml(s) {
  return String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
}
