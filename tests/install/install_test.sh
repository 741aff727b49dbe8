#!/usr/bin/env bash
# Installs the build tree into a temporary prefix and builds a consumer with find_package(imualign).
set -euo pipefail
build_dir=$1
source_dir=$2
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build_dir" --prefix "$prefix/usr" > /dev/null
test -f "$prefix/usr/share/imualign/paper-values.yaml"
test -x "$prefix/usr/bin/imualign"
# IMUALIGN_CONSUMER_CXX, _CXX_FLAGS, _LINKER_FLAGS: the compiler and flags of the tested build (tests/CMakeLists.txt).
consumer_args=()
[ -n "${IMUALIGN_CONSUMER_CXX:-}" ] && consumer_args+=(-DCMAKE_CXX_COMPILER="$IMUALIGN_CONSUMER_CXX")
[ -n "${IMUALIGN_CONSUMER_CXX_FLAGS:-}" ] && consumer_args+=(-DCMAKE_CXX_FLAGS="$IMUALIGN_CONSUMER_CXX_FLAGS")
[ -n "${IMUALIGN_CONSUMER_LINKER_FLAGS:-}" ] && consumer_args+=(-DCMAKE_EXE_LINKER_FLAGS="$IMUALIGN_CONSUMER_LINKER_FLAGS")
cmake -S "$source_dir/tests/install/consumer" -B "$prefix/build" -DCMAKE_PREFIX_PATH="$prefix/usr" \
      "${consumer_args[@]}" > /dev/null
cmake --build "$prefix/build" > /dev/null
"$prefix/build/consumer"
