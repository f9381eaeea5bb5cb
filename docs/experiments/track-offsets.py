"""How far tracked obstacles near the boat are off, seen from the boat's own pose.

The helm steers by (track - pose). Both carry the GPS's error: a track the error at the scans
that placed it, the pose the error now. This measures what the helm sees wrong: for every
obstacle track within 7 m of the boat in `tracking/obstacles`, the polygon's centroid less the
true object's position, less the pose's error at that time (the pose rebuilt from `nav/fix` as
`robotx_nav::FixSmoother` makes it, with time constant TAU), and prints p50/p90/p99/max.

    robotx sim --random-course 130 --seed 130 --mission F.toml --record r.mcap \
        --record-topic sim/truth_nav --record-topic nav/fix --record-topic sim/objects \
        --record-topic tracking/obstacles
    python docs/experiments/track-offsets.py r.mcap 20

(F.toml: `order = ["navigation", "obstacles"]`.) Needs PyPI `mcap`. The origin is the random
courses' (crates/sim/src/course/random.rs); pass `--origin LAT LON` for another course.
"""
import argparse, bisect, json, math
from mcap.reader import make_reader

ap = argparse.ArgumentParser()
ap.add_argument("mcap"); ap.add_argument("tau", type=float)
ap.add_argument("--origin", nargs=2, type=float, default=[-33.724223, 150.679736])
ap.add_argument("--within", type=float, default=7.0)
a = ap.parse_args()

A, E2 = 6378137.0, 6.69437999014e-3  # WGS84, as crates/msgs/src/geo.rs
lat0, lon0 = a.origin
s = math.sin(math.radians(lat0)); w = 1 - E2 * s * s
M, N = A * (1 - E2) / (w * math.sqrt(w)), A / math.sqrt(w)

truth, fixes, tracks, objects = [], [], [], None
with open(a.mcap, "rb") as fh:
    for _, ch, m in make_reader(fh).iter_messages(
            topics=["sim/truth_nav", "nav/fix", "tracking/obstacles", "sim/objects"]):
        d = json.loads(m.data)
        if ch.topic == "sim/truth_nav":
            truth.append((d["stamp"] / 1e9, d["pose"]["x"], d["pose"]["y"]))
        elif ch.topic == "sim/objects":
            if objects is None:
                objects = [(o["position"]["x"], o["position"]["y"]) for o in d["objects"] if o["kind"] != "dock"]
        elif ch.topic == "nav/fix":
            q = d["robotx"]
            e = math.radians(q["lon_deg"] - lon0) * N * math.cos(math.radians(lat0))
            n = math.radians(q["lat_deg"] - lat0) * M
            fixes.append((q["stamp"] / 1e9, e, n, q["sog_mps"], q["cog_rad"]))
        else:
            tracks.append((d["robotx"]["stamp"] / 1e9, d["robotx"]["obstacles"]))

pose, state = [], None  # FixSmoother: predict on the fix's velocity, then alpha to the fix
for t, e, n, sog, cog in fixes:
    if state is None:
        state = (t, e, n)
    else:
        dt = t - state[0]
        px, py = state[1] + sog * math.cos(cog) * dt, state[2] + sog * math.sin(cog) * dt
        k = 1 - math.exp(-dt / a.tau)
        state = (t, px + k * (e - px), py + k * (n - py))
    pose.append(state)

times = {id(truth): [r[0] for r in truth], id(pose): [r[0] for r in pose]}

def at(rows, t):
    i = bisect.bisect_right(times[id(rows)], t) - 1
    return rows[max(0, min(i, len(rows) - 1))]

offs = []
for t, obs in tracks:
    b, p = at(truth, t), at(pose, t)
    ex, ey = p[1] - b[1], p[2] - b[2]
    for ob in obs:
        poly = ob["polygon"]
        cx = sum(q["x"] for q in poly) / len(poly); cy = sum(q["y"] for q in poly) / len(poly)
        if math.hypot(cx - b[1], cy - b[2]) > a.within:
            continue
        ox, oy = min(objects, key=lambda o: math.hypot(o[0] - cx, o[1] - cy))
        if math.hypot(ox - cx, oy - cy) > 2.5:
            continue  # not this object's track
        offs.append(math.hypot(cx - ox - ex, cy - oy - ey))
offs.sort()
if not offs:
    raise SystemExit("no track came within range")
q = lambda f: offs[min(len(offs) - 1, int(f * len(offs)))]
print(f"{len(offs)} track sightings within {a.within} m: off from the boat's view by "
      f"p50 {q(0.5):.2f} m, p90 {q(0.9):.2f}, p99 {q(0.99):.2f}, max {offs[-1]:.2f}")
