// "Save as PNG / SVG" for every chart of the page. uPlot draws on a canvas
// and has no vector export (its svg-image demo wraps the raster in a
// foreignObject), so the SVG is written here from what the plot holds: the
// data (u.data), each series' colour, dash, width and points (u.series), the
// scales through u.valToPos, the ticks uPlot chose (axis._splits, _values),
// the axis labels, a legend and a title. The phase diagram, a plain canvas,
// hands its own cells to the same writer (svgDocument). The PNG is the
// chart's canvas (uPlot draws its axes on it) under a title band and above
// a legend band, at the device's pixel ratio.
//
// A legend is [{label, stroke, dash, width, marker: 'dot'|'ring'|'square'|null,
// line: bool, fill}]; a chart with a compact legend of its own (the velocity
// plot) passes it, otherwise each shown series is one entry.

const NS = 'http://www.w3.org/2000/svg';
const FONT = 'system-ui, -apple-system, "Segoe UI", Roboto, sans-serif';
const INK = '#1d232b';
const GRID = '#eceff3';
const TITLE_LINE = 18;
const LEGEND_ROW = 18;

/** `title` cut at spaces into lines of about `width` pixels (14 px bold). */
function titleLines(title, width) {
  if (!title) return [];
  const per = Math.max(20, Math.floor((width - 16) / 8));
  const lines = [];
  let line = '';
  for (const word of String(title).split(' ')) {
    if (line && (line + ' ' + word).length > per) {
      lines.push(line);
      line = word;
    } else {
      line = line ? `${line} ${word}` : word;
    }
  }
  if (line) lines.push(line);
  return lines;
}

const titleHeight = (lines) => (lines.length ? lines.length * TITLE_LINE + 8 : 0);

/** `text` with the five XML specials escaped. */
export function xml(text) {
  return String(text).replace(/[&<>"']/g, (c) => ({
    '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&apos;',
  })[c]);
}

const num = (v) => Number(v.toFixed(2));

/** uPlot's resolved value of a series option that may be a function. */
function resolve(u, opt, i) {
  return typeof opt === 'function' ? opt(u, i) : opt;
}

/** The plotting area in CSS pixels. */
function plotBox(u) {
  const r = u.ctx.canvas.width / u.width || 1;  // uPlot's bbox is in canvas pixels
  return { left: u.bbox.left / r, top: u.bbox.top / r, width: u.bbox.width / r, height: u.bbox.height / r };
}

/** The legend uPlot would show: one entry per shown series. */
export function seriesLegend(u) {
  const out = [];
  u.series.forEach((s, i) => {
    if (i === 0 || s.show === false || s.label == null) return;
    const stroke = resolve(u, s.stroke, i) ?? INK;
    const bars = s.svg === 'bars';
    const points = !bars && pointsShown(u, i);
    out.push({
      label: s.label, stroke, dash: s.dash, width: s.width ?? 1,
      line: bars || hasLine(s), marker: bars ? 'square' : points ? 'dot' : null,
      fill: bars ? resolve(u, s.fill, i) : undefined,
    });
  });
  return out;
}

/** Whether series `s` is drawn as a line (not bars, not points alone: svg: 'points'). */
const hasLine = (s) => s.svg !== 'points' && (s.width ?? 1) > 0;

/** Whether uPlot draws the points of series `i` (its points.show is a function once built). */
function pointsShown(u, i) {
  const show = u.series[i].points?.show;
  return typeof show === 'function' ? Boolean(show(u, i)) : Boolean(show);
}

/** Rows of legend entries wrapped to `width` pixels: [[{entry, x}], ...]. */
function legendRows(legend, width) {
  const rows = [];
  let row = [];
  let x = 0;
  for (const e of legend) {
    const w = 34 + 6.6 * String(e.label).length + 16;
    if (row.length && x + w > width) {
      rows.push(row);
      row = [];
      x = 0;
    }
    row.push({ entry: e, x });
    x += w;
  }
  if (row.length) rows.push(row);
  return rows;
}

