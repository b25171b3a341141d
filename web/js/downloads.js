// The session's downloads: its whole occupation series (CSV, NDJSON: every
// sample, however long the run; columns t, cycle, .., left_light, ..), its state,
// observables, a captioned snapshot and a movie, each a link to the server.
import { api, urls } from './api.js';
import { state } from './page_state.js';
import { $ } from './ui.js';

/**
 * The downloaded snapshot's size: the box's aspect (with the renderer's band
 * below the base and the caption's above), its longer side 1600 pixels. A
 * fixed 1600 x 1200 around a tall, narrow box was two thirds white.
 */
export function snapshotSize(box) {
  if (!(box?.width > 0 && box?.height > 0)) return [1600, 1200];
  const aspect = Math.min(4, Math.max(0.25, (box.height * 1.08 + 0.1 * box.width) / box.width));
  return aspect >= 1 ? [Math.max(480, Math.round(1600 / aspect)), 1600]
    : [1600, Math.round(1600 * aspect)];
}

/** Points the download links at session `id` (no picture for the mean field). */
export function setDownloads(id, model) {
  $('downloads').hidden = false;
  $('dl-csv').href = urls.csv(id);
  $('dl-csv').download = `granserve-${id}-occupation.csv`;
  $('dl-json').href = urls.ndjson(id);
  $('dl-json').download = `granserve-${id}-occupation.ndjson`;
  $('dl-state').href = urls.state(id);
  $('dl-state').download = `granserve-${id}-state.json`;
  $('dl-obs').href = urls.observables(id);
  $('dl-obs').download = `granserve-${id}-observables.json`;
  $('dl-png').hidden = model === 'meanfield';
  // Downloads carry their stamp (t, cycle, preset, who is left); the live
  // picture on the page does not need one.
  const [w, h] = snapshotSize(state.current?.config?.box);
  const crop = Boolean($('sc-crop')?.checked);  // the server fits the height to the bed
  $('dl-png').href = urls.snapshot(id, crop ? 1600 : w, h, true, null, crop);
  $('dl-png').download = `granserve-${id}-snapshot.png`;
  // The server names the file (s1-cycles-0-250.mp4): the range is its own.
  $('dl-movie').hidden = model === 'meanfield';
  $('dl-movie').href = urls.movie(id);
}

// A movie takes seconds to minutes to make: the link fetches it itself,
// says how far the server is (GET /api/analyses lists the movie with its
// fraction of frames), then hands the file to the browser. A second click
// while one is made, or a busy server, says so instead of a silent 503.
let movieBusy = false;

async function downloadMovie(event) {
  event.preventDefault();
  const link = event.currentTarget;
  const progress = $('dl-progress');
  if (movieBusy) {
    progress.textContent = 'a movie is being made already: wait for it';
    return;
  }
  movieBusy = true;
  const id = state.current?.id;
  const poll = setInterval(async () => {
    try {
      const running = (await api.analyses()).running ?? [];
      const m = running.find((a) => a.analysis === 'movie' && a.session === id);
      if (m) progress.textContent = `making the movie: ${Math.round(100 * m.progress)} % of the frames`;
    } catch { /* the status line says when the server is gone */ }
  }, 500);
  progress.textContent = 'making the movie…';
  try {
    const res = await fetch(link.href, { cache: 'no-store' });
    if (!res.ok) {
      const body = await res.json().catch(() => ({}));
      progress.textContent = `no movie: ${body.error?.message ?? res.statusText}`;
      return;
    }
    const name = /filename="([^"]+)"/.exec(res.headers.get('Content-Disposition') ?? '')?.[1] ??
      `granserve-${id}.mp4`;
    const url = URL.createObjectURL(await res.blob());
    const a = Object.assign(document.createElement('a'), { href: url, download: name });
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 60000);
    progress.textContent = `movie ready: ${name}`;
  } catch (e) {
    progress.textContent = `no movie: ${e.message}`;
  } finally {
    clearInterval(poll);
    movieBusy = false;
  }
}

/** Wires the movie link (once, at the page's start). */
export function initDownloads() {
  $('dl-movie').addEventListener('click', downloadMovie);
}
