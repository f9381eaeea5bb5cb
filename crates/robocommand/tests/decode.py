"""The independent decoder: protoc's Python output and PyPI protobuf read what the Rust side
wrote, and write what it must read. Usage:
  decode.py GENDIR decode TYPE FILE   -> prints every field of FILE as a TYPE, as JSON
  decode.py GENDIR encode-course FILE -> writes an RxCourse built here
"""
import json
import sys

sys.path.insert(0, sys.argv[1])
import google.protobuf  # noqa: E402
import robocommand_pb2 as pb  # noqa: E402
from google.protobuf.descriptor import FieldDescriptor  # noqa: E402


def walk(m):
    """Every field, unset singular messages as None, enums as ints, 64-bit ints as ints."""
    out = {}
    for f in m.DESCRIPTOR.fields:
        v = getattr(m, f.name)
        if f.label == FieldDescriptor.LABEL_REPEATED:
            out[f.name] = [walk(x) if f.type == FieldDescriptor.TYPE_MESSAGE else x for x in v]
        elif f.type == FieldDescriptor.TYPE_MESSAGE:
            out[f.name] = walk(v) if m.HasField(f.name) else None
        else:
            out[f.name] = v
    for o in m.DESCRIPTOR.oneofs:
        out["oneof " + o.name] = m.WhichOneof(o.name)
    return out


mode = sys.argv[2]
if mode == "decode":
    cls = getattr(pb, sys.argv[3])
    m = cls()
    with open(sys.argv[4], "rb") as f:
        m.ParseFromString(f.read())
    print(json.dumps({"protobuf": google.protobuf.__version__, "message": walk(m)}))
elif mode == "encode-course":
    c = pb.RxCourse(course_id="python-course", pinger_frequency_hz=25000.5, run_time_s=1200.0)
    for lat, lng in [(-33.7240, 150.6790), (-33.7240, 150.6810), (-33.7225, 150.6810), (-33.7240, 150.6790)]:
        c.boundary.add(latitude=lat, longitude=lng)
    c.sent_at.seconds = 1700000000
    c.sent_at.nanos = 250
    t = c.tasks.add(task=pb.TASK_DOCKING, time_limit_s=300.0)
    t.area.corners.add(latitude=-33.7235, longitude=150.6795)
    t.area.corners.add(latitude=-33.7235, longitude=150.6800)
    t.area.corners.add(latitude=-33.7232, longitude=150.6800)
    c.gate_left = pb.COLOUR_GREEN
    c.gate_right = pb.COLOUR_RED
    c.dock_symbol = pb.SHAPE_CROSS
    c.dock_dwell_s = 4.0
    c.entry_colour = pb.COLOUR_WHITE
    c.exit_colour = pb.COLOUR_BLACK
    c.origin.latitude = -33.7240
    c.origin.longitude = 150.6790
    c.origin.altitude_m = 2.0
    with open(sys.argv[3], "wb") as f:
        f.write(c.SerializeToString())
else:
    sys.exit("unknown mode " + mode)