/** The SVG of one legend entry's swatch at (x, y), the row's middle. */
function swatch(e, x, y) {
  let s = '';
  if (e.marker === 'square') {
    return `<rect x="${x + 6}" y="${y - 6}" width="16" height="12" fill="${xml(e.fill ?? e.stroke)}" ` +
      `stroke="${xml(e.stroke)}"/>`;
  }
  if (e.line !== false) {
    s += `<line x1="${x}" y1="${y}" x2="${x + 28}" y2="${y}" stroke="${xml(e.stroke)}" ` +
      `stroke-width="${Math.max(1.5, e.width ?? 1.5)}"${dashAttr(e.dash)}/>`;
  }
  if (e.marker === 'dot' || e.marker === 'ring') {
    s += `<circle cx="${x + 14}" cy="${y}" r="3" fill="${e.marker === 'ring' ? '#fff' : xml(e.stroke)}" ` +
      `stroke="${xml(e.stroke)}" stroke-width="1.2"/>`;
  }
  return s;
}

const dashAttr = (dash) => (dash?.length ? ` stroke-dasharray="${dash.join(' ')}"` : '');

/**
 * A whole SVG document: `title` on top, `body` (SVG markup drawn in a box
 * of `width` x `height` pixels, shifted below the title), the legend below.
 */
export function svgDocument({ width, height, title, body, legend = [] }) {
  const rows = legendRows(legend, width - 20);
  const lines = titleLines(title, width);
  const top = titleHeight(lines);
  const total = top + height + (rows.length ? rows.length * LEGEND_ROW + 8 : 0);
  const parts = [`<svg xmlns="${NS}" width="${num(width)}" height="${num(total)}" ` +
    `viewBox="0 0 ${num(width)} ${num(total)}" font-family='${FONT}' font-size="12">`,
  `<rect width="100%" height="100%" fill="#ffffff"/>`];
  if (lines.length) {
    parts.push(`<text class="title" x="${num(width / 2)}" y="17" text-anchor="middle" font-size="14" ` +
      `font-weight="600" fill="${INK}">${lines.map((l, k) => `<tspan x="${num(width / 2)}" ` +
        `dy="${k ? TITLE_LINE : 0}">${xml(l)}</tspan>`).join('')}</text>`);
  }
  parts.push(`<g transform="translate(0 ${top})">${body}</g>`);
  if (rows.length) {
    parts.push(`<g class="legend" transform="translate(10 ${top + height + 4})">`);
    rows.forEach((row, k) => {
      const y = k * LEGEND_ROW + LEGEND_ROW / 2;
      for (const { entry, x } of row) {
        parts.push(`<g class="legend-entry">${swatch(entry, x, y)}<text x="${num(x + 34)}" y="${y + 4}" ` +
          `fill="${INK}">${xml(entry.label)}</text></g>`);
      }
    });
    parts.push('</g>');
  }
  parts.push('</svg>');
  return parts.join('\n');
}

/** The polyline pieces of series `i` (split at missing values unless spanGaps). */
function seriesPaths(u, i) {
  const s = u.series[i];
  const xs = u.data[0];
  const ys = u.data[i];
  const box = plotBox(u);
  const log = u.scales[s.scale]?.distr === 3;
  const pieces = [];
  let cur = [];
  const flush = () => {
    if (cur.length) pieces.push(cur);
    cur = [];
  };
  for (let k = 0; k < xs.length; k++) {
    const y = ys[k];
    if (y == null || !Number.isFinite(y) || (log && y <= 0)) {
      if (y === null && !s.spanGaps) flush();
      continue;
    }
    cur.push([num(box.left + u.valToPos(xs[k], 'x')), num(box.top + u.valToPos(y, s.scale))]);
  }
  flush();
  return pieces;
}

