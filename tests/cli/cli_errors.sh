#!/usr/bin/env bash
# Bad input to the command-line tools gets one clear line and a non-zero exit,
# never a crash or a half-written map. Usage: cli_errors.sh BIN_DIR
set -u
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0 passes=0

# A minimal kapture folder: two posed 64x64 random PGM images.
make_kapture() {
  local d=$1
  mkdir -p "$d/sensors/records_data"
  printf '# kapture format: 1.1\ncam, , camera, PINHOLE, 64, 64, 50, 50, 32, 32\n' > "$d/sensors/sensors.txt"
  printf '# kapture format: 1.1\n0, cam, a.pgm\n1, cam, b.pgm\n' > "$d/sensors/records_camera.txt"
  printf '# kapture format: 1.1\n0, cam, 1, 0, 0, 0, 0, 0, 0\n1, cam, 1, 0, 0, 0, -0.2, 0, 0\n' > "$d/sensors/trajectories.txt"
  for f in a b; do
    { printf 'P5\n64 64\n255\n'; head -c 4096 /dev/urandom; } > "$d/sensors/records_data/$f.pgm"
  done
}

# expect NAME EXPECTED_SUBSTRING COMMAND...: non-zero exit, no crash (exit < 128),
# and the first line of stderr says what is wrong (usage text may follow it).
expect() {
  local name=$1 needle=$2
  shift 2
  local err rc
  err=$("$@" 2>&1 >/dev/null)
  rc=$?
  if [ $rc -eq 0 ] || [ $rc -ge 128 ] || ! printf '%s' "$err" | head -1 | grep -qi -- "$needle"; then
    echo "FAIL $name: rc=$rc, stderr: $err"
    fails=$((fails + 1))
  else
    echo "ok   $name: $(printf '%s' "$err" | head -1)"
    passes=$((passes + 1))
  fi
}

# 1. A missing image.
make_kapture "$tmp/k1"; rm "$tmp/k1/sensors/records_data/b.pgm"
expect missing-image "not found" "$bin/vloc-map" build --kapture "$tmp/k1" --out "$tmp/m1.vloc" --quiet
[ -e "$tmp/m1.vloc" ] && { echo "FAIL missing-image wrote a map"; fails=$((fails + 1)); }

# 2. An unknown camera model.
make_kapture "$tmp/k2"; sed -i 's/PINHOLE/FISHEYE_9000/' "$tmp/k2/sensors/sensors.txt"
expect unknown-model "camera model" "$bin/vloc-map" build --kapture "$tmp/k2" --out "$tmp/m2.vloc" --quiet

# 3. A pose missing for an image.
make_kapture "$tmp/k3"; sed -i '/^1, cam/d' "$tmp/k3/sensors/trajectories.txt"
expect missing-pose "pose" "$bin/vloc-map" build --kapture "$tmp/k3" --out "$tmp/m3.vloc" --quiet

# 4. An unreadable image; the map that was there before stays untouched.
make_kapture "$tmp/k4"; echo "not an image" > "$tmp/k4/sensors/records_data/a.pgm"
echo OLD > "$tmp/m4.vloc"
expect unreadable-image "cannot read image" "$bin/vloc-map" build --kapture "$tmp/k4" --out "$tmp/m4.vloc" --quiet
[ "$(cat "$tmp/m4.vloc")" = OLD ] || { echo "FAIL unreadable-image clobbered the old map"; fails=$((fails + 1)); }
ls "$tmp" | grep -q '\.tmp\.' && { echo "FAIL a temporary file was left behind"; fails=$((fails + 1)); }

# 5. A missing folder, a bad option value, an unknown command.
expect missing-folder "sensors.txt" "$bin/vloc-map" build --kapture "$tmp/nope" --out "$tmp/m5.vloc"
expect bad-number "max-features: value lots not in range" "$bin/vloc-map" build --kapture "$tmp/k1" --out "$tmp/m5.vloc" --max-features lots
expect unknown-command "unknown command" "$bin/vloc-map" frobnicate

# 6. verify and inspect on damaged or foreign files.
expect verify-not-a-map "not a vloc map" "$bin/vloc-map" verify "$tmp/m4.vloc"
expect verify-missing "cannot open" "$bin/vloc-map" verify "$tmp/none.vloc"
expect inspect-not-a-map "not a vloc map" "$bin/vloc-map" inspect "$tmp/m4.vloc"

