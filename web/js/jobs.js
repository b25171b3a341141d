// Following a job of the server (a sweep, a phase diagram) until it ends:
// the one polling loop of the page (js/sweep.js, js/phase.js).

const ACTIVE = new Set(['queued', 'running']);

/** Whether a job in `state` may still change. */
export const isActive = (state) => ACTIVE.has(state);

/**
 * Shows `status` with `onStatus` and fetches the job again (`fetch(id)`)
 * every `interval` ms while it is queued or running. Stops as soon as
 * `isCurrent()` turns false (the user started another job or cancelled):
 * resolves to null then, else to the job's last status. A failed fetch
 * rejects, with its error.
 */
export async function pollJob({ status, fetch, isCurrent, onStatus, interval }) {
  for (;;) {
    if (!isCurrent()) return null;
    onStatus(status);
    if (!isActive(status.state)) return status;
    await new Promise((r) => setTimeout(r, interval));
    if (!isCurrent()) return null;
    const next = await fetch(status.id);
    if (!isCurrent()) return null;
    status = next;
  }
}