/** The SVG of series `i`: bars, a line, and/or points. */
function seriesSvg(u, i) {
  const s = u.series[i];
  const stroke = resolve(u, s.stroke, i) ?? INK;
  const out = [];
  const label = xml(s.label ?? `series ${i}`);
  if (s.svg === 'bars') {
    // uPlot's bars path builder; the histograms here use size 0.9 of a bin.
    const box = plotBox(u);
    const xs = u.data[0];
    const step = xs.length > 1 ? Math.abs(u.valToPos(xs[1], 'x') - u.valToPos(xs[0], 'x')) : 10;
    const w = step * 0.9;
    const zero = box.top + u.valToPos(0, s.scale);
    const fill = resolve(u, s.fill, i) ?? stroke;
    const rects = [];
    xs.forEach((x, k) => {
      const y = u.data[i][k];
      if (y == null) return;
      const py = box.top + u.valToPos(y, s.scale);
      rects.push(`<rect x="${num(box.left + u.valToPos(x, 'x') - w / 2)}" y="${num(Math.min(py, zero))}" ` +
        `width="${num(w)}" height="${num(Math.abs(zero - py))}"/>`);
    });
    return `<g class="series bars" data-label="${label}" fill="${xml(fill)}" stroke="${xml(stroke)}" ` +
      `stroke-width="1">${rects.join('')}</g>`;
  }
  const pieces = seriesPaths(u, i);
  if (hasLine(s)) {
    const d = pieces.filter((p) => p.length > 1)
      .map((p) => `M${p.map(([x, y]) => `${x} ${y}`).join('L')}`).join('');
    out.push(`<path class="series line" data-label="${label}" d="${d}" fill="none" stroke="${xml(stroke)}" ` +
      `stroke-width="${s.width ?? 1}" stroke-linejoin="round"${dashAttr(s.dash)}/>`);
  }
  if (pointsShown(u, i)) {
    const p = s.points ?? {};
    const r = (typeof p.size === 'number' ? p.size : 5) / 2;
    const fill = resolve(u, p.fill, i) ?? stroke;
    const pts = pieces.flat().map(([x, y]) => `<circle cx="${x}" cy="${y}" r="${r}"/>`).join('');
    out.push(`<g class="series points" data-label="${label}" fill="${xml(fill)}" ` +
      `stroke="${xml(resolve(u, p.stroke, i) ?? stroke)}" stroke-width="1">${pts}</g>`);
  }
  return out.join('\n');
}

/** Ticks, tick labels, grid lines and the label of each shown axis. */
function axesSvg(u) {
  const box = plotBox(u);
  const out = [`<rect x="${num(box.left)}" y="${num(box.top)}" width="${num(box.width)}" ` +
    `height="${num(box.height)}" fill="none" stroke="#c3cad3"/>`];
  u.axes.forEach((a, k) => {
    if (a.show === false || !a._splits) return;
    const key = a.scale ?? (k === 0 ? 'x' : 'y');
    const values = a._values ?? [];
    const horizontal = a.side === 0 || a.side === 2;
    const ticks = [];
    const grid = [];
    a._splits.forEach((v, j) => {
      if (v == null) return;
      const p = u.valToPos(v, key);
      if (!(p >= -0.5 && p <= (horizontal ? box.width : box.height) + 0.5)) return;
      const text = values[j] ?? '';
      if (horizontal) {
        const x = num(box.left + p);
        const y = box.top + box.height;
        grid.push(`M${x} ${num(box.top)}V${num(y)}`);
        ticks.push(`<line x1="${x}" y1="${num(y)}" x2="${x}" y2="${num(y + 5)}" stroke="${INK}"/>` +
          (text === '' ? '' : `<text x="${x}" y="${num(y + 18)}" text-anchor="middle">${xml(text)}</text>`));
      } else {
        const y = num(box.top + p);
        const right = a.side === 1;
        const x = right ? box.left + box.width : box.left;
        grid.push(`M${num(box.left)} ${y}H${num(box.left + box.width)}`);
        ticks.push(`<line x1="${num(x)}" y1="${y}" x2="${num(x + (right ? 5 : -5))}" y2="${y}" stroke="${INK}"/>` +
          (text === '' ? '' : `<text x="${num(x + (right ? 8 : -8))}" y="${num(y + 4)}" ` +
            `text-anchor="${right ? 'start' : 'end'}">${xml(text)}</text>`));
      }
    });
    if (a.grid?.show !== false) {
      out.push(`<path class="grid" d="${grid.join('')}" stroke="${GRID}" fill="none"/>`);
    }
    out.push(`<g class="axis" data-axis="${k}" fill="${INK}">${ticks.join('')}`);
    if (a.label) {
      const size = a._size ?? 50;
      const label = xml(a.label);
      if (horizontal) {
        out.push(`<text class="axis-label" x="${num(box.left + box.width / 2)}" ` +
          `y="${num(box.top + box.height + Math.min(size, 30) + 14)}" text-anchor="middle" font-size="13">${label}</text>`);
      } else {
        const x = a.side === 1 ? box.left + box.width + size + 14 : box.left - size - 8;
        const y = box.top + box.height / 2;
        out.push(`<text class="axis-label" x="${num(x)}" y="${num(y)}" text-anchor="middle" font-size="13" ` +
          `transform="rotate(-90 ${num(x)} ${num(y)})">${label}</text>`);
      }
    }
    out.push('</g>');
  });
  return out.join('\n');
}

