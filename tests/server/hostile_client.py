#!/usr/bin/python3
"""Small attacking clients for the hostile-client test (loopback only, bounded
in count and time). Each speaks raw HTTP/2 (Debian's python3-h2), as an
attacker would, rather than through a gRPC library that would behave.

  hostile_client.py rapid_reset HOST:PORT SECONDS   HEADERS + RST_STREAM in
                                                    batches of 1,000
  hostile_client.py never_open HOST:PORT COUNT      Session streams that never
                                                    send a message
  hostile_client.py never_open HOST:PORT COUNT [HOLD] ... and keeps the
                                                    connection HOLD seconds
  hostile_client.py big_messages HOST:PORT COUNT MB [HOLD]  COUNT concurrent
                                                    messages of MB megabytes

Prints one line, 'ATTACK key=value ...', with what it did and how the server
answered (streams sent, GOAWAY received, bytes the server let it send)."""

import socket
import sys
import time

import h2.config
import h2.connection
import h2.events
import h2.exceptions
import h2.settings

SESSION = "/stylemotion.v1.AnimationService/Session"
MAX_STREAMS = 200_000  # the bound on any attack's stream count


def connect(target):
    host, port = target.rsplit(":", 1)
    if not host.startswith("127."):
        sys.exit(f"hostile_client: {target}: loopback only")
    sock = socket.create_connection((host, int(port)), timeout=10)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    conn = h2.connection.H2Connection(h2.config.H2Configuration(
        client_side=True, header_encoding="utf-8"))
    conn.initiate_connection()
    conn.update_settings({h2.settings.SettingCodes.INITIAL_WINDOW_SIZE:
                          1 << 30})
    conn.increment_flow_control_window(1 << 30)
    sock.sendall(conn.data_to_send())
    return sock, conn


def headers(target):
    return [(":method", "POST"), (":scheme", "http"), (":path", SESSION),
            (":authority", target), ("content-type", "application/grpc"),
            ("te", "trailers")]


class State:
    def __init__(self):
        self.goaway = None
        self.resets = 0
        self.closed = False


def pump(sock, conn, state, wait=0.0):
    """Reads what the server sent (without blocking longer than `wait`)."""
    sock.settimeout(wait if wait > 0 else 0.0001)
    try:
        while True:
            data = sock.recv(1 << 16)
            if not data:
                state.closed = True
                return
            try:
                events = conn.receive_data(data)
            except h2.exceptions.ProtocolError:
                state.closed = True
                return
            for event in events:
                if isinstance(event, h2.events.ConnectionTerminated):
                    state.goaway = event.error_code
                elif isinstance(event, h2.events.StreamReset):
                    state.resets += 1
            out = conn.data_to_send()
            if out:
                sock.sendall(out)
    except (BlockingIOError, socket.timeout):
        pass
    except (ConnectionResetError, BrokenPipeError):
        state.closed = True


def rapid_reset(target, seconds):
    sock, conn = connect(target)
    state = State()
    sent = 0
    end = time.monotonic() + seconds
    try:
        while (time.monotonic() < end and sent < MAX_STREAMS
               and state.goaway is None and not state.closed):
            for _ in range(1000):
                stream = conn.get_next_available_stream_id()
                conn.send_headers(stream, headers(target))
                conn.reset_stream(stream)
                sent += 1
            sock.sendall(conn.data_to_send())
            pump(sock, conn, state)
    except (ConnectionResetError, BrokenPipeError, h2.exceptions.ProtocolError):
        state.closed = True
    pump(sock, conn, state, wait=0.5)
    print(f"ATTACK rapid_reset streams={sent} goaway={state.goaway} "
          f"closed={state.closed}")


def never_open(target, count):
    sock, conn = connect(target)
    state = State()
    sent = 0
    try:
        while sent < min(count, MAX_STREAMS) and not state.closed:
            if state.goaway is not None:
                break
            stream = conn.get_next_available_stream_id()
            conn.send_headers(stream, headers(target))
            sent += 1
            if sent % 100 == 0:
                sock.sendall(conn.data_to_send())
                pump(sock, conn, state)
        sock.sendall(conn.data_to_send())
    except (ConnectionResetError, BrokenPipeError, h2.exceptions.ProtocolError,
            h2.exceptions.TooManyStreamsError):
        pass
    pump(sock, conn, state, wait=1.0)
    print(f"ATTACK never_open streams={sent} refused={state.resets} "
          f"goaway={state.goaway} closed={state.closed}")
    return sock  # the caller keeps the connection open


def big_messages(target, count, megabytes):
    sock, conn = connect(target)
    state = State()
    size = megabytes << 20
    prefix = b"\x00" + size.to_bytes(4, "big")
    chunk = b"\x0a" * (1 << 16)  # not a valid message: it need not be
    streams = []
    for _ in range(count):
        stream = conn.get_next_available_stream_id()
        conn.send_headers(stream, headers(target))
        conn.send_data(stream, prefix)
        streams.append([stream, 0])
    sock.sendall(conn.data_to_send())
    end = time.monotonic() + 30
    accepted = 0
    stalled = False
    while time.monotonic() < end and not state.closed:
        progressed = False
        for entry in streams:
            stream, done = entry
            if done >= size:
                continue
            try:
                window = min(conn.local_flow_control_window(stream),
                             conn.max_outbound_frame_size, size - done)
            except (h2.exceptions.StreamClosedError, KeyError):
                entry[1] = size
                continue
            if window <= 0:
                continue
            try:
                conn.send_data(stream, chunk[:window] if window <= len(chunk)
                               else chunk)
            except (h2.exceptions.StreamClosedError,
                    h2.exceptions.ProtocolError):
                entry[1] = size
                continue
            sent = min(window, len(chunk))
            entry[1] += sent
            accepted += sent
            progressed = True
        try:
            sock.settimeout(2)
            sock.sendall(conn.data_to_send())
        except (ConnectionResetError, BrokenPipeError):
            state.closed = True
        except socket.timeout:
            stalled = True  # the server stopped reading: its quota holds
            break
        pump(sock, conn, state, wait=0.0 if progressed else 0.05)
        if all(done >= size for _, done in streams):
            break
    print(f"ATTACK big_messages streams={count} megabytes={megabytes} "
          f"sent_mb={accepted / (1 << 20):.1f} stalled={stalled} "
          f"resets={state.resets} goaway={state.goaway} "
          f"closed={state.closed}")
    return sock


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    kind, target = argv[1], argv[2]
    if kind == "rapid_reset":
        rapid_reset(target, float(argv[3]))
    elif kind == "never_open":
        sock = never_open(target, int(argv[3]))
        hold = float(argv[4]) if len(argv) > 4 else 0
        time.sleep(hold)
        sock.close()
    elif kind == "big_messages":
        sock = big_messages(target, int(argv[3]), int(argv[4]))
        time.sleep(float(argv[5]) if len(argv) > 5 else 0)
        sock.close()
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv)