# 7. vloc-localize and vloc-eval.
make_kapture "$tmp/k0"
expect localize-missing-map "cannot open" "$bin/vloc-localize" --map "$tmp/none.vloc" --kapture "$tmp/k0" --out "$tmp/p.txt"
expect localize-no-args "required" "$bin/vloc-localize"
printf 'a.pgm 1 0 0\n' > "$tmp/bad_poses.txt"
expect eval-bad-line "expected" "$bin/vloc-eval" --gt "$tmp/k0" --est "$tmp/bad_poses.txt"

# 8. The conventions every program follows: -h/--help and --version exit 0 on
# every program and subcommand; a usage error exits 2, a failure 1.
exit_is() {
  local name=$1 want=$2
  shift 2
  "$@" >/dev/null 2>&1
  local rc=$?
  if [ $rc -eq "$want" ]; then
    echo "ok   $name: exit $rc"
    passes=$((passes + 1))
  else
    echo "FAIL $name: exit $rc, expected $want"
    fails=$((fails + 1))
  fi
}
for p in vloc-map vloc-sim vloc-localize vloc-eval; do
  exit_is "$p-help" 0 "$bin/$p" --help
  exit_is "$p-h" 0 "$bin/$p" -h
  exit_is "$p-version" 0 "$bin/$p" --version
  exit_is "$p-unknown-option" 2 "$bin/$p" --no-such-option
done
for c in build calibrate inspect verify; do
  exit_is "vloc-map-$c-help" 0 "$bin/vloc-map" "$c" --help
done
exit_is vloc-map-no-command 2 "$bin/vloc-map"
exit_is vloc-map-bad-value 2 "$bin/vloc-map" build --kapture "$tmp/k1" --out "$tmp/m5.vloc" --trees 99
exit_is vloc-map-opt-equals-value 1 "$bin/vloc-map" verify "$tmp/m4.vloc"
exit_is vloc-localize-opt-equals 1 "$bin/vloc-localize" --map="$tmp/none.vloc" --kapture="$tmp/k0" --out="$tmp/p.txt"
exit_is vloc-eval-missing-file 1 "$bin/vloc-eval" --gt "$tmp/k0" --est "$tmp/none.txt"
[ "$("$bin/vloc-map" --version)" = "$("$bin/vloc-localize" --version)" ] && echo "ok   version: $("$bin/vloc-map" --version)" || { echo "FAIL version strings differ"; fails=$((fails + 1)); }

# check NAME CONDITION-COMMAND...: a plain assertion.
check() {
  local name=$1
  shift
  if "$@"; then
    echo "ok   $name"
    passes=$((passes + 1))
  else
    echo "FAIL $name"
    fails=$((fails + 1))
  fi
}
quiet() { "$@" > /dev/null 2>&1; }
not_grep() { ! grep -q "$@"; }
no_temporaries() { ! find "$@" -name '*.tmp.*' | grep -q .; }

# 9. Numeric options are read as 64-bit numbers and checked against their range:
# 4294967296 no longer wraps to 0 threads (issue 14, item 3).
for v in 4294967296 -1 18446744073709551617 2.5; do
  expect "localize-threads-$v" "threads: value $v not in range \[1, 256\]" \
    "$bin/vloc-localize" --map "$tmp/none.vloc" --kapture "$tmp/k0" --out "$tmp/p.txt" --threads "$v"
done
expect build-threads-huge "threads: value 4294967296 not in range \[0, 1024\]" \
  "$bin/vloc-map" build --kapture "$tmp/k0" --out "$tmp/m9.vloc" --threads 4294967296
expect build-max-features-huge "max-features: value 4294967312 not in range" \
  "$bin/vloc-map" build --kapture "$tmp/k0" --out "$tmp/m9.vloc" --max-features 4294967312
for v in 0 0.9 nan -0.01; do
  expect "build-contrast-threshold-$v" "contrast-threshold: value $v not in range" \
    "$bin/vloc-map" build --kapture "$tmp/k0" --out "$tmp/m9.vloc" --contrast-threshold "$v"
done
expect calibrate-threads-huge "threads: value 4294967296 not in range" \
  "$bin/vloc-map" calibrate "$tmp/m9.vloc" --kapture "$tmp/k0" --threads 4294967296
