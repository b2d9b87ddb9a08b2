#!/usr/bin/env bash
# The heap a 1080p query needs (issue 10, section 4: at most 40 MB), measured by
# bench_memory --max-query-mb: bytes counted by an interposed malloc, so the
# bound does not depend on timing. "Needs" is the most the heap rises above
# where it was before vloc_localizer_create: what the localizer keeps (vloc's
# SIFT pyramid buffers, the keypoint cache) plus what a call allocates on top.
#
# Frames: virtual-gallery's own 1920x1080 BGR images, fox's portrait phone
# photos as 1080x1920, the Strecha scenes' 6 MP photos cropped and resized to
# 1920x1080. Some Strecha queries (one of entry, two of castle) run the
# vanishing-point fallback for a weak candidate, whose OpenCV LSD needs about
# 5 MB more than a plain query on top of the 29.6 MB of SIFT buffers; they are
# held to the same 40 MB (37.5 and 37.6 MB measured).
# Skips (exit 77) when the datasets are absent.
# Usage: memory_bound.sh BENCH_MEMORY DATASETS_DIR MAPS_DIR
set -euo pipefail
bench=$1 datasets=$2 maps=$3
if [ ! -d "$datasets" ]; then
  echo "SKIP: $datasets is absent"
  exit 77
fi
status=0 ran=0
for spec in virtual-gallery:1920x1080:40 fox:1080x1920:40 strecha-entry-P10:1920x1080:40 \
            strecha-castle-P19:1920x1080:40; do
  IFS=: read -r d frame max <<< "$spec"
  [ -d "$datasets/$d/query" ] && [ -f "$maps/$d.vloc" ] || { echo "SKIP: $d absent"; continue; }
  echo "== $d as $frame frames, at most $max MB"
  "$bench" --map "$maps/$d.vloc" --kapture "$datasets/$d/query" --frame "$frame" \
    --max-query-mb "$max" || status=1
  ran=$((ran + 1))
done
# Refused frames: strecha-entry's queries on virtual-gallery's map are not
# localised, so each runs the oblique retry (a second SIFT on the squashed
# working image, and retrieval to pose again) on top of the first try's
# vanishing-point fallback; the same bound holds (37.5 MB measured).
if [ -d "$datasets/strecha-entry-P10/query" ] && [ -f "$maps/virtual-gallery.vloc" ]; then
  echo "== strecha-entry-P10 as 1920x1080 frames on virtual-gallery's map (refused), at most 40 MB"
  out=$("$bench" --map "$maps/virtual-gallery.vloc" --kapture "$datasets/strecha-entry-P10/query" \
    --frame 1920x1080 --max-query-mb 40) || status=1
  echo "$out"
  # Every one of them must have been retried, or this measures nothing new.
  if ! grep -Eq '^retried .*: ([0-9]+) of \1$' <<< "$out"; then
    echo "FAIL: not every refused frame ran the oblique retry"
    status=1
  fi
fi
[ "$ran" -gt 0 ] || { echo "SKIP: no dataset found"; exit 77; }
exit $status
