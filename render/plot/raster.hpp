// Anti-aliased drawing into an Image, on the CPU. Coordinates are continuous pixels: pixel
// (i, j) covers [i, i+1) x [j, j+1), so its centre is (i + 0.5, j + 0.5).
#pragma once

#include <span>
#include <vector>

#include "image.hpp"
#include "plot/font.hpp"

namespace auvtune::render {

struct PointPx {
  double x = 0.0, y = 0.0;
};

// Blends `c` over pixel (x, y) with the given coverage (0..1); outside the image it does nothing.
void blend(Image& img, int x, int y, Rgba c, float coverage);
void fill_rect(Image& img, const PixelBox& box, Rgba c);

// The coverage of one curve (or one set of same-coloured lines), gathered before it is blended
// once. Taking the maximum coverage per pixel, rather than blending every segment as it comes,
// keeps joints and the many overlapping segments of a dense curve from darkening its edges,
// and leaves every pixel the curve fully covers in exactly its colour.
class CoverageMask {
 public:
  CoverageMask(int width_px, int height_px);

  // Nothing is drawn outside `clip` (the whole image by default).
  void set_clip(const PixelBox& clip);
  // A line of the given width with round caps (a capsule). Coverage of a pixel is estimated
  // from the distance d of its centre to the segment as clamp(width/2 + 0.5 - d, 0, 1).
  void line(PointPx a, PointPx b, double width_px);
  void polyline(std::span<const PointPx> pts, double width_px);
  // Dashes of `on_px` with gaps of `off_px`, measured along the polyline; `phase_px` carries
  // the pattern over from one call to the next so that a curve with gaps stays in step.
  void dashed_polyline(std::span<const PointPx> pts, double width_px, double on_px, double off_px,
                       double& phase_px);
  // Blends the gathered coverage in `c` into `img` and clears the mask.
  void composite(Image& img, Rgba c);

 private:
  int width_px_, height_px_;
  std::vector<float> coverage_;
  PixelBox clip_;
  PixelBox dirty_;  // bounding box of what was touched since the last composite
};

}  // namespace auvtune::render
