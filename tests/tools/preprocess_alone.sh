#!/usr/bin/env bash
# The pre-processing chain linked alone (galaxy_preprocess_check: galaxy_preprocess and galaxy_base only) gives the
# inclination and PA `galaxyvdb geometry` gives on the same picture.
#   preprocess_alone.sh CHECK GALAXYVDB IMAGE
set -euo pipefail
check=$1 bin=$2 img=$3
alone=$("$check" "$img")
want=$("$bin" geometry "$img" --json | /usr/bin/python3 -c 'import json, sys; g = json.load(sys.stdin); print("inclination %.1f deg, PA %.1f deg" % (g["inclination_deg"], g["position_angle_deg"]))')
echo "alone:     $alone"
echo "geometry:  $want"
case "$alone" in "$want"*) exit 0 ;; *) echo "the pre-processing linked alone disagrees with galaxyvdb geometry"; exit 1 ;; esac
