// A thin client of granserve's REST API (docs/api.md). Every call resolves
// to parsed JSON (or null for 204) and rejects with an ApiError carrying the
// server's {"error": {"code", "message", "field"}}.

export class ApiError extends Error {
  constructor(status, message, field) {
    // granserve's messages start with the field; name it only when missing.
    super(field && !message.includes(field) ? `${field}: ${message}` : message);
    this.status = status;
    this.field = field ?? null;
  }
}

/** The ApiError of a failed response: the server's message and field, or
 *  "`what`: HTTP n" when its body is not granserve's error. */
export async function apiErrorOf(res, what) {
  let err = null;
  try {
    err = (await res.json())?.error;
  } catch {
    err = null;
  }
  return new ApiError(res.status, err?.message ?? `${what}: HTTP ${res.status}`, err?.field);
}

async function request(method, path, body) {
  const init = { method, headers: {} };
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  let res;
  try {
    res = await fetch(path, init);
  } catch (e) {
    throw new ApiError(0, `cannot reach granserve: ${e.message}`);
  }
  if (res.status === 204) return null;
  if (!res.ok) throw await apiErrorOf(res, `${method} ${path}`);
  const text = await res.text();
  try {
    return text ? JSON.parse(text) : null;
  } catch {
    return null;
  }
}

const enc = encodeURIComponent;

/** "?a=1&b=2" of the defined entries of `params` ("" when none). */
function query(params = {}) {
  const q = Object.entries(params).filter(([, v]) => v !== undefined && v !== null && v !== '')
    .map(([k, v]) => `${enc(k)}=${enc(v)}`).join('&');
  return q ? `?${q}` : '';
}

export const api = {
  health: () => request('GET', '/api/health'),
  schema: () => request('GET', '/api/schema'),
  presets: async () => {
    const r = await request('GET', '/api/presets');
    return Array.isArray(r) ? r : (r?.presets ?? []);
  },
  preset: (name) => request('GET', `/api/presets/${enc(name)}`),
  sessions: async () => {
    const r = await request('GET', '/api/sessions');
    return Array.isArray(r) ? r : (r?.sessions ?? []);
  },
  session: (id) => request('GET', `/api/sessions/${enc(id)}`),
  create: (body) => request('POST', '/api/sessions', body),
  /** `pace` (optional): run in watch mode at that many simulated seconds a wall second. */
  run: (id, cycles, pace) =>
    request('POST', `/api/sessions/${enc(id)}/run`, pace ? { cycles, pace } : { cycles }),
  pause: (id) => request('POST', `/api/sessions/${enc(id)}/pause`),
  /** Watch mode: simulated seconds per wall second, null as fast as possible. */
  pace: (id, pace) => request('POST', `/api/sessions/${enc(id)}/pace`, { pace }),
  reset: (id) => request('POST', `/api/sessions/${enc(id)}/reset`),
  remove: (id) => request('DELETE', `/api/sessions/${enc(id)}`),
  patchConfig: (id, patch) => request('PATCH', `/api/sessions/${enc(id)}/config`, patch),
  occupation: (id, since = 0, every = 1) =>
    request('GET', `/api/sessions/${enc(id)}/occupation?since=${since}&every=${every}`),
  observables: (id) => request('GET', `/api/sessions/${enc(id)}/observables`),
  phaseCreate: (body) => request('POST', '/api/phase-diagrams', body),
  phaseJob: (id) => request('GET', `/api/phase-diagrams/${enc(id)}`),
  phaseCancel: (id) => request('DELETE', `/api/phase-diagrams/${enc(id)}`),
  sweepCreate: (body) => request('POST', '/api/sweeps', body),
  sweep: (id) => request('GET', `/api/sweeps/${enc(id)}`),
  sweepDelete: (id) => request('DELETE', `/api/sweeps/${enc(id)}`),
  analyses: () => request('GET', '/api/analyses'),
  analysis: (id, name, params) =>
    request('GET', `/api/sessions/${enc(id)}/analysis/${enc(name)}${query(params)}`),
};

/** URLs the page links to or loads directly. */
export const urls = {
  stream: (id) => `/api/sessions/${enc(id)}/stream`,
  // Every sample, streamed: without `limit` the CSV and NDJSON forms are
  // the whole series (the JSON form is paged).
  csv: (id) => `/api/sessions/${enc(id)}/occupation?format=csv`,
  ndjson: (id) => `/api/sessions/${enc(id)}/occupation?format=ndjson`,
  state: (id) => `/api/sessions/${enc(id)}/state`,
  observables: (id) => `/api/sessions/${enc(id)}/observables`,
  /** Cropped to the bed (`crop`), the server fits the height to it. */
  snapshot: (id, w, h, caption = false, cycle = null, crop = false) =>
    `/api/sessions/${enc(id)}/snapshot.png?width=${w}${crop ? '&crop=bed' : `&height=${h}`}` +
    `${caption ? '&caption=1' : ''}${cycle !== null ? `&cycle=${cycle}` : ''}`,
  /** The MJPEG frame stream: live, or a replay with `from` (and `pace`). */
  frames: (id, params) => `/api/sessions/${enc(id)}/frames${query(params)}`,
  // The whole stored run (the server's default range), captioned.
  movie: (id) => `/api/sessions/${enc(id)}/movie?caption=1`,
  // A sweep's points table, gransim sweep's points.csv.
  sweepCsv: (id) => `/api/sweeps/${enc(id)}?format=csv`,
};
