"""Independent CDR encoder for lander_msgs (rosbags parses msgs/*.msg) and the standard
messages the nodes publish (rosbags' own definitions, e.g. visualization_msgs/MarkerArray).

Reads JSON lines {"type": "lander_msgs/msg/LanderState", "value": {...}} on stdin (field names
as in the .msg files) and prints the little-endian CDR bytes (with the 4-byte encapsulation
header) as hex, one line each.
"""
import json
import pathlib
import sys

import numpy as np
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

MSGS = pathlib.Path(__file__).resolve().parents[2] / "msgs"

store = get_typestore(Stores.LATEST)
types = {}
for path in sorted((MSGS / "msg").glob("*.msg")):
    types.update(get_types_from_msg(path.read_text(), f"lander_msgs/msg/{path.stem}"))
for path in sorted((MSGS / "srv").glob("*.srv")):
    # A service file names messages of its own package unqualified.
    text = path.read_text().replace("LanderState ", "lander_msgs/msg/LanderState ")
    request, response = text.split("\n---\n")
    # rosbags keys every type as pkg/msg/Name: service parts too.
    types.update(get_types_from_msg(request, f"lander_msgs/msg/{path.stem}_Request"))
    types.update(get_types_from_msg(response, f"lander_msgs/msg/{path.stem}_Response"))
store.register(types)

NUMPY = {
    "float64": np.float64,
    "float32": np.float32,
    "bool": np.bool_,
    "uint8": np.uint8,
    "int32": np.int32,
    "uint32": np.uint32,
    "uint64": np.uint64,
}


def build(typename, value):
    cls = store.types[typename]
    fields = {}
    for name, (kind, detail) in store.fielddefs[typename][1]:
        v = value[name]
        if kind == 1:  # base type (string included)
            fields[name] = v
        elif kind == 2:  # nested message
            fields[name] = build(detail, v)
        else:  # array or sequence: of messages, or of a base type
            inner = detail[0]
            if inner[0] == 2:
                fields[name] = [build(inner[1], item) for item in v]
            else:
                fields[name] = np.array(v, dtype=NUMPY[inner[1][0]])
    return cls(**fields)


for line in sys.stdin:
    req = json.loads(line)
    typename = req["type"].replace("/srv/", "/msg/")
    msg = build(typename, req["value"])
    print(store.serialize_cdr(msg, typename).hex(), flush=True)
