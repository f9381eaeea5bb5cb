"""Independent NMEA 0183 reader for tests/gnss_logs.rs: PyPI pynmea2 reads each log given on the
command line and prints, as JSON, per file: the lines, the checksum-valid sentences by type, the
checksum failures (wrong or missing with check=True), the other parse failures, and the decoded
GGA positions and true headings (HDT, HDG + deviation + variation, THS) in order."""

import json
import re
import sys

import pynmea2


def read(path):
    data = open(path, "rb").read().decode("latin-1")
    out = {"lines": 0, "types": {}, "checksum_errors": 0, "other_errors": 0, "gga": [], "headings": []}
    for line in re.split(r"\r\n|\r|\n", data):
        if not line:
            continue
        out["lines"] += 1
        try:
            msg = pynmea2.parse(line, check=True)
        except pynmea2.ChecksumError:
            out["checksum_errors"] += 1
            continue
        except pynmea2.SentenceTypeError:
            # The checksum was right; pynmea2 has no class for the type (THS among them: its
            # fields, true heading and mode, are read here).
            m = pynmea2.NMEASentence.sentence_re.match(line)
            kind = m.group("sentence_type").rstrip(",").upper()[-3:]
            out["types"][kind] = out["types"].get(kind, 0) + 1
            fields = m.group("data").split(",")
            if kind == "THS" and len(fields) == 2 and fields[0] and fields[1] in ("A", "E", "M", "S"):
                out["headings"].append(float(fields[0]))
            continue
        except pynmea2.ParseError:
            out["other_errors"] += 1
            continue
        kind = msg.sentence_type
        out["types"][kind] = out["types"].get(kind, 0) + 1
        try:
            if kind == "GGA" and int(msg.gps_qual or 0) > 0 and msg.lat and msg.lon:
                out["gga"].append([msg.latitude, msg.longitude])
            elif kind == "HDT" and msg.heading is not None:
                out["headings"].append(float(msg.heading))
            elif kind == "HDG" and msg.heading is not None and msg.variation is not None:
                sign = {"E": 1.0, "W": -1.0}
                h = float(msg.heading) + sign[msg.var_dir] * float(msg.variation)
                if msg.deviation is not None:
                    h += sign[msg.dev_dir] * float(msg.deviation)
                out["headings"].append(h)
        except (ValueError, TypeError, KeyError):
            out["other_errors"] += 1
    return out


if __name__ == "__main__":
    print(json.dumps({p: read(p) for p in sys.argv[1:]}))
