// The server's JSON API (services/http_front.h): effort.v1 messages in the proto3 JSON mapping.
// Every failure becomes an Error whose message is the server's own.

let token = '';
export function setToken(t) { token = t.trim(); }

async function reach(send) {
  try {
    return await send();
  } catch (e) {
    throw new Error('cannot reach the server: ' + e.message);
  }
}

async function call(path, body) {
  const headers = {};
  if (token) headers['Authorization'] = 'Bearer ' + token;
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  const res = await reach(() => fetch(path, { method: body === undefined ? 'GET' : 'POST', headers, body: body === undefined ? undefined : JSON.stringify(body) }));
  return check(res);
}

async function check(res) {
  if (!res.ok) {
    let message = `HTTP ${res.status}`;
    try {
      const err = (await res.json()).error;
      if (err) message = `${err.code} (HTTP ${res.status}): ${err.message}`;
    } catch (_) { /* not JSON: keep the status */ }
    throw new Error(message);
  }
  return res;
}

export async function info() { return (await call('/api/info')).json(); }
export async function generate(request) { return (await call('/api/generate', request)).json(); }
export async function effort(motion) { return (await call('/api/effort', { motion })).json(); }
export async function exportFile(motion, format) { return (await call('/api/export?format=' + format, { motion })).blob(); }
export async function transfer(request) { return (await call('/api/transfer', request)).json(); }

// A motion file as the run reads it (/api/import): a .bvh through the server's retargeting and
// feature pipeline, so that it can be edited.
export async function importMotion(file, format) {
  const headers = { 'Content-Type': 'application/octet-stream' };
  if (token) headers['Authorization'] = 'Bearer ' + token;
  return (await check(await reach(() => fetch('/api/import?format=' + format, { method: 'POST', headers, body: file })))).json();
}

// The server-sent events of /api/generate/stream and /api/edit/stream: `onStep(step, steps)` per
// DDIM step, then the result (an `error` event is thrown as the server's message).
async function streamed(path, body, onStep) {
  const res = await call(path, body);
  const reader = res.body.getReader();
  const decoder = new TextDecoder();
  let text = '';
  for (;;) {
    const { value, done } = await reader.read();
    if (value) text += decoder.decode(value, { stream: true });
    for (let end; (end = text.indexOf('\n\n')) >= 0;) {
      const block = text.slice(0, end);
      text = text.slice(end + 2);
      const name = /^event: (.*)$/m.exec(block), data = /^data: (.*)$/m.exec(block);
      if (!name || !data) continue;
      const payload = JSON.parse(data[1]);
      if (name[1] === 'step') onStep(payload.step, payload.steps);
      else if (name[1] === 'result') return payload;
      else if (name[1] === 'error') throw new Error(`${payload.error.code}: ${payload.error.message}`);
    }
    if (done) throw new Error(`${path}: the server closed the stream before its result`);
  }
}
export function generateStream(request, onStep) { return streamed('/api/generate/stream', request, onStep); }
export function editStream(request, onStep) { return streamed('/api/edit/stream', request, onStep); }
