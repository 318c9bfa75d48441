"""A client of the Foxglove WebSocket protocol (`foxglove.sdk.v1`) for the live view's tests:
it reads the server's advertisements, subscribes to channels by topic, and decodes messageData
frames (protobuf with the well-known foxglove schemas, or JSON)."""
import asyncio
import json
import struct

import websockets
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.Grid_pb2 import Grid
from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame

SUBPROTOCOL = "foxglove.sdk.v1"
DECODERS = {"foxglove.Grid": Grid, "foxglove.PosesInFrame": PosesInFrame,
            "foxglove.FrameTransforms": FrameTransforms}


class LiveClient:
    """One connection: `channels` by topic once advertised, `messages` by topic as they come."""

    def __init__(self, ws):
        self.ws = ws
        self.channels = {}
        self.messages = {}
        self.server_info = None
        self._subs = {}
        self._next_sub = 1

    @classmethod
    async def connect(cls, port, host="127.0.0.1", timeout=10.0):
        deadline = asyncio.get_running_loop().time() + timeout
        while True:
            try:
                ws = await websockets.connect(f"ws://{host}:{port}", subprotocols=[SUBPROTOCOL],
                                              max_size=None)
                return cls(ws)
            except OSError:
                if asyncio.get_running_loop().time() > deadline:
                    raise
                await asyncio.sleep(0.1)

    async def _handle(self, frame):
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg.get("op") == "serverInfo":
                self.server_info = msg
            elif msg.get("op") == "advertise":
                for ch in msg["channels"]:
                    self.channels[ch["topic"]] = ch
            elif msg.get("op") == "unadvertise":
                gone = set(msg["channelIds"])
                self.channels = {t: c for t, c in self.channels.items() if c["id"] not in gone}
            return
        if frame[0] != 0x01:  # messageData; time and others are not used here
            return
        sub_id, _stamp = struct.unpack_from("<IQ", frame, 1)
        topic = self._subs.get(sub_id)
        if topic is None:
            return
        ch = self.channels[topic]
        payload = bytes(frame[13:])
        if ch["encoding"] == "json":
            value = json.loads(payload)
        else:
            value = DECODERS[ch["schemaName"]]()
            value.ParseFromString(payload)
        self.messages.setdefault(topic, []).append(value)

    async def pump(self, seconds):
        """Reads frames for `seconds`."""
        end = asyncio.get_running_loop().time() + seconds
        while (left := end - asyncio.get_running_loop().time()) > 0:
            try:
                frame = await asyncio.wait_for(self.ws.recv(), left)
            except (asyncio.TimeoutError, websockets.ConnectionClosed):
                return
            await self._handle(frame)

    async def until(self, predicate, timeout=10.0):
        """Reads frames until `predicate(self)` holds; whether it did within `timeout`."""
        end = asyncio.get_running_loop().time() + timeout
        while not predicate(self):
            left = end - asyncio.get_running_loop().time()
            if left <= 0:
                return False
            try:
                frame = await asyncio.wait_for(self.ws.recv(), left)
            except (asyncio.TimeoutError, websockets.ConnectionClosed):
                return predicate(self)
            await self._handle(frame)
        return True

    async def subscribe(self, *topics):
        subs = []
        for t in topics:
            sid = self._next_sub
            self._next_sub += 1
            self._subs[sid] = t
            subs.append({"id": sid, "channelId": self.channels[t]["id"]})
        await self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    async def close(self):
        await self.ws.close()


def grid_cells(grid):
    """A foxglove.Grid of RGBA cells as (columns, rows, [(r, g, b, a), ...])."""
    cols = grid.column_count
    rows = len(grid.data) // grid.row_stride if grid.row_stride else 0
    cells = [tuple(grid.data[r * grid.row_stride + c * grid.cell_stride:][:4])
             for r in range(rows) for c in range(cols)]
    return cols, rows, cells


def painted(grid):
    """Cells of an RGBA grid that are not clear."""
    return sum(1 for cell in grid_cells(grid)[2] if cell[3] > 0)
