#include "plot/font.hpp"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <cmath>
#include <cstdint>
#include <string>
#include <system_error>
#include <unordered_map>
#include <vector>

#include "plot/raster.hpp"

namespace auvtune::render {

namespace {

// Subscripts as typeset by TeX, roughly: 70 % size, baseline lowered by a fifth of the size.
constexpr double kSubscriptScale = 0.7;
constexpr double kSubscriptDrop = 0.22;

struct Glyph {
  int left = 0, top = 0, width = 0, rows = 0;
  long advance_26_6 = 0;
  FT_UInt index = 0;
  std::vector<std::uint8_t> coverage;  // rows x width, 0..255
};

struct Placed {
  const Glyph* glyph;
  int pen_x;    // origin of the glyph from the left of the layout, px
  int drop_px;  // baseline offset downwards (subscripts)
};

struct Layout {
  std::vector<Placed> glyphs;
  Font::Extent extent;
  int digit_height_px = 0;  // height of "0" at the main size, to centre numbers on a tick
};

// UTF-8 to code points; a malformed byte becomes U+FFFD rather than an exception, since labels
// come from run names that a user typed.
std::u32string decode_utf8(std::string_view s) {
  std::u32string out;
  std::size_t i = 0;
  while (i < s.size()) {
    const auto b = static_cast<unsigned char>(s[i]);
    // Continuation bytes after the lead byte: 0 for ASCII, -1 for a byte that cannot lead.
    const int n = b < 0x80           ? 0
                  : (b >> 5) == 0x6  ? 1
                  : (b >> 4) == 0xe  ? 2
                  : (b >> 3) == 0x1e ? 3
                                     : -1;
    char32_t cp = n <= 0 ? b : b & (0x3f >> n);
    bool ok = n >= 0 && i + n < s.size();
    for (int k = 1; ok && k <= n; ++k) {
      const auto c = static_cast<unsigned char>(s[i + k]);
      ok = (c >> 6) == 0x2;
      cp = (cp << 6) | (c & 0x3f);
    }
    out.push_back(ok ? cp : U'\uFFFD');
    i += ok ? n + 1 : 1;
  }
  return out;
}

struct Run {
  char32_t cp;
  bool subscript;
};

// "_x" and "_{xy}" mark subscripts; everything else is literal.
std::vector<Run> parse_markup(std::string_view markup) {
  const std::u32string cps = decode_utf8(markup);
  std::vector<Run> runs;
  for (std::size_t i = 0; i < cps.size(); ++i) {
    if (cps[i] == U'_' && i + 1 < cps.size()) {
      if (cps[i + 1] == U'{') {
        std::size_t j = i + 2;
        for (; j < cps.size() && cps[j] != U'}'; ++j) runs.push_back({cps[j], true});
        i = j;  // at the closing brace (or the end)
      } else {
        runs.push_back({cps[++i], true});
      }
      continue;
    }
    runs.push_back({cps[i], false});
  }
  return runs;
}

}  // namespace

struct Font::Impl {
  FT_Library library = nullptr;
  FT_Face face = nullptr;
  long size_26_6 = -1;  // size the face is set to now
  std::unordered_map<std::uint64_t, Glyph> glyphs;

  ~Impl() {
    if (face) FT_Done_Face(face);
    if (library) FT_Done_FreeType(library);
  }

  void set_size(long size_26_6_wanted) {
    if (size_26_6_wanted == size_26_6) return;
    if (FT_Set_Char_Size(face, 0, size_26_6_wanted, 72, 72) != 0)
      throw FontError("cannot set font size " + std::to_string(size_26_6_wanted / 64.0) + " px");
    size_26_6 = size_26_6_wanted;
  }

  const Glyph& glyph(char32_t cp, long size) {
    const std::uint64_t key = (std::uint64_t(size) << 32) | cp;
    if (auto it = glyphs.find(key); it != glyphs.end()) return it->second;
    set_size(size);
    Glyph g;
    g.index = FT_Get_Char_Index(face, cp);  // 0 (the .notdef box) when the face lacks it
    if (FT_Load_Glyph(face, g.index, FT_LOAD_DEFAULT) == 0 &&
        FT_Render_Glyph(face->glyph, FT_RENDER_MODE_NORMAL) == 0) {
      const FT_Bitmap& bm = face->glyph->bitmap;
      g.left = face->glyph->bitmap_left;
      g.top = face->glyph->bitmap_top;
      g.width = static_cast<int>(bm.width);
      g.rows = static_cast<int>(bm.rows);
      g.advance_26_6 = face->glyph->advance.x;
      g.coverage.resize(static_cast<std::size_t>(g.width) * g.rows);
      for (int r = 0; r < g.rows; ++r)
        for (int c = 0; c < g.width; ++c)
          g.coverage[static_cast<std::size_t>(r) * g.width + c] = bm.buffer[r * bm.pitch + c];
    }
    return glyphs.emplace(key, std::move(g)).first->second;
  }

  // Ascender and descender of the face at a size, rounded to whole pixels by the hinter.
  std::pair<int, int> vertical_metrics(long size) {
    set_size(size);
    return {static_cast<int>(face->size->metrics.ascender >> 6),
            static_cast<int>(-(face->size->metrics.descender >> 6))};
  }