/**
 * The SVG document of uPlot `u`: `title`, `legend` (default: one entry per
 * shown series) and `extra(u, box)`, markup drawn over the plot (the
 * occupation chart's live-change markers and stays strip).
 */
export function uplotSvg(u, { title, legend, extra } = {}) {
  return svgDocument({ width: u.width, height: u.height, title, body: uplotBody(u, extra),
    legend: legend ?? seriesLegend(u) });
}

let clips = 0;

/** The markup of uPlot `u` (axes, then its series clipped to the plot), `u.width` x `u.height`. */
export function uplotBody(u, extra) {
  const box = plotBox(u);
  const clip = `plot-clip-${++clips}`;
  const series = u.series.map((s, i) => (i === 0 || s.show === false ? '' : seriesSvg(u, i)))
    .filter(Boolean).join('\n');
  return [axesSvg(u),
    `<clipPath id="${clip}"><rect x="${num(box.left)}" y="${num(box.top)}" width="${num(box.width)}" ` +
      `height="${num(box.height)}"/></clipPath>`,
    `<g clip-path="url(#${clip})">${series}${extra ? extra(u, box) : ''}</g>`].join('\n');
}

/** One canvas holding `canvases` one below the other (the same width). */
export function stackCanvases(canvases) {
  if (canvases.length === 1) return canvases[0];
  const out = document.createElement('canvas');
  out.width = Math.max(...canvases.map((c) => c.width));
  out.height = canvases.reduce((h, c) => h + c.height, 0);
  const ctx = out.getContext('2d');
  let y = 0;
  for (const c of canvases) {
    ctx.drawImage(c, 0, y);
    y += c.height;
  }
  return out;
}

/**
 * A PNG (a Blob) of `canvas` (at the device's pixel ratio, `cssWidth` wide)
 * with `title` above it and `legend` below.
 */
