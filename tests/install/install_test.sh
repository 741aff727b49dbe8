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