  long kerning_26_6(FT_UInt left, FT_UInt right, double size_px) {
    if (!FT_HAS_KERNING(face) || left == 0 || right == 0) return 0;
    FT_Vector k{};
    if (FT_Get_Kerning(face, left, right, FT_KERNING_UNSCALED, &k) != 0) return 0;
    return std::lround(k.x * size_px * 64.0 / face->units_per_EM);
  }

  Layout layout(std::string_view markup, double size_px) {
    const long main_size = std::max(64L, std::lround(size_px * 64.0));
    const long sub_size = std::max(64L, std::lround(size_px * kSubscriptScale * 64.0));
    const int drop = static_cast<int>(std::lround(size_px * kSubscriptDrop));
    Layout out;
    long pen = 0;  // 26.6
    const Glyph* prev = nullptr;
    bool prev_sub = false;
    bool any_sub = false;
    for (const Run& r : parse_markup(markup)) {
      const Glyph& g = glyph(r.cp, r.subscript ? sub_size : main_size);
      if (prev && prev_sub == r.subscript)
        pen += kerning_26_6(prev->index, g.index, r.subscript ? sub_size / 64.0 : size_px);
      out.glyphs.push_back({&g, static_cast<int>((pen + 32) >> 6), r.subscript ? drop : 0});
      pen += g.advance_26_6;
      prev = &g;
      prev_sub = r.subscript;
      any_sub = any_sub || r.subscript;
    }
    const auto [ascent, descent] = vertical_metrics(main_size);
    out.extent.width_px = static_cast<int>((pen + 32) >> 6);
    out.extent.ascent_px = ascent;
    out.extent.descent_px = descent;
    if (any_sub)
      out.extent.descent_px = std::max(descent, drop + vertical_metrics(sub_size).second);
    out.digit_height_px = glyph(U'0', main_size).top;
    return out;
  }
};

Font::Font(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw FontError("font file not found: " + path.string() +
                    " (Debian: apt-get install fonts-dejavu-core, or set PlotStyle::font_path)");
  if (FT_Init_FreeType(&impl_->library) != 0) throw FontError("FreeType failed to initialise");
  if (FT_New_Face(impl_->library, path.c_str(), 0, &impl_->face) != 0)
    throw FontError("FreeType cannot read the font file " + path.string());
  if (!FT_IS_SCALABLE(impl_->face)) throw FontError("not a scalable font: " + path.string());
}

Font::~Font() = default;

Font::Extent Font::measure(std::string_view markup, double size_px) {
  return impl_->layout(markup, size_px).extent;
}

namespace {

// Blends every glyph of `lay`, with text-space pixel (u, v) (u along the baseline from the
// left of the layout, v down from its top) sent to the image by `to_image`.
template <class ToImage>
void blit(Image& img, const Layout& lay, Rgba colour, ToImage to_image) {
  for (const Placed& p : lay.glyphs) {
    const Glyph& g = *p.glyph;
    const int u0 = p.pen_x + g.left;
    const int v0 = lay.extent.ascent_px + p.drop_px - g.top;
    for (int r = 0; r < g.rows; ++r) {
      for (int c = 0; c < g.width; ++c) {
        const std::uint8_t a = g.coverage[static_cast<std::size_t>(r) * g.width + c];
        if (a == 0) continue;
        const auto [x, y] = to_image(u0 + c, v0 + r);
        blend(img, x, y, colour, a / 255.0f);
      }
    }
  }
}

}  // namespace

PixelBox Font::draw(Image& img, std::string_view markup, double size_px, int x, int y, Rgba colour,
                    HAlign h, VAlign v) {
  const Layout lay = impl_->layout(markup, size_px);
  const Extent& e = lay.extent;
  const int left = h == HAlign::kLeft     ? x
                   : h == HAlign::kCenter ? x - e.width_px / 2
                                          : x - e.width_px;
  const int baseline = v == VAlign::kBaseline ? y
                       : v == VAlign::kTop    ? y + e.ascent_px
                       : v == VAlign::kBottom ? y - e.descent_px
                                              : y + (lay.digit_height_px + 1) / 2;
  const int top = baseline - e.ascent_px;
  blit(img, lay, colour, [&](int u, int w) { return std::pair{left + u, top + w}; });
  return {left, top, left + e.width_px, top + e.height_px()};
}

PixelBox Font::draw_vertical(Image& img, std::string_view markup, double size_px, int cx, int cy,
                             Rgba colour) {
  const Layout lay = impl_->layout(markup, size_px);
  const Extent& e = lay.extent;
  // Counter-clockwise: the baseline runs up the image, the tops of the letters face left.
  const int x0 = cx - e.height_px() / 2;
  const int y0 = cy - e.width_px / 2;
  blit(img, lay, colour, [&](int u, int w) { return std::pair{x0 + w, y0 + e.width_px - 1 - u}; });
  return {x0, y0, x0 + e.height_px(), y0 + e.width_px};
}

}  // namespace auvtune::render
