// The bridge's HTTP side: viewer/public/ at /, three.js's build and addons (from
// node_modules) at /three/, and GET /api/models, the server's ListModels as JSON.
'use strict';
const fs = require('fs');
const path = require('path');
const { describeError } = require('./proto');

const PUBLIC_DIR = path.resolve(__dirname, '..', 'public');
const THREE_DIR = path.resolve(__dirname, '..', 'node_modules', 'three');
const TYPES = {
  '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8', '.json': 'application/json', '.png': 'image/png',
};

function reply(res, status, type, body) {
  res.writeHead(status, { 'Content-Type': type, 'Cache-Control': 'no-store' });
  res.end(body);
}

// The file under `root` that `relative` names, or null if it leaves `root`.
function safeJoin(root, relative) {
  const file = path.resolve(root, '.' + path.posix.normalize('/' + relative));
  return file.startsWith(root + path.sep) ? file : null;
}

function serveFile(res, root, relative) {
  const file = safeJoin(root, relative === '' ? 'index.html' : relative);
  if (!file) return reply(res, 404, 'text/plain', 'not found\n');
  fs.readFile(file, (err, body) => {
    if (err) return reply(res, 404, 'text/plain', 'not found\n');
    reply(res, 200, TYPES[path.extname(file)] || 'application/octet-stream', body);
  });
}

function serveModels(res, client) {
  client.ListModels({}, { deadline: Date.now() + 5000 }, (err, response) => {
    if (err) return reply(res, 502, 'application/json', JSON.stringify({ error: describeError(err) }));
    const models = response.models.map((m) => ({
      id: m.id, kind: m.kind, styles: m.styles, fps: m.fps, modes: m.modes,
      foot_contact_cleanup: m.foot_contact_cleanup,
    }));
    reply(res, 200, 'application/json', JSON.stringify({ models }));
  });
}

function makeHandler(client) {
  return (req, res) => {
    const url = new URL(req.url, 'http://localhost');
    const route = decodeURIComponent(url.pathname);
    if (req.method !== 'GET') return reply(res, 405, 'text/plain', 'GET only\n');
    if (route === '/api/models') return serveModels(res, client);
    if (route.startsWith('/three/build/') || route.startsWith('/three/examples/jsm/')) {
      return serveFile(res, THREE_DIR, route.slice('/three/'.length));
    }
    return serveFile(res, PUBLIC_DIR, route.slice(1));
  };
}

module.exports = { makeHandler };
