#!/usr/bin/env python3
"""An agent-architecture client of StyleMotion, in Python with Debian's grpcio.

An agent opens one session and changes the walk's style whenever its emotional
state changes; the motion follows smoothly, without a new session. This file
is both a small library (StyleMotionSession) and a runnable example:

  protoc -I proto --python_out=out/py --grpc_python_out=out/py \
    --plugin=protoc-gen-grpc_python=/usr/bin/grpc_python_plugin \
    proto/stylemotion/v1/animation.proto
  PYTHONPATH=out/py /usr/bin/python3 client/python/stylemotion_agent.py \
    --server=127.0.0.1:50051 --mood 0:normalwalk=1 \
    --mood 4:sadwalk=0.6,normalwalk=0.4 --mood 8:march=1 --seconds=12

Each --mood is SECONDS:STYLE=WEIGHT,...: the agent's state from that time on
(of the stream's clock, frame time). The agent knows its plan --lead seconds
ahead (as an agent knows when its next line of speech starts) and sends each
change that early, timed to its frame (StyleUpdate.at_frame). It lands exactly
on that frame as long as the server has not generated the frame yet when the
update arrives: in real time the server runs only its lookahead (3 frames by
default) ahead of the reader, so a lead of a second is plenty; as fast as read
(--fast) it may be much further ahead, and the agent says when an update landed
late. It prints one line a second (weights in effect, root position) and the
frame on which each mood first showed, and exits 0 only when every mood's
weights reached the frames, 1 when they did not, 2 on a usage error and 3 on a
gRPC error.
"""

import argparse
import math
import os
import queue
import stat
import sys
import threading

import grpc
from stylemotion.v1 import animation_pb2 as pb
from stylemotion.v1 import animation_pb2_grpc as pb_grpc

MAX_PEM_BYTES = 1 << 20  # a certificate or key file; as the C++ tools


class StyleMotionSession:
    """One Session stream: requests go in through a queue, responses come out.

    gRPC Python takes a bidi stream's requests from an iterator, which it reads
    on its own thread; the queue lets the caller send updates while it reads
    frames.
    """

    _HALF_CLOSE = object()

    def __init__(self, stub, open_request, timeout_seconds=None):
        self._requests = queue.Queue()
        self._requests.put(pb.SessionRequest(open=open_request))
        self._responses = stub.Session(self._request_iterator(),
                                       timeout=timeout_seconds)
        self._lock = threading.Lock()
        self._closed = False

    def _request_iterator(self):
        while True:
            request = self._requests.get()
            if request is self._HALF_CLOSE:
                return
            yield request

    def set_style(self, weights, transition_seconds=0.0, at_frame=0):
        """New style weights ({style: weight}), ramped over transition_seconds.
        They apply from the next frame generated, or, with at_frame > 0, from
        exactly that frame (the update waits in the session until then)."""
        update = pb.StyleUpdate(transition_seconds=transition_seconds,
                                at_frame=at_frame)
        for style, weight in weights.items():
            update.style.add(style=style, weight=weight)
        self._send(pb.SessionRequest(style=update))

    def close(self):
        """Asks the server to end the session with OK after the queued frames."""
        self._send(pb.SessionRequest(
            control=pb.Control(action=pb.Control.ACTION_CLOSE)))
        with self._lock:
            self._closed = True
            self._requests.put(self._HALF_CLOSE)

    def cancel(self):
        self._responses.cancel()

    def _send(self, request):
        with self._lock:
            if not self._closed:
                self._requests.put(request)

    def __iter__(self):
        """SessionResponse messages: `started`, then frames and events."""
        return iter(self._responses)


def parse_weights(text):
    weights = {}
    for item in text.split(","):
        style, sep, weight = item.partition("=")
        if not sep or not style:
            raise ValueError(f"'{item}' is not STYLE=WEIGHT")
        weights[style.strip()] = float(weight)
    return weights