expect calibrate-holdout-zero "holdout: value 0 not in range" \
  "$bin/vloc-map" calibrate "$tmp/m9.vloc" --kapture "$tmp/k0" --holdout 0
# CLI::PositiveNumber, NonNegativeNumber and Range let NaN and infinity through;
# tools::PositiveReal, NonNegativeReal and RealRange do not.
expect calibrate-pose-threshold-nan "pose-threshold-m: value nan is not a finite number > 0" \
  "$bin/vloc-map" calibrate "$tmp/m9.vloc" --kapture "$tmp/k0" --pose-threshold-m nan
expect build-max-dt-inf "max-dt: value inf is not a finite number >= 0" \
  "$bin/vloc-map" build --tum "$tmp/t.txt" --images "$tmp" --camera "PINHOLE, 4, 4, 1, 1, 1, 1" \
  --out "$tmp/m9.vloc" --max-dt inf
expect localize-timestamp-scale-nan "timestamp-scale: value nan is not a finite number > 0" \
  "$bin/vloc-localize" --map "$tmp/none.vloc" --kapture "$tmp/k0" --out "$tmp/p.txt" --timestamp-scale nan
expect sim-focal-nan "focal: value nan is not a finite number >= 0" "$bin/vloc-sim" --out "$tmp/s9" --focal nan
expect calibrate-distant-nan "distant-spacings: value nan not in range \[0, 1000\]" \
  "$bin/vloc-map" calibrate "$tmp/m9.vloc" --kapture "$tmp/k0" --distant-spacings nan
expect calibrate-distant-negative "distant-spacings: value -1 not in range \[0, 1000\]" \
  "$bin/vloc-map" calibrate "$tmp/m9.vloc" --kapture "$tmp/k0" --distant-spacings -1
expect localize-max-image-size-huge "max-image-size: value 4294967360 not in range" \
  "$bin/vloc-localize" --map "$tmp/none.vloc" --kapture "$tmp/k0" --out "$tmp/p.txt" --max-image-size 4294967360
expect sim-threads-huge "threads: value 4294967296 not in range" "$bin/vloc-sim" --out "$tmp/s9" --threads 4294967296
expect sim-images-huge "mapping-images: value 4294967297 not in range" "$bin/vloc-sim" --out "$tmp/s9" --mapping-images 4294967297
exit_is localize-threads-huge-usage 2 "$bin/vloc-localize" --map "$tmp/none.vloc" --kapture "$tmp/k0" --out "$tmp/p.txt" --threads 4294967296

# 10. A small generated mall that localises, a calibrated map (the default) and
# an uncalibrated one (--no-calibrate).
"$bin/vloc-sim" --out "$tmp/mall" --mapping-images 12 --queries 4 --image-size 320x240 \
  --query-size 320x240 --no-depth --seed 3 --quiet > /dev/null
"$bin/vloc-map" build --kapture "$tmp/mall/mapping" --out "$tmp/mall.vloc" --gravity 0,1,0 \
  --quiet > "$tmp/build.txt" 2> "$tmp/build.err"
check build-calibrates-by-default grep -q "calibrated           yes" "$tmp/build.txt"
"$bin/vloc-map" build --kapture "$tmp/mall/mapping" --out "$tmp/mall_uncal.vloc" --gravity 0,1,0 \
  --no-calibrate --quiet > "$tmp/build_uncal.txt"
"$bin/vloc-localize" --map "$tmp/mall_uncal.vloc" --kapture "$tmp/mall/query" --out "$tmp/p10.txt" \
  --quiet 2> "$tmp/l10.err"
check localize-quiet-still-says-uncalibrated grep -q "not calibrated" "$tmp/l10.err"
check build-no-calibrate grep -q "calibrated           no (--no-calibrate)" "$tmp/build_uncal.txt"
# calibrate localises its samples with the app's options when given: it says
# which, and the model it writes differs from the default options' one.
"$bin/vloc-map" calibrate "$tmp/mall.vloc" --kapture "$tmp/mall/mapping" --out "$tmp/mall_cal.vloc" \
  --quiet > "$tmp/cal_default.txt"
"$bin/vloc-map" calibrate "$tmp/mall.vloc" --kapture "$tmp/mall/mapping" --out "$tmp/mall_fine.vloc" \
  --max-image-size 240 --fine-octave --quiet > "$tmp/cal_fine.txt"
check calibrate-says-its-options grep -q "localised as the app will: 240 px working size, fine octave on" \
  "$tmp/cal_fine.txt"
