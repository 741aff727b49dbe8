#!/usr/bin/env bash
# Builds an imualign study folder from real lab files in a real-data folder (see docs/examples/real-data/README.md):
#   markers  c3d/opensim/walking2.c3d (Vicon gait, 250 Hz, opensim-core)
#   IMUs     xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C3C.txt (right thigh) and
#            ..._00B40C35.txt (right shank), Xsens MT Manager exports at 100 Hz (gaittoolbox, Neura Sparse)
# The files are linked, never copied. specimen.yaml is written from one frame of the C3D in which every marker it
# needs is seen; the right-leg clusters are RTH1-3 (femur) and RTB1-3 (tibia).
#
# usage: make-study.sh REAL_DATA_DIR OUT [IMUALIGN_BINARY]
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 REAL_DATA_DIR OUT [IMUALIGN_BINARY]" >&2
  exit 1
fi
real=$(cd "$1" && pwd)
out=$2
imualign=${3:-imualign}
c3d="$real/c3d/opensim/walking2.c3d"
thigh="$real/xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C3C.txt"
shank="$real/xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C35.txt"
for f in "$c3d" "$thigh" "$shank"; do
  [ -f "$f" ] || { echo "make-study.sh: missing $f" >&2; exit 2; }
done
if [ -e "$out" ]; then
  echo "make-study.sh: $out exists; give a new folder" >&2
  exit 2
fi
mkdir -p "$out/trials/T01"
ln -s "$c3d" "$out/trials/T01/walking2.c3d"
ln -s "$thigh" "$out/trials/T01/thigh_00B40C3C.txt"
ln -s "$shank" "$out/trials/T01/shank_00B40C35.txt"

# The C3D as a study CSV (mm, empty fields for gaps); frame 500 (2.0 s) shows every marker named below.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$imualign" -q convert "$c3d" "$tmp/markers.csv"
frame=500
awk -F, -v frame="$frame" '
  NR == 1 { for (i = 2; i <= NF; i += 3) { name = substr($i, 1, length($i) - 2); col[name] = i }; next }
  NR == frame + 1 {
    split("RHJC RMFC RLFC RAJC RTH1 RTH2 RTH3 RTB1 RTB2 RTB3", names, " ")
    for (k in names) {
      n = names[k]; c = col[n]
      if (c == "" || $c == "" || $(c + 1) == "" || $(c + 2) == "") { print "marker " n " is not seen in frame " frame > "/dev/stderr"; exit 3 }
      p[n] = sprintf("[%s, %s, %s]", $c, $(c + 1), $(c + 2))
    }
    print "# Written by docs/examples/real-data/make-study.sh from frame " frame " of walking2.c3d (lab frame, mm)."
    print "# Skin and lab markers stand in for CT landmarks: FHC = RHJC (the lab'"'"'s hip joint centre), the femoral"
    print "# condyles FMCC/FLCC = RMFC/RLFC, the tibial condyles TMCC/TLCC = the same two markers (they sit on the"
    print "# joint line), TAC = RAJC (the lab'"'"'s ankle joint centre)."
    print "side: right"
    print "units: mm"
    print "femur:"
    print "  landmarks: {FHC: " p["RHJC"] ", FMCC: " p["RMFC"] ", FLCC: " p["RLFC"] "}"
    print "  cluster: {RTH1: " p["RTH1"] ", RTH2: " p["RTH2"] ", RTH3: " p["RTH3"] "}"
    print "tibia:"
    print "  landmarks: {TMCC: " p["RMFC"] ", TLCC: " p["RLFC"] ", TAC: " p["RAJC"] "}"
    print "  cluster: {RTB1: " p["RTB1"] ", RTB2: " p["RTB2"] ", RTB3: " p["RTB3"] "}"
    done = 1
    exit
  }
  END { if (!done) exit 3 }' "$tmp/markers.csv" > "$out/specimen.yaml"

cat > "$out/study.yaml" <<'YAML'
# A study made of real lab files (docs/examples/real-data/README.md). The markers and the IMUs come from two
# different recordings, so the run shows that the path from lab files to results works; its errors say nothing
# about alignment quality.
format: imualign-study/1
name: real-files-example
specimen: specimen.yaml
sample_rate_hz: 100
# Units of study CSVs only: the lab files are read in the units their readers convert to (SI).
units: {gyroscope: rad/s, accelerometer: m/s^2, markers: mm}
# The right-leg clusters are seen in C3D frames 377-983 (1.50-3.93 s): one window of 200 IMU samples inside them.
windows: {length: 200, count: 1, offset: 170}
# The C3D is at 250 Hz: its markers are resampled onto the 100 Hz IMU samples (no clock offset is known).
sync: {offset_s: 0}
models: [hinge_norm, hinge_rotation, two_axes]
output: results
trials:
  - id: T01
    plane: vertical
    excitation: mixed
    rom_deg: 60
    imu_femur: trials/T01/thigh_00B40C3C.txt
    imu_tibia: {file: trials/T01/shank_00B40C35.txt, format: xsens}
    markers: trials/T01/walking2.c3d
YAML
echo "make-study.sh: wrote $out (run: imualign run $out/study.yaml)"
