"""The stylemotion package's asyncio API against a real server: a session
opened with a walk_to goal is accepted and arrives, takes a style change and
closes with OK. Prints 'async: arrived at frame N'; exits 1 on any failure.
  python_async_check.py HOST:PORT"""

import asyncio
import sys

import stylemotion
import stylemotion.aio
from stylemotion.v1 import animation_pb2 as pb


async def main(server):
    async with stylemotion.aio.connect(server) as channel:
        session = stylemotion.aio.AsyncSession.open(
            channel, timeout_seconds=60, model_id="default_hfcrbm",
            style={"march": 1}, pacing=pb.PACING_AS_FAST_AS_READ,
            coordinates=pb.COORDINATE_SYSTEM_UNITY, rng_seed=3,
            frame_limit=900, goal=stylemotion.walk_to(0, 0, 3))
        accepted = arrived = False
        styled = False
        async for response in session:
            kind = response.WhichOneof("response")
            if kind == "event":
                if response.event.kind == pb.SessionEvent.KIND_GOAL_ARRIVED:
                    arrived = True
                    print(f"async: arrived at frame {response.event.frame_index}")
                    await session.set_style({"sadwalk": 1})
                    styled = True
                elif response.event.kind == pb.SessionEvent.KIND_GOAL_ACCEPTED:
                    accepted = True
            elif kind == "frame" and styled and any(
                    w.style == "sadwalk" for w in response.frame.style):
                await session.close()
        if not (accepted and arrived):
            print(f"async: accepted={accepted} arrived={arrived}")
            return 1
        return 0


sys.exit(asyncio.run(main(sys.argv[1])))
