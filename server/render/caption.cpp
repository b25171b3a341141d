// Glyphs come from FreeType as 8-bit coverage bitmaps (FT_RENDER_MODE_NORMAL,
// anti-aliased) and are blended into the RGB rows with their coverage as
// alpha. One FT_Library and face per thread: FreeType objects must not be
// shared between threads without a lock, and the renderer runs on several.
// The font file is looked up once per process with fontconfig.
#include "server/render/caption.h"

#include <fontconfig/fontconfig.h>
#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>

#include "core/util/format.h"

namespace gran {
namespace {

constexpr std::uint8_t kInk[3] = {38, 38, 46};
constexpr const char* kFontHint =
    "no font for captions: install fonts-dejavu-core (fontconfig found no sans-serif font)";

/// The path of a sans-serif font file, "" when fontconfig has none.
const std::string& font_path() {
  static const std::string path = [] {
    std::string found;
    FcConfig* config = FcInitLoadConfigAndFonts();
    if (config == nullptr) return found;
    FcPattern* pattern = FcNameParse(reinterpret_cast<const FcChar8*>("DejaVu Sans:style=Book"));
    FcConfigSubstitute(config, pattern, FcMatchPattern);
    FcDefaultSubstitute(pattern);
    FcResult result = FcResultNoMatch;
    FcPattern* match = FcFontMatch(config, pattern, &result);
    FcChar8* file = nullptr;
    if (match != nullptr && FcPatternGetString(match, FC_FILE, 0, &file) == FcResultMatch) {
      found = reinterpret_cast<const char*>(file);
    }
    if (match != nullptr) FcPatternDestroy(match);
    FcPatternDestroy(pattern);
    FcConfigDestroy(config);
    return found;
  }();
  return path;
}

/// This thread's FreeType library and face.
class ThreadFont {
 public:
  ThreadFont() = default;
  ~ThreadFont() {
    if (face_ != nullptr) FT_Done_Face(face_);
    if (library_ != nullptr) FT_Done_FreeType(library_);
  }
  ThreadFont(const ThreadFont&) = delete;
  ThreadFont& operator=(const ThreadFont&) = delete;

  FT_Face face() {
    if (face_ != nullptr) return face_;
    const std::string& path = font_path();
    if (path.empty()) throw CaptionUnavailable(kFontHint);
    if (library_ == nullptr && FT_Init_FreeType(&library_) != 0) {
      library_ = nullptr;
      throw CaptionUnavailable("FreeType failed to initialise");
    }
    if (FT_New_Face(library_, path.c_str(), 0, &face_) != 0) {
      face_ = nullptr;
      throw CaptionUnavailable(std::string("FreeType cannot read the font ") + path + "; " +
                               kFontHint);
    }
    return face_;
  }

