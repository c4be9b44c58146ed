# Sourced by scripts/asan and scripts/fuzz: the one AddressSanitizer +
# UndefinedBehaviorSanitizer build (build-asan/, clang, libFuzzer coverage
# on) that both the sanitized test suite and the fuzzers use, and the
# sanitizer run-time options with the project's suppression files.
# Expects the working directory to be the repository root.

asan_dir=build-asan
asan_jobs=${MUGL_BUILD_JOBS:-2}

# Configures build-asan/ (idempotent). -O1 and line tables: fast to build,
# fast enough to run, and stack traces with file:line. No benchmarks: they
# are timed in the Release build.
asan_configure() {
  local flags="-O1 -g1 -DNDEBUG"
  CC=clang CXX=clang++ cmake -S . -B "$asan_dir" -G Ninja \
    -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_C_FLAGS_RELEASE="$flags" -DCMAKE_CXX_FLAGS_RELEASE="$flags" \
    -DMUGL_SANITIZE=address,undefined -DMUGL_FUZZ=ON -DMUGL_BENCH=OFF >/dev/null
}

# Builds the given targets ("all" for everything) at low priority.
asan_build() {
  nice -n 5 cmake --build "$asan_dir" -j"$asan_jobs" --target "$@"
}

# Any report stops the process with status 66 (no program of ours exits so:
# a report in a subprocess a test runs cannot pass for one of mugl-client's
# exit codes). Leaks count. Suppressions name only uninstrumented Debian
# libraries (see the files and docs/sanitizers.md).
asan_export_options() {
  local supp
  supp="$(pwd)/tests/sanitizers"
  export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:exitcode=66:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1${ASAN_OPTIONS_EXTRA:+:$ASAN_OPTIONS_EXTRA}"
  export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0${LSAN_OPTIONS_EXTRA:+:$LSAN_OPTIONS_EXTRA}"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:exitcode=66:suppressions=$supp/ubsan.supp${UBSAN_OPTIONS_EXTRA:+:$UBSAN_OPTIONS_EXTRA}"
}