def parse_mood(text):
    """'4:sadwalk=0.6,normalwalk=0.4' -> (4.0, {'sadwalk': 0.6, ...})."""
    seconds, sep, weights = text.partition(":")
    if not sep:
        raise ValueError(f"'{text}' is not SECONDS:STYLE=WEIGHT,...")
    return float(seconds), parse_weights(weights)


def normalised(weights):
    total = sum(weights.values())
    return {s: w / total for s, w in weights.items() if w > 0}


def weights_match(frame, weights, tolerance=1e-3):
    """Whether the frame's weights in effect are `weights` (normalised)."""
    in_effect = {w.style: w.weight for w in frame.style}
    wanted = normalised(weights)
    return (set(in_effect) == set(wanted) and
            all(abs(in_effect[s] - wanted[s]) <= tolerance for s in wanted))


def read_pem(path, flag, marker, kind):
    """A small PEM file's bytes, or ValueError naming the flag (exit 2)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as error:
        raise ValueError(f"{flag}: cannot open {path}: {error.strerror}") from error
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise ValueError(f"{flag}: {path} is not a regular file")
        data = f.read(MAX_PEM_BYTES + 1)
    if len(data) > MAX_PEM_BYTES:
        raise ValueError(f"{flag}: {path} is larger than {MAX_PEM_BYTES} bytes")
    if marker.encode() not in data:
        raise ValueError(f"{flag}: {path} holds no PEM {kind}")
    if (b"-----BEGIN ENCRYPTED PRIVATE KEY-----" in data or
            b"Proc-Type: 4,ENCRYPTED" in data):
        raise ValueError(f"{flag}: {path} is encrypted; give it unencrypted")
    return data


def make_channel(args):
    """Plaintext, or TLS when a --tls* flag is given (mutual with a cert)."""
    if not (args.tls or args.tls_ca_file or args.tls_cert_file or
            args.tls_key_file or args.tls_server_name):
        return grpc.insecure_channel(args.server)
    if bool(args.tls_cert_file) != bool(args.tls_key_file):
        raise ValueError("--tls_cert_file and --tls_key_file go together")
    certificate = "-----BEGIN CERTIFICATE-----"
    credentials = grpc.ssl_channel_credentials(
        root_certificates=(read_pem(args.tls_ca_file, "--tls_ca_file", certificate,
                                    "CA certificate") if args.tls_ca_file else None),
        private_key=(read_pem(args.tls_key_file, "--tls_key_file", "PRIVATE KEY-----",
                              "private key") if args.tls_key_file else None),
        certificate_chain=(read_pem(args.tls_cert_file, "--tls_cert_file", certificate,
                                    "certificate") if args.tls_cert_file else None))
    options = []
    if args.tls_server_name:
        options.append(("grpc.ssl_target_name_override", args.tls_server_name))
    return grpc.secure_channel(args.server, credentials, options=options)


def run(args):
    moods = sorted((parse_mood(m) for m in args.mood), key=lambda m: m[0])
    if not moods or moods[0][0] != 0:
        raise ValueError("the first --mood must start at 0")
    if not args.lead > 0:
        raise ValueError(f"--lead must be > 0 (got {args.lead:g})")
    channel = make_channel(args)
    stub = pb_grpc.AnimationServiceStub(channel)
    open_request = pb.OpenSession(
        model_id=args.model,
        mode=pb.INTERPOLATION_MODE_MULTI_PATH,
        pacing=(pb.PACING_AS_FAST_AS_READ if args.fast else pb.PACING_REAL_TIME),
        coordinates=pb.COORDINATE_SYSTEM_UNITY,
        rng_seed=pb.RandomSeed(value=args.seed))
    for style, weight in moods[0][1].items():
        open_request.style.add(style=style, weight=weight)
    session = StyleMotionSession(stub, open_request,
                                 timeout_seconds=args.seconds + 30)

    next_mood = 1
    reached = [False] * len(moods)
    first_shown = [None] * len(moods)  # frame index where each mood first showed
    requested = []  # at_frame of each timed update sent and not yet acknowledged
    fps = None
    frames = 0
    try:
        for response in session:
            kind = response.WhichOneof("response")
            if kind == "started":
                fps = response.started.fps
                print(f"started session {response.started.session_id} on "
                      f"{response.started.model_id} at {fps:g} fps, "
                      f"{len(response.started.skeleton.joints)} joints")
                continue
            if kind == "event":
                if response.event.kind == pb.SessionEvent.KIND_STYLE_UPDATED:
                    applied = response.event.frame_index
                    print(f"  style update accepted, from frame {applied}")
                    wanted = requested.pop(0) if requested else applied
                    if applied != wanted:
                        print(f"  (late: frame {wanted} was already generated; "
                              f"a longer --lead would have caught it)")
                continue
            frame = response.frame
            frames += 1
            # The mood in force at this frame's time, and whether it shows.
            current = max(i for i, (t, _) in enumerate(moods)
                          if t <= frame.time_seconds)
            if weights_match(frame, moods[current][1]):
                reached[current] = True
            # Where each mood first showed, early or late, whatever is due.
            for i, (_, weights) in enumerate(moods):
                if first_shown[i] is None and weights_match(frame, weights):
                    first_shown[i] = frame.index
            if frame.index % round(fps) == 0:
                weights = ", ".join(f"{w.style}={w.weight:.2f}"
                                    for w in frame.style)
                p = frame.root_position
                print(f"t={frame.time_seconds:5.2f}s  {weights:<40} "
                      f"root=({p.x:+.2f}, {p.y:+.2f}, {p.z:+.2f})")
            # The agent's next change is within its lead: send it now, timed
            # to the first frame at or after its time.
            while (next_mood < len(moods) and
                   frame.time_seconds + args.lead >= moods[next_mood][0]):
                at_seconds, weights = moods[next_mood]
                at_frame = max(1, math.ceil(at_seconds * fps - 1e-6))
                print(f"  mood -> {weights} at {at_seconds:g} s, frame "
                      f"{at_frame} (ramp {args.transition:g} s)")
                requested.append(at_frame)
                session.set_style(weights, args.transition, at_frame)
                next_mood += 1
            if frame.time_seconds + 1 / fps >= args.seconds:
                session.close()
                break
        # Read on to the end of the call, so that its status is known.
        for _ in session:
            pass
    except grpc.RpcError as error:
        print(f"stylemotion: {error.code().name}: {error.details()}",
              file=sys.stderr)
        return 3
    finally:
        channel.close()
    for (at_seconds, weights), shown in zip(moods, first_shown):
        where = "never" if shown is None else f"first in frame {shown}"
        print(f"mood at {at_seconds:g} s {weights}: {where}")
    print(f"{frames} frames; moods reached: "
          f"{sum(reached)} of {len(moods)}")
    return 0 if all(reached) else 1


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="An agent that walks in the style of its mood.")
    parser.add_argument("--server", default="127.0.0.1:50051")
    parser.add_argument("--model", default="default_hfcrbm")
    parser.add_argument("--mood", action="append", required=True,
                        help="SECONDS:STYLE=WEIGHT,... (repeat; first at 0)")
    parser.add_argument("--seconds", type=float, default=12.0,
                        help="how long to walk (stream time)")
    parser.add_argument("--transition", type=float, default=1.0,
                        help="seconds over which a new mood ramps in")
    parser.add_argument("--lead", type=float, default=1.0,
                        help="seconds ahead that the agent sends a change")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--fast", action="store_true",
                        help="as fast as read instead of real time")
    parser.add_argument("--tls", action="store_true",
                        help="connect with TLS, trusting the system's CA roots")
    parser.add_argument("--tls_ca_file", default="",
                        help="PEM CA certificates to check the server against")
    parser.add_argument("--tls_cert_file", default="",
                        help="PEM client certificate (mutual TLS)")
    parser.add_argument("--tls_key_file", default="",
                        help="PEM private key of --tls_cert_file")
    parser.add_argument("--tls_server_name", default="",
                        help="the name the server's certificate must carry, "
                             "when it is not the host in --server")
    args = parser.parse_args(argv)
    try:
        return run(args)
    except ValueError as error:
        print(f"stylemotion_agent: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
