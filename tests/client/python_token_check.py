"""The stylemotion package against a server with --auth_tokens_file: without a
token the call is UNAUTHENTICATED; with connect(token=...) a session streams.
Prints 'token: ...'; exits 1 on any failure.
  python_token_check.py HOST:PORT TOKEN"""

import sys

import grpc

import stylemotion
from stylemotion.v1 import animation_pb2 as pb
from stylemotion.v1 import animation_pb2_grpc as pb_grpc


def main(server, token):
    with stylemotion.connect(server) as channel:
        try:
            pb_grpc.AnimationServiceStub(channel).ListModels(
                pb.ListModelsRequest(), timeout=10)
            print("token: FAIL a call without a token was answered")
            return 1
        except grpc.RpcError as error:
            if error.code() != grpc.StatusCode.UNAUTHENTICATED:
                print(f"token: FAIL without a token: {error.code()}")
                return 1
    with stylemotion.connect(server, token=token) as channel:
        models = pb_grpc.AnimationServiceStub(channel).ListModels(
            pb.ListModelsRequest(), timeout=10)
        session = stylemotion.Session.open(
            channel, timeout_seconds=30, model_id="default_hfcrbm",
            style={"march": 1}, pacing=pb.PACING_AS_FAST_AS_READ,
            frame_limit=10, gibbs_iterations=10)
        frames = sum(1 for r in session if r.WhichOneof("response") == "frame")
    print(f"token: {len(models.models)} models, {frames} frames with the token")
    return 0 if frames == 10 else 1


sys.exit(main(sys.argv[1], sys.argv[2]))
