// The snapshot image: fetched from /snapshot.png a few times a second while
// the session runs (one request at a time, so a slow server is never
// flooded), once when it is shown or paused. Images are swapped only when
// complete, so the picture never flickers.
import { urls } from './api.js';

const PERIOD_MS = 300;  // ~3 pictures per second while running
// While watching (a paced run), as often as one request after the other
// allows, up to ~20 pictures a second.
const WATCH_PERIOD_MS = 50;

export class SnapshotView {
  constructor(img) {
    this.img = img;
    this.id = null;
    this.running = false;
    this.busy = false;
    this.again = false;     // a refresh was asked for while one was under way
    this.loaded = 0;        // images shown so far (read by the browser test)
    this.objectUrl = null;
    this.timer = null;
    this.aspect = 0.75;
    this.watching = false;  // a paced run: refresh faster
  }

  /** A paced run is watched: pictures as fast as they come (one at a time). */
  setWatching(watching) {
    this.watching = watching;
    this.schedule();
  }

  /** Shows session `id` (null hides the image); `box` gives the aspect ratio. */
  show(id, box) {
    this.id = id;
    this.img.hidden = id === null;
    if (box?.width > 0 && box?.height > 0) {
      // The renderer adds a band below the base and margins; a little extra
      // height keeps the box as large as the width allows.
      this.aspect = Math.min(1.4, Math.max(0.35, (box.height * 1.08) / box.width));
    }
    this.refresh();
  }

  setRunning(running) {
    const was = this.running;
    this.running = running;
    if (running && !was) this.schedule();
    if (!running && was) this.refresh();  // the final state of the run
  }

  schedule() {
    clearTimeout(this.timer);
    if (this.running && this.id !== null) {
      this.timer = setTimeout(() => this.refresh(), this.watching ? WATCH_PERIOD_MS : PERIOD_MS);
    }
  }

  async refresh() {
    if (this.id === null) return;
    if (this.busy) {
      this.again = true;
      return;
    }
    this.busy = true;
    this.again = false;
    const id = this.id;
    try {
      const dpr = window.devicePixelRatio || 1;
      const w = Math.min(4096, Math.round((this.img.parentElement.clientWidth || 480) * dpr));
      const h = Math.min(4096, Math.round(w * this.aspect));
      const res = await fetch(urls.snapshot(id, w, h), { cache: 'no-store' });
      if (!res.ok || this.id !== id) return;
      const blob = await res.blob();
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
    } catch {
      // The next tick tries again; the status line reports a dead server.
    } finally {
      this.busy = false;
      if (this.again) this.refresh();
      else this.schedule();
    }
  }
}
