"""A peer for tests/ros2_wire.rs: rosbags (PyPI), a ROS 2 serializer that
is not armctl's, on the same messages.

stdin: one JSON request a line; stdout: one line each.
  {"hash": TYPE}                 -> the type's RIHS01 hash (rosbags' own)
  {"encode": TYPE, "msg": {...}} -> the CDR payload, hex
  {"decode": TYPE, "hex": "..."} -> the message, JSON (or "error: ...")
"""

import json
import sys

from rosbags.typesys import Stores, get_typestore

STORE = get_typestore(Stores.ROS2_JAZZY)


def build(typename, value):
    """A rosbags message of `typename` from plain JSON values."""
    cls = STORE.types[typename]
    fields = {}
    for name, desc in STORE.fielddefs[typename][1]:
        v = value[name]
        kind = desc[0]
        if kind == 2:  # a nested message
            fields[name] = build(desc[1], v)
        elif kind == 4 and desc[1][0][0] == 1 and desc[1][0][1][0] == "float64":
            import numpy

            fields[name] = numpy.array(v, dtype=numpy.float64)
        else:
            fields[name] = v
    return cls(**fields)


def plain(msg):
    """JSON values from a rosbags message."""
    if hasattr(msg, "__dataclass_fields__"):
        return {k: plain(getattr(msg, k)) for k in msg.__dataclass_fields__ if k != "__msgtype__"}
    if hasattr(msg, "tolist"):
        return msg.tolist()
    if isinstance(msg, list):
        return [plain(x) for x in msg]
    return msg


for line in sys.stdin:
    req = json.loads(line)
    try:
        if "hash" in req:
            out = STORE.hash_rihs01(req["hash"])
        elif "encode" in req:
            out = bytes(STORE.serialize_cdr(build(req["encode"], req["msg"]), req["encode"])).hex()
        else:
            out = json.dumps(plain(STORE.deserialize_cdr(bytes.fromhex(req["hex"]), req["decode"])))
    except Exception as e:  # reported to the test, which decides
        out = f"error: {type(e).__name__}: {e}"
    print(out, flush=True)
