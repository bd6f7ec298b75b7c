// The page's end of one session: a WebSocket to the bridge (/session) that opens a
// gRPC Session with `open` and passes the server's messages to handlers by type
// (started, frame, event, error, ended). Re-opening is a new Session object.
export class Session {
  constructor(open, handlers) {
    const scheme = location.protocol === 'https:' ? 'wss' : 'ws';
    this.socket = new WebSocket(`${scheme}://${location.host}/session`);
    this.handlers = handlers;
    this.closed = false;
    this.socket.onopen = () => this.send({ type: 'open', ...open });
    this.socket.onmessage = (e) => this.dispatch(JSON.parse(e.data));
    this.socket.onclose = () => {
      if (!this.closed) this.dispatch({ type: 'error', message: 'the bridge closed the connection' });
    };
  }

  dispatch(msg) {
    const handler = this.handlers[msg.type];
    if (handler && !this.closed) handler(msg[msg.type] !== undefined ? msg[msg.type] : msg);
  }

  send(msg) {
    if (this.socket.readyState === WebSocket.OPEN) this.socket.send(JSON.stringify(msg));
  }

  close() {
    this.closed = true;
    this.socket.close();
  }
}
