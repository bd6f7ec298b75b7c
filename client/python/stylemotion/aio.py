"""The Session stream for asyncio (grpc.aio): the same calls, awaited.

    async with stylemotion.aio.connect("127.0.0.1:50051") as channel:
        session = stylemotion.aio.AsyncSession.open(channel, model_id=...,
                                                    style={"march": 1})
        async for response in session:
            ...
            await session.set_goal(stylemotion.walk_to(0, 0, 4))
"""

import grpc

from stylemotion.session import (add_character_request, control_request,
                                 goal_request, open_request,
                                 remove_character_request, style_request)
from stylemotion.v1 import animation_pb2 as pb
from stylemotion.v1 import animation_pb2_grpc as pb_grpc


def connect(server, credentials=None, options=None):
    """An asyncio channel: plaintext, or TLS with grpc credentials."""
    if credentials is None:
        return grpc.aio.insecure_channel(server, options=options)
    return grpc.aio.secure_channel(server, credentials, options=options)


class AsyncSession:
    """One Session stream. `async for` it for SessionResponse messages; it
    raises grpc.aio.AioRpcError when the call fails."""

    def __init__(self, stub, request, timeout_seconds=None):
        self._call = stub.Session(timeout=timeout_seconds)
        self._open = pb.SessionRequest(open=request)
        self._opened = False
        self._closed = False

    @classmethod
    def open(cls, channel, timeout_seconds=None, **open_fields):
        stub = pb_grpc.AnimationServiceStub(channel)
        return cls(stub, open_request(**open_fields), timeout_seconds)

    async def _send(self, request):
        if self._closed:
            return
        if not self._opened:
            self._opened = True
            await self._call.write(self._open)
        await self._call.write(request)

    async def set_style(self, weights, transition_seconds=0.0, at_frame=0,
                        character_id=""):
        await self._send(style_request(weights, transition_seconds, at_frame,
                                       character_id))

    async def set_goal(self, goal, at_frame=0, character_id=""):
        await self._send(goal_request(goal, at_frame, character_id))

    async def add_character(self, character_id, **open_fields):
        await self._send(add_character_request(character_id, **open_fields))

    async def remove_character(self, character_id):
        await self._send(remove_character_request(character_id))

    async def close(self):
        await self._send(control_request(pb.Control.ACTION_CLOSE))
        self._closed = True
        await self._call.done_writing()

    def cancel(self):
        self._call.cancel()

    def __aiter__(self):
        return self._responses()

    async def _responses(self):
        if not self._opened:
            self._opened = True
            await self._call.write(self._open)
        while True:
            response = await self._call.read()
            if response is grpc.aio.EOF:
                return
            yield response
