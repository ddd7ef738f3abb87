// The server's JSON API (services/http_front.h): effort.v1 messages in the proto3 JSON mapping.
// Every failure becomes an Error whose message is the server's own.

let token = '';
export function setToken(t) { token = t.trim(); }

async function call(path, body) {
  const headers = {};
  if (token) headers['Authorization'] = 'Bearer ' + token;
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  let res;
  try {
    res = await fetch(path, { method: body === undefined ? 'GET' : 'POST', headers, body: body === undefined ? undefined : JSON.stringify(body) });
  } catch (e) {
    throw new Error('cannot reach the server: ' + e.message);
  }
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
