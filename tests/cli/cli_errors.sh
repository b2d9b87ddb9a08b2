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

echo "$passes passed, $fails failed"
[ $fails -eq 0 ]