 private:
  FT_Library library_ = nullptr;
  FT_Face face_ = nullptr;
};

/// Code points of UTF-8 text; a malformed sequence reads as U+FFFD.
std::vector<char32_t> decode_utf8(const std::string& text) {
  std::vector<char32_t> out;
  for (std::size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    const int extra = b < 0x80 ? 0 : (b >> 5) == 0x6 ? 1 : (b >> 4) == 0xE ? 2 : (b >> 3) == 0x1E ? 3 : -1;
    if (extra < 0 || i + extra >= text.size()) {
      out.push_back(0xFFFD);
      ++i;
      continue;
    }
    char32_t cp = extra == 0 ? b : (b & (0x3F >> extra));
    bool ok = true;
    for (int k = 1; k <= extra; ++k) {
      const auto c = static_cast<unsigned char>(text[i + k]);
      if ((c >> 6) != 0x2) ok = false;
      cp = (cp << 6) | (c & 0x3F);
    }
    out.push_back(ok ? cp : 0xFFFD);
    i += ok ? extra + 1 : 1;
  }
  return out;
}

/// Width in pixels of the line at the face's current size.
long line_width(FT_Face face, const std::vector<char32_t>& text) {
  long width = 0;
  for (const char32_t cp : text) {
    if (FT_Load_Char(face, cp, FT_LOAD_DEFAULT) == 0) width += face->glyph->advance.x >> 6;
  }
  return width;
}

}  // namespace

int caption_band_height(int height) {
  return std::clamp(static_cast<int>(std::lround(0.055 * height)), 16, 48);
}

void draw_caption(RgbImage& image, int band, const std::string& text) {
  thread_local ThreadFont font;
  FT_Face face = font.face();
  const std::vector<char32_t> line = decode_utf8(text);
  const int margin = std::max(2, static_cast<int>(0.03 * std::min(image.width, image.height)));
  const long room = std::max(1, image.width - 2 * margin);
  int px = std::max(6, static_cast<int>(std::lround(0.6 * band)));
  FT_Set_Pixel_Sizes(face, 0, static_cast<FT_UInt>(px));
  // Widths scale almost linearly with the size; hinting makes a second or
  // third try necessary now and then.
  for (int tries = 0; tries < 4 && px > 6; ++tries) {
    const long width = line_width(face, line);
    if (width <= room) break;
    px = std::max(6, static_cast<int>(px * static_cast<double>(room) / width));
    FT_Set_Pixel_Sizes(face, 0, static_cast<FT_UInt>(px));
  }
  const long ascender = face->size->metrics.ascender >> 6;
  const long descender = face->size->metrics.descender >> 6;  // negative
  const long baseline = band / 2 + (ascender + descender) / 2;
  long pen = margin;
  for (const char32_t cp : line) {
    if (FT_Load_Char(face, cp, FT_LOAD_RENDER) != 0) continue;
    const FT_GlyphSlot g = face->glyph;
    const FT_Bitmap& bm = g->bitmap;
    for (unsigned row = 0; row < bm.rows; ++row) {
      const long y = baseline - g->bitmap_top + static_cast<long>(row);
      if (y < 0 || y >= std::min(band, image.height)) continue;
      for (unsigned col = 0; col < bm.width; ++col) {
        const long x = pen + g->bitmap_left + static_cast<long>(col);
        if (x < 0 || x >= image.width) continue;
        const unsigned a = bm.buffer[static_cast<long>(row) * bm.pitch + col];
        std::uint8_t* p = &image.rgb[(static_cast<std::size_t>(y) * image.width + x) * 3];
        for (int c = 0; c < 3; ++c) {
          p[c] = static_cast<std::uint8_t>((p[c] * (255 - a) + kInk[c] * a + 127) / 255);
        }
      }
    }
    pen += g->advance.x >> 6;
    if (pen >= image.width) break;
  }
}

std::string snapshot_caption(const Snapshot& snapshot, const std::string& preset) {
  char head[96];
  std::snprintf(head, sizeof head, "t = %s s \u00b7 cycle %.2f", significant(snapshot.t, 6).c_str(),
                snapshot.cycle);
  std::string out = head;
  if (!preset.empty()) out += " \u00b7 " + preset;
  const bool split = !snapshot.barriers.empty();
  const double x_barrier = split ? snapshot.barriers.front().x : 0.0;
  std::vector<long> count(std::max<std::size_t>(snapshot.species_names.size(), 1), 0);
  for (const DiskView& d : snapshot.disks) {
    if (d.species >= count.size()) count.resize(d.species + 1u, 0);
    if (!split || d.x < x_barrier) ++count[d.species];
  }
  out += split ? " \u00b7 left:" : " \u00b7 N:";
  for (std::size_t s = 0; s < count.size(); ++s) {
    const std::string name = s < snapshot.species_names.size() ? snapshot.species_names[s]
                                                              : "species " + std::to_string(s);
    out += (s == 0 ? " " : ", ") + name + " " + std::to_string(count[s]);
  }
  return out;
}

}  // namespace gran
