// Text for the figures: FreeType renders anti-aliased glyphs of one TrueType face, which are
// blended into an Image. A tiny markup gives subscripts ("τ_x", "φ_{d}"), enough for axis labels.
#pragma once

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string_view>

#include "image.hpp"

namespace auvtune::render {

// Debian's fonts-dejavu-core; it has the Greek letters (φ θ ψ τ), the degree sign and U+2212.
inline constexpr const char* kDefaultFontPath = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

// The font file is missing or FreeType cannot read it (the message names the path).
class FontError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A half-open pixel rectangle [x0, x1) x [y0, y1), y down.
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
  bool overlaps(const PixelBox& o) const {
    return !empty() && !o.empty() && x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1;
  }
};

enum class HAlign { kLeft, kCenter, kRight };
// kMiddle centres the digits' height on the anchor (tick labels sit on their tick).
enum class VAlign { kTop, kMiddle, kBaseline, kBottom };

class Font {
 public:
  // Throws FontError naming `path` when the file is missing or not a font FreeType can open.
  explicit Font(const std::filesystem::path& path);
  ~Font();
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;

  // Size of a laid-out string: advance width, and the face's ascender and descender (both
  // positive, px), so that every label of one size gets the same height whatever its letters.
  struct Extent {
    int width_px = 0;
    int ascent_px = 0;
    int descent_px = 0;
    int height_px() const { return ascent_px + descent_px; }
  };
  // `markup` is UTF-8; "_x" or "_{xy}" sets x or xy as a subscript.
  Extent measure(std::string_view markup, double size_px);

  // Draws horizontally with the anchor (x, y) placed as the alignments say; returns the layout
  // box (advance width by ascender + descender), which may reach past the image.
  PixelBox draw(Image& img, std::string_view markup, double size_px, int x, int y, Rgba colour,
                HAlign h = HAlign::kLeft, VAlign v = VAlign::kBaseline);
  // Draws rotated 90 degrees counter-clockwise (reading upwards, as a y-axis label), centred
  // on (cx, cy). Returns the layout box as rotated.
  PixelBox draw_vertical(Image& img, std::string_view markup, double size_px, int cx, int cy,
                         Rgba colour);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace auvtune::render
