// The snapshot image, in one of three modes:
//   live    the session now: fetched from /snapshot.png a few times a second
//           while it runs (one request at a time, so a slow server is never
//           flooded), once when it is shown or paused; while it is watched
//           (a paced run) the server's frame stream (GET .../frames, MJPEG)
//           instead, at FPS pictures a second;
//   scrub   the stored run at one cycle (snapshot.png?cycle=, replayed by
//           the server from its checkpoints): the scrubber's picture;
//   replay  the stored run played from the scrubber's cycle at a pace
//           (GET .../frames?from=), the scrubber following it.
// Pictures are swapped only when decoded, so the image never flickers; a
// picture that arrives while one decodes waits, and only the newest does.
import { FrameReader } from './frames.js';
import { apiErrorOf, urls } from './api.js';

const PERIOD_MS = 300;  // ~3 pictures per second while running, not watched
const FPS = 25;
const SCRUB_DELAY_MS = 120;  // a drag asks for a picture when it rests this long

export class SnapshotView {
  /** `els`: {img, scrub, live, play, pace, where}: the scrubber's controls. */
  constructor(els) {
    this.img = els.img;
    this.els = els;
    this.id = null;
    this.running = false;
    this.watching = false;
    this.mode = 'live';
    this.busy = false;
    this.again = false;     // a refresh was asked for while one was under way
    this.loaded = 0;        // pictures shown so far (read by the browser tests)
    this.objectUrl = null;
    this.timer = null;
    this.scrubTimer = null;
    this.aspect = 0.75;
    this.firstCycle = null;  // the stored run's earliest checkpoint
    this.cycle = 0;          // the session's cycle now
    this.shownCycle = null;  // the cycle of the picture shown (stream and scrub)
    this.decoding = false;
    this.pending = null;     // the newest picture not yet shown
    this.frameTimes = [];    // when the last stream pictures were shown (fps)
    this.reader = new FrameReader((f) => this.onFrame(f), (why) => this.onStreamEnd(why));

    els.scrub.addEventListener('input', () => {
      this.stopStream();
      this.mode = 'scrub';
      this.describe(`cycle ${Math.round(Number(els.scrub.value))} (replaying…)`);
      clearTimeout(this.scrubTimer);
      this.scrubTimer = setTimeout(() => this.refresh(), SCRUB_DELAY_MS);
    });
    els.live.addEventListener('click', () => this.goLive());
    els.crop?.addEventListener('change', () => {
      // A stream's size and view are set when it opens: open it again.
      const replaying = this.mode === 'replay';
      this.stopStream();
      if (replaying) this.play();
      else {
        this.sync();
        this.refresh();
      }
      this.onCrop?.(this.crop);
    });
    els.play.addEventListener('click', () => this.play());
  }

  /** Cropped to the bed (the checkbox): the picture ends above the grains. */
  get crop() { return Boolean(this.els.crop?.checked); }

  get fps() {
    const n = this.frameTimes.length;
    if (n < 2) return 0;
    return (n - 1) / ((this.frameTimes[n - 1] - this.frameTimes[0]) / 1000);
  }

  /** Shows session `id` (null hides the image); `box` gives the aspect ratio. */
  show(id, box) {
    if (id !== this.id) {
      this.stopStream();
      this.mode = 'live';
      this.firstCycle = null;
    }
    this.id = id;
    this.img.hidden = id === null;
    if (box?.width > 0 && box?.height > 0) {
      // The renderer adds a band below the base and margins; a little extra
      // height keeps the box as large as the width allows.
      this.aspect = Math.min(1.4, Math.max(0.35, (box.height * 1.08) / box.width));
    }
    this.sync();
    this.refresh();
  }

  /** The session's status: its cycle and stored run set the scrubber's range. */
  setStatus(info) {
    this.cycle = Number(info.cycle) || 0;
    const first = info.checkpoints?.first_cycle;
    if (first !== undefined) this.firstCycle = first;
    this.updateScrubber();
  }

  setRunning(running) {
    const was = this.running;
    this.running = running;
    this.sync();
    if (running && !was) this.schedule();
    if (!running && was && this.mode === 'live') this.refresh();  // the final state of the run
  }

  /** A paced run is watched: the frame stream instead of polled pictures. */
  setWatching(watching) {
    this.watching = watching;
    this.sync();
  }

  /** Back to the session now. */
  goLive() {
    this.stopStream();
    this.mode = 'live';
    this.sync();
    this.refresh();
  }

  /** Plays the stored run from the scrubber's cycle at the chosen pace. */
  play() {
    if (this.id === null) return;
    this.stopStream();
    this.mode = 'replay';
    const from = Number(this.els.scrub.value);
    const pace = Number(this.els.pace.value);
    const [w, h] = this.size(1920);
    this.describe(`replaying from cycle ${Math.round(from)} at pace ${pace}…`);
    this.reader.open(urls.frames(this.id, { width: w, height: h, fps: FPS, from, pace,
      crop: this.crop ? 'bed' : undefined }));
    this.els.play.disabled = true;
  }

