// One WebSocket = one gRPC Session on the StyleMotion server. The page's first
// message must be `open`; later ones become style/goal SessionRequests. The server's
// SessionStarted, frames and events go back as {type:'started'|'frame'|'event', ...},
// a gRPC error as {type:'error', message}, an OK end as {type:'ended'}. Closing the
// WebSocket cancels the call, which frees the session on the server at once.
'use strict';
const { parsePageMessage } = require('./requests');
const { describeError, grpcStatus } = require('./proto');

// Frames in flight to the page beyond which the bridge stops reading the gRPC stream
// (the server then holds generation back and says KIND_BACKPRESSURE).
const MAX_UNSENT = 64;

class SessionBridge {
  constructor(client, socket) {
    this.client = client;
    this.socket = socket;
    this.call = null;
    this.ended = false;
    this.unsent = 0;
    this.closed = false;
    socket.on('message', (data) => this.onPageMessage(data.toString()));
    socket.on('close', () => this.close());
    socket.on('error', () => this.close());
  }

  send(msg) {
    if (this.closed || this.socket.readyState !== this.socket.OPEN) return;
    this.unsent++;
    this.socket.send(JSON.stringify(msg), () => {
      this.unsent--;
      if (this.call && this.call.isPaused() && this.unsent < MAX_UNSENT / 2) this.call.resume();
    });
    if (this.call && this.unsent >= MAX_UNSENT) this.call.pause();
  }

  onPageMessage(text) {
    const parsed = parsePageMessage(text);
    if (parsed.error) return this.send({ type: 'error', message: parsed.error });
    if (parsed.type === 'open') return this.open(parsed.request);
    if (!this.call) return this.send({ type: 'error', message: `${parsed.type} before open` });
    if (this.ended) return this.send({ type: 'error', message: 'the session has ended' });
    this.call.write(parsed.request);
  }

  open(request) {
    if (this.call) return this.send({ type: 'error', message: 'this session is already open' });
    this.call = this.client.Session();
    this.call.on('data', (response) => this.onResponse(response));
    this.call.on('error', (error) => { this.ended = true; this.onError(error); });
    // grpc-js ends the stream after an error too; only an OK end is `ended`.
    this.call.on('end', () => { if (!this.ended) this.send({ type: 'ended' }); this.ended = true; });
    this.call.write(request);
  }

  onResponse(response) {
    const kind = response.response;  // the oneof: started, frame or event
    if (kind) this.send({ type: kind, [kind]: response[kind] });
  }

  onError(error) {
    if (error.code === grpcStatus.CANCELLED && this.closed) return;
    this.send({ type: 'error', message: describeError(error) });
  }

  close() {
    if (this.closed) return;
    this.closed = true;
    if (this.call) this.call.cancel();
  }
}

module.exports = { SessionBridge };
