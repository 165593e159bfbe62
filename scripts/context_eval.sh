#!/usr/bin/env bash
# The context-detection evaluation of docs/context.md. (1) Simulated: `umbra simulate` static
# street receivers on the Gothenburg DSM (40 min at 1 Hz), cut by bench/context_scenes into
# 60 s scenes outdoor -> intermediate -> indoor -> intermediate -> ... (building entry loss
# N(20, 5) dB; intermediate: half the sky and everything above 60 deg behind it), then
# `umbra context` with the paper's model; confusion matrix against the scenes, with every
# system and with GPS + GLONASS only (the paper's receiver). (2) Real logs read as they are:
# the share of epochs in each state. Writes bench/results/context_eval.md.
#   bash scripts/context_eval.sh [build]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
umbra=$build/umbra
nav=data/gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx
dsm=data/gothenburg/DSM_KRbig.tif dtm=data/gothenburg/DEM_KRbig.tif
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=bench/results/context_eval.md
"$build/bench/pick_street_points" "$dsm" "$dtm" data/gothenburg/buildings.shp --every 25 \
  --margin 10 -o "$work/pts.csv" >/dev/null
"$umbra" -q simulate "$dsm" --nav "$nav" --static "$work/pts.csv" --time 2016-06-06T11:00:00 \
  --until 2016-06-06T11:40:00 --seed 4 -o "$work/sim.csv"
"$build/bench/context_scenes" "$work/sim.csv" -o "$work/scenes.csv" --truth "$work/truth.csv"
confusion() {  # confusion TITLE FLAGS...
  local title=$1
  shift
  "$umbra" -q context "$work/scenes.csv" "$@" -o "$work/ctx.csv"
  echo
  echo "**$title** (rows: truth, columns: Viterbi state, share of the truth's epochs)"
  echo
  echo "| truth | epochs | indoor | intermediate | outdoor |"
  echo "|---|---|---|---|---|"
  awk -F, 'NR==FNR { if (FNR > 1) t[$1 "," $2] = $3; next }
    FNR > 1 { k = $1 "," $3; n[t[k]]++; c[t[k] "," $6]++ }
    END { split("indoor intermediate outdoor", s, " ");
      for (i = 1; i <= 3; i++) { r = s[i]; printf "| %s | %d", r, n[r];
        for (j = 1; j <= 3; j++) printf " | %.1f %%", 100 * c[r "," s[j]] / n[r]; print " |" } }' \
    "$work/truth.csv" "$work/ctx.csv"
}
share() {  # share LABEL FILE FLAGS...
  local label=$1 file=$2
  shift 2
  "$umbra" -q context "$file" "$@" -o "$work/ctx.csv"
  awk -F, -v label="$label" 'FNR > 1 { n++; c[$6]++; num += $4 }
    END { printf "| %s | %d | %.1f | %.1f %% | %.1f %% | %.1f %% |\n", label, n, num / n,
      100 * c["indoor"] / n, 100 * c["intermediate"] / n, 100 * c["outdoor"] / n }' "$work/ctx.csv"
}
{
  echo "# Context-detection evaluation (scripts/context_eval.sh, $(date -u +%Y-%m-%d))"
  echo
  echo "## Simulated scenes"
  echo
  echo "$(($(wc -l <"$work/pts.csv") - 1)) Gothenburg street receivers, 40 min at 1 Hz, 60 s scenes."
  confusion "Every system (GPS, GLONASS, Galileo, BeiDou, QZSS)"
  confusion "GPS + GLONASS (--systems G,R)" --systems G,R
  echo
  echo "## Real logs, read as they are (no orbits)"
  echo
  echo "| log | epochs | mean numSNR25 | indoor | intermediate | outdoor |"
  echo "|---|---|---|---|---|---|"
  a=data/gnss/android
  share "Berlin Potsdamer Platz (u-blox, RINEX, GPS+GLONASS+SBAS), urban canyon" data/gnss/smartloc_berlin/Berlin_Potsdamer_Platz.obs
  share "UCL quad, Galaxy S10, 400 lines, all systems" $a/ucl_london/*first400lines.txt
  for f in ../shared/data/ucl_london_gnsslogger/gnss_log_2020_02_11_08_49_29_samsung_s10.txt; do
    [ -f "$f" ] || continue
    share "UCL quad, Galaxy S10, full log, all systems" "$f"
    share "UCL quad, Galaxy S10, full log, GPS + GLONASS" "$f" --systems G,R
  done
  # The drives: the full logs of ../shared/data when this checkout sits beside it, else the
  # bundled excerpts.
  s=../shared/data/gnss_lib_py_android_gsdc
  pick() { if [ -f "$s/$1" ]; then echo "$s/$1"; else echo "$a/$2"; fi; }
  share "GSDC 2021 Pixel 4 drive, Mountain View" \
    "$(pick gsdc2021_2020-05-14-US-MTV-1_pixel4/Pixel4_GnssLog.txt gsdc2021_pixel4/Pixel4_GnssLog.txt)"
  share "GSDC 2023 Pixel 7 Pro drive, California" \
    "$(pick gsdc2023_2023-09-07-18-59-us-ca_pixel7pro/gnss_log.txt gsdc2023_pixel7pro/gnss_log.txt)"
  share "Pixel 7, Stanford" \
    "$(pick pixel7_2023-11-07_stanford/gnss_log_pixel7.txt pixel7_stanford/gnss_log_pixel7.txt)"
  share "GnssLogger demo, open sky, Mountain View 2016" $a/gnsslogger_demo/pseudoranges_log_2016_06_30_21_26_07.txt
} >"$out"
cat "$out"
