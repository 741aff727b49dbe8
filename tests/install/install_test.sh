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
cmake -S "$source_dir/tests/install/consumer" -B "$prefix/build" -DCMAKE_PREFIX_PATH="$prefix/usr" > /dev/null
cmake --build "$prefix/build" > /dev/null
"$prefix/build/consumer"
