#pragma once
// Movies from display-referred frame sequences through ffmpeg (Debian package ffmpeg), the one door
// to it. H.264 in MP4, yuv420p (odd sizes padded by one pixel), constant quality (crf 18), tagged
// BT.709. The movie is written to a temporary name and renamed when ffmpeg succeeds.
//
//   if (!galaxy::ffmpegPath().empty())
//       galaxy::encodeMovie({"out/frame_00001.png", "out/frame_00002.png"}, 24.0, "out/fly.mp4");
#include <string>
#include <vector>

namespace galaxy {

/// The ffmpeg executable: $GALAXYVDB_FFMPEG if set, else the first `ffmpeg` on $PATH; empty if none.
std::string ffmpegPath();

/// Encodes `frames` (PNG or TIFF, all the same size, in order) at `fps`. Throws InputError when
/// ffmpeg is missing (naming the package) or the arguments are bad, IoError when ffmpeg fails.
void encodeMovie(const std::vector<std::string>& frames, double fps, const std::string& out);

} // namespace galaxy
