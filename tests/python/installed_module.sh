#!/usr/bin/env bash
# `cmake --install` puts the Python module where Python finds it beside the
# installed libvloc: install into PREFIX, import from there with nothing of the
# build tree on the path, and check that the installed libvloc is the one loaded.
# Usage: installed_module.sh CMAKE BUILD_DIR PYTHON PREFIX
set -euo pipefail
cmake=$1 build=$2 python=$3 prefix=$4
rm -rf "$prefix"
"$cmake" --install "$build" --prefix "$prefix" > "$prefix.log" 2>&1 || { cat "$prefix.log"; exit 1; }
module=$(find "$prefix" -name 'vloc.cpython-*.so' | head -1)
[ -n "$module" ] || { echo "FAIL: cmake --install put no Python module under $prefix"; exit 1; }
echo "installed: ${module#"$prefix"/}"
cd "$prefix"
env -u PYTHONPATH -u LD_LIBRARY_PATH PYTHONPATH="$(dirname "$module")" "$python" - "$prefix" <<'PY'
import sys
import vloc
prefix = sys.argv[1]
assert vloc.__file__.startswith(prefix), vloc.__file__
loaded = [l.split()[-1] for l in open("/proc/self/maps") if "libvloc.so" in l]
print("module", vloc.__file__, "loads", sorted(set(loaded)))
assert loaded and all(p.startswith(prefix) for p in loaded), loaded
try:
    vloc.Map(prefix + "/absent.vloc")
except vloc.Error as e:
    assert e.status == vloc.Status.IO
print("ok: vloc", vloc.__version__, "library", vloc.library_version())
PY
