#!/usr/bin/env bash
# Bounded libFuzzer run of the case-file reader (issue 5), seeded with every example case.
# Skipped (exit 0 with a note) where clang's libFuzzer runtime is not installed.
set -u
isph="$1"; src="$2"; out="$3"
rm -rf "$out"; mkdir -p "$out/corpus"
if ! command -v clang++ >/dev/null 2>&1 || ! ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
  echo "note: clang++ or libFuzzer missing; fuzz run skipped"; exit 0
fi
cp "$src"/cases/*.toml "$src"/examples/*/*.toml "$out/corpus/" 2>/dev/null
clang++ -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -I"$src/src" -isystem /usr/include/eigen3 \
  "$src/tests/fuzz/fuzz_case_file.cpp" "$src/src/isph/io/case_file.cpp" "$src/src/isph/io/case_schema.cpp" \
  "$src/src/isph/geometry/shape.cpp" "$src/src/isph/geometry/mesh.cpp" \
  "$src/src/isph/linsolve/petsc_stub.cpp" \
  -ltomlplusplus -lfmt -o "$out/fuzz_case_file" 2> "$out/build.log" \
  || { echo "FAIL: fuzz target does not build: $(tail -5 "$out/build.log")"; exit 1; }
seconds="${ISPH_FUZZ_SECONDS:-30}"
"$out/fuzz_case_file" -max_total_time="$seconds" -max_len=4096 -timeout=10 \
  -artifact_prefix="$out/" "$out/corpus" > "$out/fuzz.log" 2>&1
rc=$?
tail -3 "$out/fuzz.log"
if [ $rc -ne 0 ]; then
  echo "FAIL: the fuzzer found a crash; reproducer in $out (add it as a test)"; exit 1
fi
echo "ok   ${seconds} s of fuzzing, no crash"
