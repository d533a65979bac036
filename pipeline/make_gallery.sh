#!/usr/bin/env bash
# Regenerates the README's pictures in pipeline/gallery/ from the synthetic galaxy (seed 1, 256).
# Usage: bash pipeline/make_gallery.sh   (after a build; see README)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
bin=$GALAXYVDB_BUILD/src/galaxyvdb
gal=$GALAXYVDB_ROOT/pipeline/gallery
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
mkdir -p "$gal"
"$bin" synth -o "$tmp/g.vdb" --seed 1 --resolution 256 >/dev/null
"$bin" render "$tmp/g.vdb" -o "$tmp/f.exr" --png "$gal/synth_face_on.png" --width 384 --height 384 -q
"$bin" render "$tmp/g.vdb" -o "$tmp/i.exr" --png "$gal/synth_inclined_60.png" --inclination 60 --width 384 --height 384 -q
"$bin" render "$tmp/g.vdb" -o "$tmp/p.exr" --png "$gal/synth_perspective_70.png" --camera perspective \
  --inclination 70 --azimuth 30 --distance 22 --fov 60 --width 384 --height 384 -q
# The GLSL viewer's headless frame (EGL; llvmpipe without a GPU): perspective at 60 degrees, 512^2.
"$bin" view "$tmp/g.vdb" --headless -o "$tmp/v.exr" --png "$gal/view_headless.png" --camera perspective \
  --inclination 60 --width 512 --height 512 -q
echo "wrote $gal/*.png"
# The reconstruction of the bundled M81 photograph (the main job), standard quality.
"$bin" recon --visible "$GALAXYVDB_ROOT/tests/data/m81/m81-vasey.png" -o "$tmp/m81" --quality standard -q
for f in geometry input render difference dust render_60 render_80 render_edge_on observed observed_input closeup; do cp "$tmp/m81/$f.png" "$gal/m81_$f.png"; done
"$bin" render "$tmp/m81/galaxy.vdb" -o "$tmp/m81p.exr" --png "$gal/m81_perspective_65.png" --camera perspective \
  --inclination 65 --azimuth 20 --distance 32 --fov 50 --width 768 --height 512 -q
echo "wrote $gal/m81_*.png"
# Fly-by frames of the synthetic galaxy, graded through the project's OCIO config: frame 2 of an 8-frame
# orbit (perspective, Filmic view) and frame 4 of an 8-frame dome-tour (1024^2 domemaster, tilt 15,
# Standard view), with the dome's alignment overlay.
"$bin" synth -o "$tmp/g256.vdb" --seed 1 --resolution 256 >/dev/null
"$bin" flyby "$tmp/g256.vdb" -o "$tmp/orbit" --path orbit --frames 8 --start 2 --end 2 --camera perspective \
  --width 768 --height 432 -q
"$bin" grade "$tmp/orbit/frame_00002.exr" -o "$tmp/orbit_graded" --view Filmic --auto-exposure -q
cp "$tmp/orbit_graded/frame_00002.png" "$gal/flyby_orbit_filmic.png"
"$bin" flyby "$tmp/g256.vdb" -o "$tmp/dome" --path dome-tour --frames 8 --start 4 --end 4 --camera fisheye \
  --width 1024 --height 1024 --overlay -q
"$bin" grade "$tmp/dome/frame_00004.exr" -o "$tmp/dome_graded" --auto-exposure -q
oiiotool --nosoftwareattrib "$tmp/dome_graded/frame_00004.png" --resize 512x512 -o "$gal/flyby_domemaster.png"
oiiotool --nosoftwareattrib "$tmp/dome/overlay.png" --resize 512x512 -o "$gal/flyby_dome_overlay.png"
echo "wrote $gal/flyby_*.png"

# Blender/Cycles (skipped without Blender): the reconstructed M81 in perspective, rendered by the CPU
# reference, by Cycles with the match material (bounces 0) and with the physical one (8 bounces), and
# a Cycles domemaster (frame 4 of an 8-frame dome-tour, 512^2). CPU and match share one exposure (the
# CPU frame's); physical, 3.4x brighter, gets its own.
if command -v blender >/dev/null || [ -n "${GALAXYVDB_BLENDER:-}" ]; then
  m81=$tmp/m81/galaxy.vdb
  cam=(--camera perspective --inclination 65 --azimuth 20 --distance 32 --fov 50 --width 576 --height 384)
  "$bin" bake "$m81" -o "$tmp/m81b.vdb" -q
  "$bin" render "$tmp/m81b.vdb" -o "$tmp/cpu.exr" "${cam[@]}" -q
  "$bin" blender render "$tmp/m81b.vdb" -o "$tmp/match" "${cam[@]}" --samples 16 -q
  "$bin" blender render "$tmp/m81b.vdb" -o "$tmp/physical" "${cam[@]}" --material physical --samples 64 -q
  cp "$tmp/match/frame_00001.exr" "$tmp/match.exr"
  "$bin" grade "$tmp/cpu.exr" "$tmp/match.exr" -o "$tmp/g_cm" --auto-exposure -q
  "$bin" grade "$tmp/physical/frame_00001.exr" -o "$tmp/g_p" --auto-exposure -q
  cp "$tmp/g_cm/cpu.png" "$gal/m81_cycles_cpu.png"
  cp "$tmp/g_cm/match.png" "$gal/m81_cycles_match.png"
  cp "$tmp/g_p/frame_00001.png" "$gal/m81_cycles_physical.png"
  "$bin" blender render "$tmp/m81b.vdb" -o "$tmp/bdome" --camera fisheye --path dome-tour --frames 8 --start 4 --end 4 \
    --width 512 --height 512 --samples 16 -q
  "$bin" grade "$tmp/bdome/frame_00004.exr" -o "$tmp/g_d" --auto-exposure -q
  cp "$tmp/g_d/frame_00004.png" "$gal/m81_cycles_dome.png"
  echo "wrote $gal/m81_cycles_*.png"
fi
