// The session's downloads: its whole occupation series (CSV, NDJSON: every
// sample, however long the run; columns t, cycle, .., left_light, ..), its state,
// observables, a captioned snapshot and a movie, each a link to the server.
import { urls } from './api.js';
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
  $('dl-png').href = urls.snapshot(id, w, h, true);
  $('dl-png').download = `granserve-${id}-snapshot.png`;
  // The server names the file (s1-cycles-0-250.mp4): the range is its own.
  $('dl-movie').hidden = model === 'meanfield';
  $('dl-movie').href = urls.movie(id);
}
