#!/usr/bin/env python3
"""Scores a localisation run on vloc-sim's look-alike mall (--look-alike N).

Usage: look_alike_report.py QUERY_DIR POSES.txt DETAILS.jsonl [--json]
         [--max-wrong-confident N] [--min-recall R]

QUERY_DIR is the mall's query/ split (sensors/trajectories.txt is the ground
truth, query_details.txt names each query's store); POSES.txt is
vloc-localize's --out and DETAILS.jsonl its --jsonl. A query is a look-alike
query when its store is the look-alike chain's (the store name most queries
share: every other query faces a branch). An answer more than 5 m from the
true camera centre is a wrong place. Prints, for all queries and for the
look-alike ones: the count, the share within (0.25 m, 2 deg), the wrong-place
answers, those with confidence >= 0.5, and the queries not localised by
their reason (the jsonl's "refusal"). With --max-wrong-confident,
--min-recall and --min-ambiguous (refusals as "ambiguous place", at least) it
exits 1 when the run misses a bar.
"""
import argparse
import collections
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hard_frames_report import errors, kapture_rows  # noqa: E402  (the same readers)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("query")
    ap.add_argument("poses")
    ap.add_argument("details")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--max-wrong-confident", type=int)
    ap.add_argument("--min-recall", type=float)
    ap.add_argument("--min-ambiguous", type=int)
    a = ap.parse_args()
    s = os.path.join(a.query, "sensors")
    truth = {r[0]: [float(x) for x in r[2:9]]
             for r in kapture_rows(os.path.join(s, "trajectories.txt"))}
    name_of = {r[0]: r[2] for r in kapture_rows(os.path.join(s, "records_camera.txt"))}
    store_of = {r[1]: r[4] for r in kapture_rows(os.path.join(a.query, "query_details.txt"))}
    chain = collections.Counter(store_of.values()).most_common(1)[0][0]
    est = {}
    for line in open(a.poses):
        p = line.replace(",", " ").split()
        if len(p) == 8:
            est[p[0]] = [float(x) for x in p[1:]]
    confidence, refusal = {}, {}
    for line in open(a.details):
        j = json.loads(line)
        confidence[j["image"]] = j.get("confidence", 0.0)
        if j.get("refusal"):
            refusal[j["image"]] = j["refusal"]
    out = {}
    for label, keep in (("all", lambda n: True), ("look_alike", lambda n: store_of.get(n) == chain)):
        n = good = wrong = wrong_confident = 0
        refused = collections.Counter()
        for ts, gt in truth.items():
            name = name_of[ts]
            if not keep(name):
                continue
            n += 1
            if name in refusal:
                refused[refusal[name]] += 1
            if name not in est:
                continue
            dp, deg = errors(est[name], gt)
            good += dp <= 0.25 and deg <= 2.0
            if dp > 5.0:
                wrong += 1
                wrong_confident += confidence.get(name, 0.0) >= 0.5
        out[label] = {"queries": n, "within_0.25m_2deg": good / n if n else 0.0,
                      "wrong_place": wrong, "wrong_place_confident": wrong_confident,
                      "refused": dict(sorted(refused.items()))}
    out["chain"] = chain
    if a.json:
        print(json.dumps(out))
    else:
        print("look-alike chain: %s" % chain)
        for label in ("all", "look_alike"):
            o = out[label]
            print("%-10s %3d queries, %5.1f%% within (0.25 m, 2 deg), %d wrong places (> 5 m), "
                  "%d of them with confidence >= 0.5" % (label, o["queries"],
                                                        100 * o["within_0.25m_2deg"],
                                                        o["wrong_place"], o["wrong_place_confident"]))
            if o["refused"]:
                print("           not localised: %s" % ", ".join(
                    "%s %d" % kv for kv in o["refused"].items()))
    failed = False
    if a.max_wrong_confident is not None and out["all"]["wrong_place_confident"] > a.max_wrong_confident:
        print("FAIL: %d confident wrong-place answers (at most %d)" % (
            out["all"]["wrong_place_confident"], a.max_wrong_confident))
        failed = True
    if a.min_recall is not None and out["all"]["within_0.25m_2deg"] < a.min_recall:
        print("FAIL: %.3f within (0.25 m, 2 deg) (at least %.3f)" % (
            out["all"]["within_0.25m_2deg"], a.min_recall))
        failed = True
    ambiguous = out["all"]["refused"].get("ambiguous place", 0)
    if a.min_ambiguous is not None and ambiguous < a.min_ambiguous:
        print("FAIL: %d queries refused as an ambiguous place (at least %d)" % (
            ambiguous, a.min_ambiguous))
        failed = True
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
