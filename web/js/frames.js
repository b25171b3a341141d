// Reads GET /api/sessions/{id}/frames (MJPEG: multipart/x-mixed-replace,
// one JPEG a part with X-Cycle and X-Time headers) with fetch, so that the
// page knows each picture's cycle, counts the pictures and hears the end of
// a replay, which an <img> pointed at the stream would hide.
import { apiErrorOf } from './api.js';

const CRLF2 = [13, 10, 13, 10];

function indexOf(buf, pattern, from = 0) {
  outer: for (let i = from; i + pattern.length <= buf.length; i += 1) {
    for (let k = 0; k < pattern.length; k += 1) if (buf[i + k] !== pattern[k]) continue outer;
    return i;
  }
  return -1;
}

function concat(a, b) {
  if (a.length === 0) return b;
  const out = new Uint8Array(a.length + b.length);
  out.set(a);
  out.set(b, a.length);
  return out;
}

export class FrameReader {
  /**
   * onFrame({jpeg: Blob, cycle, t}) for each picture; onEnd({error?}) when
   * the stream ends (a replay's last picture, the server's refusal, a lost
   * connection), never after close().
   */
  constructor(onFrame, onEnd) {
    this.onFrame = onFrame;
    this.onEnd = onEnd;
    this.controller = null;
    this.frames = 0;
  }

  open(url) {
    this.close();
    const controller = new AbortController();
    this.controller = controller;
    this.read(url, controller).catch(() => {});
  }

  close() {
    this.controller?.abort();
    this.controller = null;
  }

  get isOpen() { return this.controller !== null; }

  async read(url, controller) {
    const live = () => this.controller === controller;
    let res;
    try {
      res = await fetch(url, { signal: controller.signal, cache: 'no-store' });
    } catch (e) {
      if (live()) this.end({ error: `no stream: ${e.message}` });
      return;
    }
    if (!res.ok) {
      const error = (await apiErrorOf(res, 'frames')).message;
      if (live()) this.end({ error });
      return;
    }
    const reader = res.body.getReader();
    const text = new TextDecoder();
    let buf = new Uint8Array(0);
    for (;;) {
      let chunk;
      try {
        chunk = await reader.read();
      } catch (e) {
        if (live()) this.end({ error: `the stream broke: ${e.message}` });
        return;
      }
      if (!live()) return;
      if (chunk.done) break;
      buf = concat(buf, chunk.value);
      for (;;) {
        const headEnd = indexOf(buf, CRLF2);
        if (headEnd < 0) break;
        const head = text.decode(buf.subarray(0, headEnd));
        const length = Number(/Content-Length:\s*(\d+)/i.exec(head)?.[1]);
        const start = headEnd + 4;
        if (!Number.isFinite(length) || buf.length < start + length + 2) break;
        const jpeg = new Blob([buf.slice(start, start + length)], { type: 'image/jpeg' });
        const cycle = Number(/X-Cycle:\s*(\S+)/i.exec(head)?.[1]);
        const t = Number(/X-Time:\s*(\S+)/i.exec(head)?.[1]);
        buf = buf.slice(start + length + 2);
        this.frames += 1;
        this.onFrame({ jpeg, cycle, t });
      }
    }
    if (live()) this.end({});
  }

  end(why) {
    this.controller = null;
    this.onEnd(why);
  }
}
