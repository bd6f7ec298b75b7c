#!/usr/bin/env node
// The StyleMotion live viewer's bridge: serves the page (viewer/public/) and three.js
// over HTTP, and turns each WebSocket (/session) into one gRPC Session on the server.
//   node viewer/bridge.js --server=127.0.0.1:50051 [--port=8080] [--host=127.0.0.1]
//       [--auth_token_file=FILE]
// --port=0 picks a free port; the real one is printed: "viewer on http://HOST:PORT/".
// A server with --auth_tokens_file wants a bearer token on every call: the first
// line of --auth_token_file, else $STYLEMOTION_AUTH_TOKEN (as the CLI takes it).
'use strict';
const fs = require('fs');
const http = require('http');
const { WebSocketServer } = require('ws');
const { makeClient } = require('./lib/proto');
const { makeHandler } = require('./lib/http_routes');
const { SessionBridge } = require('./lib/session_bridge');

const USAGE = 'usage: node viewer/bridge.js --server=HOST:PORT [--port=8080] ' +
  '[--host=127.0.0.1] [--auth_token_file=FILE]';

// The bearer token: --auth_token_file's first line, or $STYLEMOTION_AUTH_TOKEN.
function readToken(file) {
  if (!file) return process.env.STYLEMOTION_AUTH_TOKEN || '';
  let text;
  try {
    text = fs.readFileSync(file, 'utf8');
  } catch (err) {
    console.error(`--auth_token_file: cannot read ${file}: ${err.message}`);
    process.exit(2);
  }
  const token = text.split('\n')[0].trim();
  if (!token) {
    console.error(`--auth_token_file: ${file} has no token on its first line`);
    process.exit(2);
  }
  return token;
}

function parseArgs(argv) {
  const args = { server: '', port: 8080, host: '127.0.0.1', auth_token_file: '' };
  for (const arg of argv) {
    const m = /^--(server|port|host|auth_token_file)=(.*)$/.exec(arg);
    if (arg === '--help') { console.log(USAGE); process.exit(0); }
    if (!m) { console.error(`unknown argument ${arg}\n${USAGE}`); process.exit(2); }
    args[m[1]] = m[1] === 'port' ? Number(m[2]) : m[2];
  }
  if (!args.server || !Number.isInteger(args.port) || args.port < 0 || args.port > 65535) {
    console.error(USAGE);
    process.exit(2);
  }
  return args;
}

function main() {
  const args = parseArgs(process.argv.slice(2));
  const client = makeClient(args.server, readToken(args.auth_token_file));
  const server = http.createServer(makeHandler(client));
  const sockets = new WebSocketServer({ server, path: '/session' });
  sockets.on('connection', (socket) => new SessionBridge(client, socket));
  server.on('error', (err) => { console.error(`viewer: ${err.message}`); process.exit(1); });
  server.listen(args.port, args.host, () => {
    const { port } = server.address();
    const host = args.host.includes(':') ? `[${args.host}]` : args.host;
    console.log(`viewer on http://${host}:${port}/`);
  });
  const stop = () => { sockets.close(); server.close(); client.close(); process.exit(0); };
  process.on('SIGTERM', stop);
  process.on('SIGINT', stop);
}

main();
