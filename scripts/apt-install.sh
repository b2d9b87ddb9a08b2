# Sourced by the scripts that install Debian packages (setup.sh,
# build-embedded.sh, cross-test.sh): one place for "install what is missing".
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
