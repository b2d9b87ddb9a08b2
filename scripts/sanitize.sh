#!/usr/bin/env bash
# Sanitizer runs. Usage: scripts/sanitize.sh address|thread
#   address  clang, -fsanitize=address,undefined (UB is fatal) into build-asan/,
#            then the whole ctest suite there (benchmarks are not built: their
#            only test, memory_1080p, counts malloc bytes and ASan owns malloc;
#            nor are the Python and Java bindings: their modules would load the
#            sanitizer runtime into an uninstrumented python3 or java).
#   thread   clang, -fsanitize=thread into build-tsan/, only the test programs
#            that run vloc on several threads, then those tests (gtest filters).
# Suppressions (third-party code only, each with its reason) are in
# tests/sanitizers/. Environment: VLOC_JOBS (build jobs, default nproc),
# VLOC_TEST_JOBS (ctest -j, default 2), VLOC_CMAKE_ARGS (extra configure args,
# e.g. the ccache launchers). The compiler is clang: the fuzzers need it, the
# distribution's OpenCV (gcc, libstdc++) links with it, and it compiles this
# code base faster than gcc 12.
set -euo pipefail
cd "$(dirname "$0")/.."
kind=${1:-}
case "$kind" in
  address) flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" ;;
  thread) flags="-fsanitize=thread -fno-omit-frame-pointer" ;;
  *) echo "usage: scripts/sanitize.sh address|thread" >&2; exit 2 ;;
esac
command -v clang++ >/dev/null || { echo "sanitize: clang++ not found" >&2; exit 2; }
# A C program (c_app, the C API tests) linked against sanitised libvloc needs
# UBSan's C++ part (vptr checks) too, which clang links only for C++ links, and
# the libstdc++ that part uses.
link="-fsanitize-link-c++-runtime -lstdc++"
src=$(pwd)
supp=$src/tests/sanitizers
jobs=${VLOC_JOBS:-$(nproc)}
# -O1 with line tables: a third less compile time than -O2 -g, stacks still name lines.
opt="-O1 -gline-tables-only"
dir=${VLOC_SANITIZE_BUILD_DIR:-build-${kind/address/asan}}
dir=${dir/build-thread/build-tsan}

configure() {
  CC=clang CXX=clang++ cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=None \
    -DCMAKE_C_FLAGS="$opt $flags" -DCMAKE_CXX_FLAGS="$opt $flags" \
    -DCMAKE_EXE_LINKER_FLAGS="$flags $link" -DCMAKE_SHARED_LINKER_FLAGS="$flags" \
    -DVLOC_BUILD_BENCHMARKS=OFF -DVLOC_BUILD_PYTHON=OFF -DVLOC_BUILD_JAVA=OFF \
    "$@" ${VLOC_CMAKE_ARGS:-} >/dev/null
}

# What every sanitised process (ctest runs programs and scripts that run
# programs) reads.
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.supp"

start=$(date +%s)
if [ "$kind" = address ]; then
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1"
  export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
  configure
  cmake --build "$dir" -j "$jobs"
  echo "sanitize: address build $(( $(date +%s) - start )) s"
  t=$(date +%s)
  ctest --test-dir "$dir" --output-on-failure -j "${VLOC_TEST_JOBS:-2}"
  echo "sanitize: address tests $(( $(date +%s) - t )) s"
else
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp"
  # OpenCV's parallel_for_ runs on its own (uninstrumented) thread pool; with
  # one thread it runs inline, so TSan sees every access vloc makes itself.
  export OPENCV_FOR_THREADS_NUM=1
  configure
  # The programs holding the concurrency tests (tests/sanitizers/tsan_tests.txt):
  # only those are built.
  mapfile -t lines < <(grep -v '^#' "$supp/tsan_tests.txt" | sed '/^\s*$/d')
  targets=()
  for l in "${lines[@]}"; do targets+=("${l%% *}"); done
  cmake --build "$dir" -j "$jobs" --target $(printf '%s\n' "${targets[@]}" | sort -u)
  # The tests read the dataset maps; they are inputs here, not under test, so
  # the plain build's are used (made by its build_test_maps fixture, which CI
  # has run just before; made here from the plain build when absent).
  plain=${VLOC_BUILD_DIR:-build}
  if [ ! -f "$plain/test_maps/virtual-gallery.vloc" ] && [ -d "$plain" ]; then
    ctest --test-dir "$plain" -R '^build_test_maps$' --output-on-failure
  fi
  if [ -d "$plain/test_maps" ]; then
    rm -rf "$dir/test_maps"
    ln -s "$(cd "$plain/test_maps" && pwd)" "$dir/test_maps"
  fi
  echo "sanitize: thread build $(( $(date +%s) - start )) s"
  t=$(date +%s)
  status=0
  for l in "${lines[@]}"; do
    exe=${l%% *} filter=${l#* }
    echo "sanitize: $exe --gtest_filter=$filter"
    "$dir/bin/$exe" --gtest_filter="$filter" --gtest_brief=1 || status=1
  done
  echo "sanitize: thread tests $(( $(date +%s) - t )) s"
  exit $status
fi
