"""Reads a lander bag with PyPI's rosbags, an independent rosbag2/MCAP reader: the message
types come from the bag's own ros2msg schemas. Prints each message as one JSON line
(fields by name, keys sorted), then a RESULT line with the bag's metadata."""
import json
import math
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

from util import report


def plain(value):
    """A decoded message as JSON values; constants (upper-case names) left out."""
    if hasattr(value, "__dataclass_fields__"):
        return {
            name: plain(getattr(value, name))
            for name in value.__dataclass_fields__
            if not name.isupper() and not name.startswith("__")
        }
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, list):
        return [plain(v) for v in value]
    if isinstance(value, (np.floating, float)):
        # JSON has no NaN: null, as serde_json writes it.
        return None if math.isnan(value) else float(value)
    if isinstance(value, (np.integer, int)) and not isinstance(value, bool):
        return int(value)
    return value


store = get_typestore(Stores.LATEST)
with Reader(Path(sys.argv[1])) as reader:
    types = {}
    for connection in reader.connections:
        types.update(get_types_from_msg(connection.msgdef.data, connection.msgtype))
    store.register(types)
    for connection, _, raw in reader.messages():
        message = store.deserialize_cdr(raw, connection.msgtype)
        line = {"topic": connection.topic, "type": connection.msgtype, "msg": plain(message)}
        print(json.dumps(line, sort_keys=True))
    report(
        {
            "message_count": reader.message_count,
            "topics": {c.topic: [c.msgtype, c.msgcount] for c in reader.connections},
        }
    )
