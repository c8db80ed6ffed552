#!/usr/bin/env bash
# Fuzzes vmst serve's SCPI parser with libFuzzer (Debian clang): builds fuzz/serve_parser_fuzz.cpp
# with clang++ -fsanitize=fuzzer,address,undefined into build-fuzz/ and runs it.
# Usage: scripts/fuzz-serve.sh [SECONDS]   (default 60; the corpus grows in build-fuzz/corpus)
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
seconds=${1:-60}
out="$top/build-fuzz"
mkdir -p "$out/corpus"
clang++ -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -I"$top/instrument/include" \
  "$top/fuzz/serve_parser_fuzz.cpp" "$top/instrument/src/serve/scpi.cpp" \
  "$top/instrument/src/serve/status.cpp" "$top/instrument/src/units.cpp" \
  -o "$out/serve_parser_fuzz"
exec "$out/serve_parser_fuzz" -max_total_time="$seconds" -max_len=2048 -print_final_stats=1 \
  "$out/corpus" "$top/fuzz/corpus"
