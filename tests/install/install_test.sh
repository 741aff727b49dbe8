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

# The installed binary runs with the source and build trees out of reach: a study copied elsewhere, run from an
# unrelated folder, with the installed config files removed and IMUALIGN_CONFIG_DIR unset (the configuration is
# compiled in).
rm -rf "$prefix/usr/share/imualign"
study="$prefix/study"
mkdir -p "$study/trials"
cp "$source_dir/sample_trials/study.yaml" "$source_dir/sample_trials/specimen.yaml" "$study/"
cp -r "$source_dir/sample_trials/trials/T01" "$study/trials/"
sed -i '/  - id: T02/,$d' "$study/study.yaml"
(cd "$prefix" && env -u IMUALIGN_CONFIG_DIR "$prefix/usr/bin/imualign" -q run study/study.yaml)
test -f "$study/results/report.html"
grep -q "built-in config/paper-values.yaml" "$study/results/report.html"
