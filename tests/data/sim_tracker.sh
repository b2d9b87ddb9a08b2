#!/usr/bin/env bash
# The tracker on a generated 30 fps sequence (issue 11, section 4), end to end
# through the tools: vloc-sim writes a mall and a phone walk with one kidnap,
# dark and blurred frames; vloc-map builds the map; vloc-localize runs the
# frames one by one (before) and through the tracker (after, with and without
# the app's odometry); vloc-eval --sequence scores them against the ground
# truth. Checked, for both tracker runs:
#   - at least 97% of all frames within (0.25 m, 2 deg) (a 150-frame run
#     loses the kidnap frame by design; the 300-frame runs of the README meet 99%);
#   - no frame reported as tracking more than 0.5 m off;
#   - the kidnap recovered within 3 frames;
#   - jitter p99 at most half of the frame-by-frame localiser's;
#   - at least 90% of frames tracked on the prior path (no global retrieval).
# Times are printed, never asserted. Usage: sim_tracker.sh BIN_DIR WORK_DIR
set -euo pipefail
bin=$1 work=$2
rm -rf "$work"
mkdir -p "$work"
"$bin/vloc-sim" --out "$work/mall" --seed 11 --mapping-images 120 --queries 2 --no-depth --quiet \
  --threads 2 --sequence-frames 150 --sequence-size 960x540 > "$work/sim.txt"
grep '^  sequence' "$work/sim.txt"
"$bin/vloc-map" build --kapture "$work/mall/mapping" --out "$work/mall.vloc" --gravity 0,1,0 \
  --quiet --threads 2
seq="$work/mall/query_seq"
"$bin/vloc-localize" --map "$work/mall.vloc" --kapture "$seq" --out "$work/fbf.txt" \
  --jsonl "$work/fbf.jsonl" --quiet
"$bin/vloc-localize" --map "$work/mall.vloc" --kapture "$seq" --sequence --out "$work/trk.txt" \
  --jsonl "$work/trk.jsonl"
"$bin/vloc-localize" --map "$work/mall.vloc" --kapture "$seq" --sequence \
  --odometry "$seq/sensors/odometry.txt" --out "$work/odo.txt" --jsonl "$work/odo.jsonl"
for run in fbf trk odo; do
  "$bin/vloc-eval" --sequence --gt "$seq" --est "$work/$run.txt" --jsonl "$work/$run.jsonl" \
    --json > "$work/$run.json"
done
python3 - "$work" <<'PY'
import json, sys
work = sys.argv[1]
rep = {r: json.load(open(f"{work}/{r}.json"))["sequence"] for r in ("fbf", "trk", "odo")}
fbf_p99 = rep["fbf"]["jitter_mm"]["p99"]
failures = []
for run in ("trk", "odo"):
    s = rep[run]
    within = s["within"]["0.25m,2deg"]
    tracking = s["states"].get("tracking", {})
    kidnaps = s["kidnaps"]
    prior = s["time_ms"]["by_path"].get("prior", {}).get("frames", 0)
    p99 = s["jitter_mm"]["p99"]
    t_track = s["time_ms"]["by_state"].get("tracking", {}).get("median")
    print(f"{run}: within (0.25 m, 2 deg) {within:.3f}, tracking frames {tracking.get('frames', 0)} "
          f"(worst {tracking.get('worst_m')} m, {tracking.get('over_0.5m')} over 0.5 m), "
          f"recovery {[k['recovery_frames'] for k in kidnaps]}, jitter p99 {p99} mm against "
          f"frame by frame {fbf_p99} mm, {prior} of {s['frames']} frames on the prior path, "
          f"tracked frame median {t_track} ms")
    if within < 0.97: failures.append(f"{run}: only {within:.3f} of frames within (0.25 m, 2 deg)")
    if tracking.get("over_0.5m", 0) != 0: failures.append(f"{run}: a tracking frame over 0.5 m off")
    if len(kidnaps) != 1: failures.append(f"{run}: {len(kidnaps)} kidnaps found, expected 1")
    for k in kidnaps:
        if k["recovery_frames"] is None or k["recovery_frames"] > 3:
            failures.append(f"{run}: kidnap recovered after {k['recovery_frames']} frames")
    if not p99 <= 0.5 * fbf_p99: failures.append(f"{run}: jitter p99 {p99} > half of {fbf_p99}")
    if prior < 0.9 * s["frames"]: failures.append(f"{run}: only {prior} frames on the prior path")
fbf_t = rep["fbf"]["time_ms"]["by_state"]["localised"]["median"]
print(f"frame by frame: within {rep['fbf']['within']['0.25m,2deg']:.3f}, median {fbf_t} ms per frame")
for f in failures: print("FAIL:", f)
sys.exit(1 if failures else 0)
PY