check calibrate-default-options grep -q "localised as the app will: 960 px working size, fine octave off" \
  "$tmp/cal_default.txt"
check calibrate-options-change-the-model bash -c "! cmp -s '$tmp/mall_cal.vloc' '$tmp/mall_fine.vloc'"
expect calibrate-size-small "max-image-size: value 8 not in range" \
  "$bin/vloc-map" calibrate "$tmp/mall.vloc" --kapture "$tmp/mall/mapping" --max-image-size 8
# By default a map keeps only the keypoints with a 3D point; --borrowers keeps
# more, and a budget of 0 takes the map back to those with a point.
kp() { sed -n 's/^  keypoints  *\([0-9]*\) .*/\1/p' "$1"; }
check build-default-only-points grep -q "keypoints with depth .*(100.0%)" "$tmp/build.txt"
"$bin/vloc-map" build --kapture "$tmp/mall/mapping" --out "$tmp/mall_bor.vloc" --gravity 0,1,0 \
  --no-calibrate --borrowers --quiet > "$tmp/build_bor.txt"
check build-borrowers-keep-more test "$(kp "$tmp/build_bor.txt")" -gt "$(kp "$tmp/build_uncal.txt")"
"$bin/vloc-map" build --kapture "$tmp/mall/mapping" --out "$tmp/mall_b0.vloc" --gravity 0,1,0 \
  --no-calibrate --borrowers --keypoint-budget 0 --quiet > "$tmp/build_b0.txt"
check build-budget-zero-only-points test "$(kp "$tmp/build_b0.txt")" -eq "$(kp "$tmp/build_uncal.txt")"
expect build-budget-range "keypoint-budget: value 70000 not in range" "$bin/vloc-map" build \
  --kapture "$tmp/mall/mapping" --out "$tmp/mall_b1.vloc" --keypoint-budget 70000
# inspect names the confidence model's feature set (3 since the pose features
# are read after the second look, localize/rematch.h), and says how to
# calibrate a map that is not.
"$bin/vloc-map" inspect "$tmp/mall.vloc" > "$tmp/i10.txt"
check inspect-feature-set grep -q "confidence           calibrated, feature set 3" "$tmp/i10.txt"
"$bin/vloc-map" inspect --json "$tmp/mall_uncal.vloc" > "$tmp/i10u.json"
check inspect-json-uncalibrated grep -q '"calibrated":false,"confidence_feature_set":0' "$tmp/i10u.json"
exit_is build-calibrate-and-no-calibrate 2 "$bin/vloc-map" build --kapture "$tmp/mall/mapping" \
  --out "$tmp/m10.vloc" --calibrate --no-calibrate

