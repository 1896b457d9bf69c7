#!/usr/bin/env bash
# The C++ tests and the Python suite under AddressSanitizer and UndefinedBehaviorSanitizer: a
# build with -fsanitize=address,undefined in build-sanitize/ (apart from build/), the Python
# interpreter run with the ASan runtime preloaded. Any invalid memory access or undefined
# behaviour fails the run. Expects scripts/setup.sh to have installed the build tools; about
# ten minutes on a 2-core machine (doc/engine.md "Memory safety"). Run it before resolving
# anything that touches C++; .ci/run runs it too.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-sanitize
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPython_EXECUTABLE=/usr/bin/python3 \
      -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
      -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_INTERPROCEDURAL_OPTIMIZATION=OFF >/dev/null
cmake --build "$build" -j"$(nproc)"

export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
# Python itself is not instrumented and keeps memory until exit: leaks are not ours to report.
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
ctest --test-dir "$build" --output-on-failure
# The ASan runtime first, and libstdc++ with it: ASan finds the C++ runtime's __cxa_throw when it
# starts, and Python itself does not load libstdc++.
HEALDEM_BUILD_DIR="$PWD/$build" \
  LD_PRELOAD="$(g++ -print-file-name=libasan.so) $(g++ -print-file-name=libstdc++.so)" \
  /usr/bin/python3 -m pytest -q -p no:cacheprovider tests/python
