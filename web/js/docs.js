// The documentation inside the product: docs.html?doc=NAME.md renders
// /docs/NAME.md (served read-only by granserve) with marked, its figures
// and links resolved against /docs/; docs.html?api renders the API
// reference from /api/openapi.json, one entry per route and method.
import { marked } from '/node_modules/marked/lib/marked.esm.js';

const main = document.getElementById('doc');

function escapeHtml(s) {
  return String(s ?? '').replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
}

function slug(text) {
  return text.toLowerCase().replace(/[^a-z0-9 _-]/g, '').trim().replace(/\s+/g, '-');
}

/** Relative links of a document in /docs/: figures load from there, other
 *  documents open in this viewer, anchors get ids. */
function resolveLinks(root) {
  for (const img of root.querySelectorAll('img[src]')) {
    const src = img.getAttribute('src');
    if (!/^[a-z]+:|^\//.test(src)) img.src = `/docs/${src.replace(/^\.\//, '')}`;
    img.loading = 'lazy';
  }
  for (const a of root.querySelectorAll('a[href]')) {
    const href = a.getAttribute('href');
    if (/^[a-z]+:|^#/.test(href)) continue;
    const [path, hash] = href.replace(/^\.\//, '').replace(/^docs\//, '').split('#');
    if (/^[a-z0-9_-]+\.md$/.test(path)) {
      a.href = `/docs.html?doc=${path}${hash ? `#${hash}` : ''}`;
    } else if (!path.startsWith('/') && !path.startsWith('..')) {
      a.href = `/docs/${path}`;
    }
  }
  for (const h of root.querySelectorAll('h1, h2, h3, h4')) if (!h.id) h.id = slug(h.textContent);
}

async function showDoc(name) {
  if (!/^[a-z0-9_-]+\.md$/.test(name)) {
    main.innerHTML = `<p class="pd-error">no document "${escapeHtml(name)}": a name like reproduction.md</p>`;
    return;
  }
  const res = await fetch(`/docs/${name}`);
  if (!res.ok) {
    main.innerHTML = `<p class="pd-error">/docs/${escapeHtml(name)}: HTTP ${res.status}</p>`;
    return;
  }
  main.innerHTML = marked.parse(await res.text());
  resolveLinks(main);
  document.title = `granserve: ${main.querySelector('h1')?.textContent ?? name}`;
  // ?section=panels4: the first heading that is that word or starts with it
  // and a space (a preset family's section of the reproduction).
  const section = new URLSearchParams(location.search).get('section');
  const target = section ? [...main.querySelectorAll('h2, h3')].find((h) =>
    h.textContent === section || h.textContent.startsWith(`${section} `)) : null;
  if (target) {
    target.classList.add('target');
    target.scrollIntoView();
  } else if (location.hash) {
    document.getElementById(location.hash.slice(1))?.scrollIntoView();
  }
}

function schemaText(s) {
  if (!s) return '';
  if (s.$ref) return s.$ref.split('/').pop();
  const parts = [s.type ?? ''];
  if (s.enum) parts.push(`one of ${s.enum.join(', ')}`);
  if (s.minimum !== undefined) parts.push(`${s.exclusiveMinimum ? '>' : '≥'} ${s.minimum}`);
  if (s.maximum !== undefined) parts.push(`${s.exclusiveMaximum ? '<' : '≤'} ${s.maximum}`);
  if (s.default !== undefined) parts.push(`default ${JSON.stringify(s.default)}`);
  return parts.filter(Boolean).join(', ');
}

async function showApi() {
  const doc = await (await fetch('/api/openapi.json')).json();
  const out = [`<h1>${escapeHtml(doc.info?.title ?? 'API')} <span class="note">${escapeHtml(doc.info?.version ?? '')}</span></h1>`,
    `<p>${escapeHtml(doc.info?.description ?? '')}</p>`,
    '<p class="note">Rendered from <a href="/api/openapi.json">/api/openapi.json</a>; ' +
    'the <a href="/docs.html?doc=api.md">API guide</a> has the examples.</p>', '<nav class="api-index"><ul>'];
  const entries = [];
  for (const [path, item] of Object.entries(doc.paths ?? {})) {
    for (const method of ['get', 'post', 'put', 'patch', 'delete']) {
      if (item[method]) entries.push({ path, method, op: item[method], shared: item.parameters ?? [] });
    }
  }
  for (const e of entries) {
    const id = slug(`${e.method} ${e.path}`);
    out.push(`<li><a href="#${id}"><code>${e.method.toUpperCase()} ${escapeHtml(e.path)}</code></a></li>`);
  }
  out.push('</ul></nav>');
  for (const e of entries) {
    const id = slug(`${e.method} ${e.path}`);
    out.push(`<section class="api-op" id="${id}"><h2><code>${e.method.toUpperCase()} ${escapeHtml(e.path)}</code></h2>`);
    out.push(`<p>${escapeHtml(e.op.summary ?? '')}</p>`);
    if (e.op.description) out.push(`<p>${escapeHtml(e.op.description)}</p>`);
    const params = [...e.shared, ...(e.op.parameters ?? [])];
    if (params.length) {
      out.push('<table class="api-params"><thead><tr><th>parameter</th><th>in</th><th>allowed</th><th></th></tr></thead><tbody>');
      for (const p of params) {
        out.push(`<tr><td><code>${escapeHtml(p.name)}</code>${p.required ? ' (required)' : ''}</td>` +
          `<td>${escapeHtml(p.in)}</td><td>${escapeHtml(schemaText(p.schema))}</td>` +
          `<td>${escapeHtml(p.description ?? '')}</td></tr>`);
      }
      out.push('</tbody></table>');
    }
    const body = e.op.requestBody?.content?.['application/json']?.schema;
    if (body) out.push(`<p>Body: JSON <code>${escapeHtml(schemaText(body))}</code></p>`);
    const codes = Object.entries(e.op.responses ?? {}).map(([code, r]) =>
      `<li><b>${escapeHtml(code)}</b> ${escapeHtml(r.description ?? r.$ref?.split('/').pop() ?? '')}</li>`);
    if (codes.length) out.push(`<ul class="api-responses">${codes.join('')}</ul>`);
    out.push('</section>');
  }
  main.innerHTML = out.join('\n');
  if (location.hash) document.getElementById(location.hash.slice(1))?.scrollIntoView();
}

const q = new URLSearchParams(location.search);
(q.has('api') ? showApi() : showDoc(q.get('doc') ?? 'reproduction.md')).catch((e) => {
  main.innerHTML = `<p class="pd-error">${escapeHtml(e.message)}</p>`;
});
