# Shell functions the scripts share (sourced by setup.sh, build-embedded.sh and
# cross-test.sh), so that each is written once.
#
#   vloc_apt_install WHO PACKAGE...
#
# Installs, with apt-get and without recommends, the packages that dpkg does not
# list as installed; prints "WHO: installing ..." first. Uses sudo when not root.
vloc_apt_install() {
  local who=$1 missing=() p sudo=""
  shift
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "$who: installing ${missing[*]}"
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

#   vloc_closure ROOT TRIPLE ELF
#
# "size path soname" for each library in ELF's NEEDED closure, resolved as the
# loader would under ROOT ("" for this machine, /usr/TRIPLE for a Debian cross
# compiler's runtime, or a sysroot); "0 MISSING soname" for one not found.
# readelf reads any architecture's ELF files. The loader comes in as libc's
# NEEDED entry.
vloc_closure() {
  local root=$1 triple=$2 queue=("$3") f n d p
  local -A seen=()
  local dirs=("$root/lib/$triple" "$root/usr/lib/$triple" "$root/lib" "$root/usr/lib")
  while [ ${#queue[@]} -gt 0 ]; do
    f=${queue[0]}
    queue=("${queue[@]:1}")
    for n in $(readelf -d "$f" 2>/dev/null | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'); do
      [ -n "${seen[$n]:-}" ] && continue
      p=""
      for d in "${dirs[@]}"; do
        if [ -e "$d/$n" ]; then p=$(readlink -f "$d/$n"); break; fi
      done
      if [ -z "$p" ]; then seen[$n]=missing; echo "0 MISSING $n"; continue; fi
      seen[$n]=$p
      echo "$(stat -L -c %s "$p") $p $n"
      queue+=("$p")
    done
  done
}