# 11. Calibration where no sample gets a pose (the mapping images replaced by
# noise of the same size): a clear error, not exit 139, and the map unchanged
# (issue 14, item 2).
cp -r "$tmp/mall/mapping" "$tmp/noise"
for f in "$tmp/noise/sensors/records_data"/*/*; do
  { printf 'P5\n320 240\n255\n'; head -c 76800 /dev/urandom; } > "$f"
done
sum_before=$(sha256sum < "$tmp/mall_uncal.vloc")
expect calibrate-no-pose "no calibration sample got a pose" \
  "$bin/vloc-map" calibrate "$tmp/mall_uncal.vloc" --kapture "$tmp/noise" --quiet
check calibrate-no-pose-map-unchanged test "$(sha256sum < "$tmp/mall_uncal.vloc")" = "$sum_before"
check calibrate-no-pose-no-temporary no_temporaries "$tmp"
# vloc-map update: a bad box, a kapture that is not there, a map that is not
# a map; each a message, and the map left as it was.
expect update-bad-box "x0,y0,z0,x1,y1,z1" \
  "$bin/vloc-map" update "$tmp/mall_uncal.vloc" --kapture "$tmp/mall/mapping" --replace-area 1,2,3
expect update-missing-kapture "sensors.txt" \
  "$bin/vloc-map" update "$tmp/mall_uncal.vloc" --kapture "$tmp/nope" --quiet
echo "not a map" > "$tmp/notmap.vloc"
expect update-not-a-map "notmap.vloc" \
  "$bin/vloc-map" update "$tmp/notmap.vloc" --kapture "$tmp/mall/mapping" --quiet
check update-errors-map-unchanged test "$(sha256sum < "$tmp/mall_uncal.vloc")" = "$sum_before"
check update-errors-no-temporary no_temporaries "$tmp"
# Too few images: build warns and writes an uncalibrated map; --calibrate fails
# and leaves the old map.
"$bin/vloc-map" build --kapture "$tmp/k0" --out "$tmp/m11.vloc" --quiet > "$tmp/b11.txt" 2> "$tmp/b11.err"
check build-small-warns grep -q "warning: the map is not calibrated: 2 mapping images" "$tmp/b11.err"
check build-small-writes-map quiet "$bin/vloc-map" verify "$tmp/m11.vloc"
# ... without the zero model its calibration slot held (the build serialises
# with one and drops it when calibration cannot run).
"$bin/vloc-map" inspect --json "$tmp/m11.vloc" > "$tmp/m11.json"
check build-small-map-has-no-model not_grep '"confidence"' "$tmp/m11.json"
echo OLD > "$tmp/m11b.vloc"
expect build-calibrate-small "calibration needs 4 at least" \
  "$bin/vloc-map" build --kapture "$tmp/k0" --out "$tmp/m11b.vloc" --calibrate --quiet
check build-calibrate-small-old-map-kept test "$(cat "$tmp/m11b.vloc")" = OLD

# 12. vloc-localize's outputs (issue 14, item 7).
q=$tmp/mall/query
echo OLD > "$tmp/p12.txt"
expect localize-jsonl-unwritable "jsonl" "$bin/vloc-localize" --map "$tmp/mall.vloc" --kapture "$q" \
  --out "$tmp/p12.txt" --jsonl "$tmp/no/such/dir/d.jsonl" --quiet
check localize-jsonl-unwritable-poses-kept test "$(cat "$tmp/p12.txt")" = OLD
expect localize-out-unwritable "out" "$bin/vloc-localize" --map "$tmp/mall.vloc" --kapture "$q" \
  --out "$tmp/no/such/dir/p.txt" --quiet
expect localize-out-dev-full "no space left" "$bin/vloc-localize" --map "$tmp/mall.vloc" --kapture "$q" \
  --out /dev/full --quiet
expect localize-jsonl-dev-full "no space left" "$bin/vloc-localize" --map "$tmp/mall.vloc" --kapture "$q" \
  --out "$tmp/p12.txt" --jsonl /dev/full --quiet
check localize-dev-full-poses-kept test "$(cat "$tmp/p12.txt")" = OLD
"$bin/vloc-localize" --map "$tmp/mall.vloc" --kapture "$q" --out /dev/stdout --quiet > "$tmp/stdout.txt"
# The second look: off, and on every pose, which can only add inliers.
expect localize-rematch-range "rematch-below: value -1 not in range" "$bin/vloc-localize" \
  --map "$tmp/mall.vloc" --kapture "$q" --out "$tmp/p12r.txt" --rematch-below -1
for rb in 0 4294967295; do
  "$bin/vloc-localize" --map "$tmp/mall.vloc" --kapture "$q" --out "$tmp/p12r$rb.txt" \
    --jsonl "$tmp/d12r$rb.jsonl" --rematch-below "$rb" --quiet
done
check localize-rematch-every-pose-adds-inliers python3 -c '
import json, sys
off = [json.loads(l) for l in open(sys.argv[1])]
on = [json.loads(l) for l in open(sys.argv[2])]
assert len(off) == len(on) > 0
assert all(b["inliers"] >= a["inliers"] for a, b in zip(off, on) if a["solver"] != "none")
assert sum(b["inliers"] for b in on) > sum(a["inliers"] for a in off)
' "$tmp/d12r0.jsonl" "$tmp/d12r4294967295.jsonl"
check localize-out-dev-stdout test -s "$tmp/stdout.txt"
# The oblique retry runs only on queries the first try refused: off, those
# are the refused ones, and every other answer is the same. One query is
# made a blank grey frame (a PGM under its name: images are read by their
# content), which every try refuses.
cp -r "$q" "$tmp/qblank"
python3 - "$tmp/qblank" <<'PY'
import os, sys
d = sys.argv[1]
rows = [[x.strip() for x in l.split(",")] for l in open(os.path.join(d, "sensors", "records_camera.txt"))
        if l.strip() and not l.startswith("#")]
cams = {f[0]: f for f in ([x.strip() for x in l.split(",")]
                          for l in open(os.path.join(d, "sensors", "sensors.txt"))
                          if l.strip() and not l.startswith("#"))}
w, h = int(cams[rows[0][1]][4]), int(cams[rows[0][1]][5])
with open(os.path.join(d, "sensors", "records_data", rows[0][2]), "wb") as f:
    f.write(b"P5 %d %d 255\n" % (w, h) + bytes([128]) * (w * h))
PY
for retry in on off; do
  flag=(); [ "$retry" = off ] && flag=(--no-oblique-retry)
  "$bin/vloc-localize" --map "$tmp/mall.vloc" --kapture "$tmp/qblank" --out "$tmp/p12o$retry.txt" \
    --jsonl "$tmp/d12o$retry.jsonl" "${flag[@]}" --quiet
done
check localize-oblique-retry-only-on-refused python3 -c '
import json, sys
on = [json.loads(l) for l in open(sys.argv[1])]
off = [json.loads(l) for l in open(sys.argv[2])]
assert len(on) == len(off) > 0 and not any(b["retried"] for b in off)
for a, b in zip(on, off):
    assert a["image"] == b["image"]
    if a["retried"]:
        assert b["status"] == "not localised", a["image"]
    else:
        assert b["status"] == a["status"] and b["inliers"] == a["inliers"], a["image"]
        assert b["status"] != "not localised", a["image"]
assert any(a["retried"] and a["status"] == "not localised" for a in on)  # the blank frame
print(sum(a["retried"] for a in on), "of", len(on), "retried")
' "$tmp/d12oon.jsonl" "$tmp/d12ooff.jsonl"
# --fine-octave reaches vloc's SIFT: at the same working size every query
# has more features with it, and those the plain run localises are localised.
for fine in plain fine; do
  flag=(); [ "$fine" = fine ] && flag=(--fine-octave)
  "$bin/vloc-localize" --map "$tmp/mall.vloc" --kapture "$q" --max-image-size 640 \
    --out "$tmp/p12f$fine.txt" --jsonl "$tmp/d12f$fine.jsonl" "${flag[@]}" --quiet
done
check localize-fine-octave python3 -c '
import json, sys
plain = [json.loads(l) for l in open(sys.argv[1])]
fine = [json.loads(l) for l in open(sys.argv[2])]
assert len(plain) == len(fine) > 0
for a, b in zip(plain, fine):
    assert a["image"] == b["image"] and b["features"] > a["features"], (a["image"], a["features"], b["features"])
assert sum(b["status"] == "ok" for b in fine) >= sum(a["status"] == "ok" for a in plain)
' "$tmp/d12fplain.jsonl" "$tmp/d12ffine.jsonl"
# One image whose PNG header claims 60000x60000, one whose name is not UTF-8:
# the first is that query's error line, the others are localised and written,
# and every --jsonl line is valid UTF-8 JSON.
cp -r "$q" "$tmp/q12"
first=$(awk -F', *' '!/^#/ {print $3; exit}' "$tmp/q12/sensors/records_camera.txt")
python3 - "$tmp/q12/sensors/records_data/$first" <<'PY'
import struct, sys, zlib
ihdr = struct.pack(">IIBBBBB", 60000, 60000, 8, 2, 0, 0, 0)
chunk = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64)))
PY
second=$(awk -F', *' '!/^#/ {n++; if (n == 2) {print $3; exit}}' "$tmp/q12/sensors/records_camera.txt")
bad=$(dirname "$second")/$'caf\xe9\xff'.jpg
mv "$tmp/q12/sensors/records_data/$second" "$tmp/q12/sensors/records_data/$bad"
sed -i "s|$second|$bad|" "$tmp/q12/sensors/records_camera.txt"
"$bin/vloc-localize" --map "$tmp/mall.vloc" --kapture "$tmp/q12" --out "$tmp/p12.txt" \
  --jsonl "$tmp/d12.jsonl" > "$tmp/l12.txt" 2> "$tmp/l12.err"
rc=$?
check localize-huge-image-exit-1 test $rc -eq 1
check localize-huge-image-reported grep -q "$first: cannot read" "$tmp/l12.err"
check localize-huge-image-counted grep -q "1 errors" "$tmp/l12.txt"
check localize-huge-image-others-written test "$(wc -l < "$tmp/p12.txt")" -ge 1
check localize-jsonl-line-per-query test "$(wc -l < "$tmp/d12.jsonl")" -eq 4
check localize-jsonl-valid-utf8 python3 -c '
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1], encoding="utf-8", errors="strict")]
assert any("\ufffd" in l["image"] for l in lines)' "$tmp/d12.jsonl"
check localize-no-temporaries no_temporaries "$tmp"

# 13. The confidence says whether it is calibrated (issue 14, part 2).
"$bin/vloc-localize" --map "$tmp/mall_uncal.vloc" --kapture "$q" --out "$tmp/p13.txt" \
  --jsonl "$tmp/d13u.jsonl" > /dev/null 2> "$tmp/l13.err"
check localize-says-uncalibrated grep -q "confidence is not calibrated" "$tmp/l13.err"
check localize-jsonl-uncalibrated grep -q '"confidence_calibrated":false' "$tmp/d13u.jsonl"
"$bin/vloc-localize" --map "$tmp/mall.vloc" --kapture "$q" --out "$tmp/p13c.txt" \
  --jsonl "$tmp/d13c.jsonl" > /dev/null 2> "$tmp/l13c.err"
check localize-calibrated-no-warning not_grep "not calibrated" "$tmp/l13c.err"
check localize-jsonl-calibrated grep -q '"confidence_calibrated":true' "$tmp/d13c.jsonl"
"$bin/vloc-eval" --gt "$q" --est "$tmp/p13c.txt" --details "$tmp/d13c.jsonl" > "$tmp/e13c.txt"
check eval-details-reliability-calibrated grep -q "reliability: confidence bin" "$tmp/e13c.txt"
"$bin/vloc-eval" --gt "$q" --est "$tmp/p13.txt" --details "$tmp/d13u.jsonl" > "$tmp/e13u.txt"
check eval-details-no-reliability-uncalibrated grep -q "reliability: none; the map's confidence is not calibrated" "$tmp/e13u.txt"

# 14. vloc-map build --out that is not a regular file (issue 14, item 8): a
# device node, FIFO, folder or dangling link is refused and left as it was; a
# symlink is written through to its target, atomically, and stays a link.
expect build-out-device "not a regular file" "$bin/vloc-map" build --kapture "$tmp/k0" --out /dev/null --quiet
mkfifo "$tmp/fifo"
expect build-out-fifo "not a regular file" "$bin/vloc-map" build --kapture "$tmp/k0" --out "$tmp/fifo" --quiet
check build-out-fifo-kept test -p "$tmp/fifo"
mkdir "$tmp/dir14"
expect build-out-folder "is a folder" "$bin/vloc-map" build --kapture "$tmp/k0" --out "$tmp/dir14" --quiet
ln -s "$tmp/nowhere/x.vloc" "$tmp/dangling.vloc"
expect build-out-dangling-link "symbolic link" "$bin/vloc-map" build --kapture "$tmp/k0" --out "$tmp/dangling.vloc" --quiet
mkdir "$tmp/real14"
echo OLD > "$tmp/real14/target.vloc"
ln -s real14/target.vloc "$tmp/link.vloc"
"$bin/vloc-map" build --kapture "$tmp/k0" --out "$tmp/link.vloc" --quiet > /dev/null 2>&1
check build-out-link-stays-link test -L "$tmp/link.vloc"
check build-out-link-target-written quiet "$bin/vloc-map" verify "$tmp/real14/target.vloc"
check build-out-link-no-temporaries no_temporaries "$tmp"
"$bin/vloc-map" calibrate "$tmp/link.vloc" --kapture "$tmp/k0" --quiet > /dev/null 2>&1
check calibrate-link-stays-link test -L "$tmp/link.vloc"

# 15. vloc-eval on a pose file that cannot be the run's (issue 14, item 10).
mkdir "$tmp/estdir"
expect eval-est-folder "is a folder" "$bin/vloc-eval" --gt "$q" --est "$tmp/estdir"
: > "$tmp/empty.txt"
expect eval-est-empty "no pose lines" "$bin/vloc-eval" --gt "$q" --est "$tmp/empty.txt"
printf 'other/x.jpg 1 0 0 0 0 0 0\n' > "$tmp/other.txt"
expect eval-est-unmatched "names a query image" "$bin/vloc-eval" --gt "$q" --est "$tmp/other.txt"

echo "$passes passed, $fails failed"
[ $fails -eq 0 ]
