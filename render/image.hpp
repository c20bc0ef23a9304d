// An RGBA8 image in memory, rows top-down, and its PNG form (libpng). Shared by the scene
// renderer and the plots; nothing here knows about GL.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace auvtune::render {

struct Rgba {
  std::uint8_t r = 0, g = 0, b = 0, a = 255;
  bool operator==(const Rgba&) const = default;
};

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4, row 0 at the top

  Image() = default;
  Image(int w, int h, Rgba fill = {255, 255, 255, 255});
  Rgba at(int x, int y) const;
  void set(int x, int y, Rgba c);
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
};

// PNG encoding or decoding failed (the message says why).
class PngError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// zlib level 0..9. Level 1 is the figure-making default: the issue measured ~28 ms for 1280x720
// at level 1, several times less than the default 6 for files ~1.3x larger.
std::vector<std::uint8_t> encode_png(const Image& img, int compression_level = 1);
// Writes atomically (temporary file, then rename), so a reader never sees half a PNG.
void write_png(const std::filesystem::path& path, const Image& img, int compression_level = 1);
Image decode_png(const std::vector<std::uint8_t>& bytes);
Image read_png(const std::filesystem::path& path);

// Mean absolute difference per channel (0..255) and the share of pixels differing by more than
// `pixel_tolerance` in any channel: the measures of the golden-image tests.
struct ImageDiff {
  double mean_abs = 0.0;
  double share_over_tolerance = 0.0;
};
ImageDiff compare_images(const Image& a, const Image& b, int pixel_tolerance);

}  // namespace auvtune::render