export function canvasPng(canvas, { title, legend = [], cssWidth } = {}) {
  const r = cssWidth ? canvas.width / cssWidth : devicePixelRatio;
  const width = canvas.width / r;
  const rows = legendRows(legend, width - 20);
  const lines = titleLines(title, width);
  const top = titleHeight(lines);
  const height = canvas.height / r;
  const total = top + height + (rows.length ? rows.length * LEGEND_ROW + 8 : 0);
  const out = document.createElement('canvas');
  out.width = canvas.width;
  out.height = Math.round(total * r);
  const ctx = out.getContext('2d');
  ctx.fillStyle = '#ffffff';
  ctx.fillRect(0, 0, out.width, out.height);
  ctx.drawImage(canvas, 0, Math.round(top * r));
  ctx.scale(r, r);
  ctx.fillStyle = INK;
  ctx.font = `600 14px ${FONT}`;
  ctx.textAlign = 'center';
  lines.forEach((l, k) => ctx.fillText(l, width / 2, 17 + k * TITLE_LINE));
  ctx.font = `12px ${FONT}`;
  ctx.textAlign = 'left';
  rows.forEach((row, k) => {
    const y = top + height + 4 + k * LEGEND_ROW + LEGEND_ROW / 2;
    for (const { entry: e, x: x0 } of row) {
      const x = 10 + x0;
      ctx.save();
      ctx.strokeStyle = e.stroke;
      ctx.fillStyle = e.fill ?? e.stroke;
      if (e.marker === 'square') {
        ctx.fillRect(x + 6, y - 6, 16, 12);
        ctx.strokeRect(x + 6, y - 6, 16, 12);
      } else {
        if (e.line !== false) {
          ctx.lineWidth = Math.max(1.5, e.width ?? 1.5);
          ctx.setLineDash(e.dash ?? []);
          ctx.beginPath();
          ctx.moveTo(x, y);
          ctx.lineTo(x + 28, y);
          ctx.stroke();
        }
        if (e.marker === 'dot' || e.marker === 'ring') {
          ctx.setLineDash([]);
          ctx.lineWidth = 1.2;
          ctx.fillStyle = e.marker === 'ring' ? '#fff' : e.stroke;
          ctx.beginPath();
          ctx.arc(x + 14, y, 3, 0, 2 * Math.PI);
          ctx.fill();
          ctx.stroke();
        }
      }
      ctx.restore();
      ctx.fillText(e.label, x + 34, y + 4);
    }
  });
  // Synchronously (toDataURL, not toBlob): the download then starts in the
  // click's own task, which Chromium requires of a page's later downloads.
  const bytes = atob(out.toDataURL('image/png').split(',')[1]);
  const buf = new Uint8Array(bytes.length);
  for (let k = 0; k < bytes.length; k++) buf[k] = bytes.charCodeAt(k);
  return new Blob([buf], { type: 'image/png' });
}

/** The PNG of uPlot `u`: its canvas (plot and axes), a title and a legend. */
export function uplotPng(u, { title, legend } = {}) {
  return canvasPng(u.ctx.canvas, { title, legend: legend ?? seriesLegend(u), cssWidth: u.width });
}

/** Hands `blob` to the browser as a download named `name`. */
export function saveBlob(blob, name) {
  const url = URL.createObjectURL(blob);
  const a = Object.assign(document.createElement('a'), { href: url, download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 60000);
}

/** "granserve-s1-velocity": letters, digits, dots, dashes and underscores only. */
export function fileStem(...parts) {
  return ['granserve', ...parts].filter((p) => p !== undefined && p !== null && p !== '')
    .map((p) => String(p).replace(/[^A-Za-z0-9._-]+/g, '-').replace(/^-+|-+$/g, '')).join('-');
}

/**
 * Two small buttons, "PNG" and "SVG", appended to `host`. `chart()` answers
 * {png: () => Blob, svg: () => string, name} for the chart as it is now, or
 * null when there is nothing to save.
 */
export function saveButtons(host, chart) {
  const box = document.createElement('span');
  box.className = 'save-chart';
  box.append('save as ');
  for (const kind of ['png', 'svg']) {
    const b = document.createElement('button');
    b.type = 'button';
    b.className = `save-${kind}`;
    b.textContent = kind.toUpperCase();
    b.title = kind === 'png' ? 'save this chart as a PNG picture'
      : 'save this chart as an SVG drawing (vector: lines, points, axes, legend)';
    b.addEventListener('click', () => {
      const c = chart();
      if (!c) return;
      try {
        const blob = kind === 'png' ? c.png() : new Blob([c.svg()], { type: 'image/svg+xml' });
        saveBlob(blob, `${c.name}.${kind}`);
      } catch (e) {
        console.warn('granserve: cannot save the chart:', e);
      }
    });
    box.append(b);
  }
  host.append(box);
  return box;
}