  // Opens or closes the live stream as the mode and the run say.
  sync() {
    const wantLive = this.id !== null && this.mode === 'live' && this.running && this.watching;
    if (wantLive && !this.reader.isOpen) {
      const [w, h] = this.size(1920);
      this.frameTimes = [];
      this.reader.open(urls.frames(this.id, { width: w, height: h, fps: FPS,
        crop: this.crop ? 'bed' : undefined }));
    } else if (!wantLive && this.mode === 'live' && this.reader.isOpen) {
      this.stopStream();
      this.schedule();
    }
    this.updateScrubber();
  }

  stopStream() {
    this.reader.close();
    this.els.play.disabled = false;
  }

  updateScrubber() {
    const { scrub, live, play } = this.els;
    const ready = this.id !== null && this.firstCycle !== null && this.cycle > this.firstCycle;
    scrub.disabled = !ready;
    play.disabled = !ready || this.mode === 'replay';
    live.disabled = this.mode === 'live';
    if (!ready) return;
    scrub.min = String(this.firstCycle);
    scrub.max = String(this.cycle);
    if (this.mode === 'live') {
      scrub.value = String(this.cycle);
      const fps = this.reader.isOpen && this.fps > 0 ? ` · ${this.fps.toFixed(0)} pictures/s` : '';
      this.describe(this.reader.isOpen ? `live, watching${fps}` : 'live');
    }
  }

  describe(text) {
    this.els.where.textContent = text;
  }

  size(limit) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.min(limit, Math.max(16, Math.round((this.img.parentElement.clientWidth || 480) * dpr)));
    // Cropped, a stream's frames are half as high as wide (a bed of the
    // paper's mixture; snapshot.png fits its own height).
    const aspect = this.crop ? 0.5 : this.aspect;
    return [w, Math.min(limit, Math.max(16, Math.round(w * aspect)))];
  }

  schedule() {
    clearTimeout(this.timer);
    if (this.running && this.id !== null && this.mode === 'live' && !this.reader.isOpen) {
      this.timer = setTimeout(() => this.refresh(), PERIOD_MS);
    }
  }

  onFrame(frame) {
    this.pending = frame;
    if (!this.decoding) this.showPending();
  }

  async showPending() {
    while (this.pending) {
      const frame = this.pending;
      this.pending = null;
      this.decoding = true;
      await this.swap(frame.jpeg);
      this.decoding = false;
      this.shownCycle = frame.cycle;
      const now = performance.now();
      this.frameTimes.push(now);
      while (this.frameTimes.length > 2 && now - this.frameTimes[0] > 2000) this.frameTimes.shift();
      if (this.mode === 'replay') {
        this.els.scrub.value = String(frame.cycle);
        this.describe(`replay · cycle ${Math.round(frame.cycle)} · ${this.fps.toFixed(0)} pictures/s`);
      } else {
        this.updateScrubber();
      }
    }
  }

  onStreamEnd(why) {
    this.els.play.disabled = false;
    if (this.mode === 'replay') {
      // The replay reached its end: the picture stays where it stopped.
      this.mode = 'scrub';
      this.describe(why.error ? `replay stopped: ${why.error}`
        : `replay ended at cycle ${Math.round(this.shownCycle ?? 0)}`);
      this.updateScrubber();
    } else {
      // A live stream that ended (the server ended it, or the run did):
      // back to polled pictures.
      if (why.error) this.describe(`live (no stream: ${why.error})`);
      this.schedule();
    }
  }

  async swap(blob) {
    const url = URL.createObjectURL(blob);
    await new Promise((resolve) => {
      this.img.onload = resolve;
      this.img.onerror = resolve;
      this.img.src = url;
    });
    if (this.objectUrl) URL.revokeObjectURL(this.objectUrl);
    this.objectUrl = url;
    this.loaded += 1;
    this.img.dataset.loaded = String(this.loaded);
  }

  async refresh() {
    if (this.id === null || this.mode === 'replay' || (this.mode === 'live' && this.reader.isOpen)) return;
    if (this.busy) {
      this.again = true;
      return;
    }
    this.busy = true;
    this.again = false;
    const id = this.id;
    const mode = this.mode;
    const cycle = mode === 'scrub' ? Number(this.els.scrub.value) : null;
    try {
      const [w, h] = this.size(4096);
      const res = await fetch(urls.snapshot(id, w, h, false, cycle, this.crop), { cache: 'no-store' });
      if (this.id !== id || this.mode !== mode) return;
      if (!res.ok) {
        if (mode === 'scrub') {
          const { message } = await apiErrorOf(res, 'snapshot');
          this.describe(`cycle ${Math.round(cycle)}: ${message}`);
        }
        return;
      }
      await this.swap(await res.blob());
      if (mode === 'scrub') {
        this.shownCycle = Number(res.headers.get('X-Snapshot-Cycle'));
        this.describe(`cycle ${Math.round(this.shownCycle)} of the stored run (press live to return)`);
      }
    } catch {
      // The next tick tries again; the status line reports a dead server.
    } finally {
      this.busy = false;
      if (this.again) this.refresh();
      else this.schedule();
    }
  }
}
