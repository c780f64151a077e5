"""Reads the JSON objects of repeated `uavtrack plan --json` runs on stdin
and prints one Markdown row: the first run's counts, the median time_s."""
import json
import statistics
import sys

text = sys.stdin.read()
dec, i, runs = json.JSONDecoder(), 0, []
while i < len(text):
    if text[i].isspace():
        i += 1
        continue
    d, i = dec.raw_decode(text, i)
    runs.append(d)
d = runs[0]
t = statistics.median(r["time_s"] for r in runs) * 1e3
cells = [d["scenario"], d["horizon"], sys.argv[1], d["leaves_total"],
         d["nodes_expanded"], d["leaves"], f"{t:.3f}", f"{d['objective']:.4f}",
         d["status"]]
print("| " + " | ".join(str(c) for c in cells) + " |")
