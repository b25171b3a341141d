// Geometry of the picture.
//
// World coordinates are cm: x across the box in [0, box_width], z up, the
// base's mean height at z = 0. The view spans x in [0, W] and
// z in [z_lo, H], with z_lo = -pad below the base's mean height so that the
// base's band stays in view while it moves (pad = 4 % of the larger box side,
// extended when |base_z| is larger, e.g. with a large drive amplitude).
// One scale s (pixels per cm) serves both axes, so circles stay circles:
//   s = min((width - 2 m) / W, (height - 2 m) / (H - z_lo)),
// with a margin m of 3 % of the smaller image side (at least 2 px); the box
// is centred in what is left. Pixel coordinates have their origin at the
// bottom left (OpenGL's and OSMesa's default), y up.
//
// Anti-aliasing without multisampling: every edge is a ramp of alpha from 1
// at half a pixel inside to 0 at half a pixel outside, i.e. a linear
// approximation of the pixel's coverage by a straight edge. A disk of pixel
// radius R is an opaque fan out to R - 1/2 and a ring of triangles out to
// R + 1/2 whose outer vertices have alpha 0; an open circle is the same ring
// drawn around an annulus. Shapes are blended with
// (src_alpha, 1 - src_alpha) onto the white background, in drawing order:
// walls and barrier, then the disks, then the base (which hides what is
// below its surface, as the real base does).
#include "server/render/renderer.h"

#include <GL/osmesa.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace gran {
namespace {

constexpr Rgb kBackground = {1.0f, 1.0f, 1.0f};
constexpr Rgb kWall = {0.20f, 0.20f, 0.22f};
constexpr Rgb kBase = {0.55f, 0.57f, 0.60f};
constexpr Rgb kBarrier = {0.69f, 0.23f, 0.18f};

// Species 2 and beyond: distinct, colour-blind-friendly hues (Okabe-Ito).
constexpr Rgb kExtraSpecies[] = {
    {0.90f, 0.62f, 0.00f}, {0.34f, 0.71f, 0.91f}, {0.00f, 0.62f, 0.45f},
    {0.94f, 0.89f, 0.26f}, {0.00f, 0.45f, 0.70f}, {0.84f, 0.37f, 0.00f},
    {0.80f, 0.47f, 0.65f},
};

/// Maps world cm to pixels (see the derivation block).
struct View {
  double scale = 1.0;     // px per cm
  double x0 = 0.0;        // pixel x of world x = 0
  double y0 = 0.0;        // pixel y of world z = 0
  double z_lo = 0.0;      // lowest world z in view
  double top = 0.0;       // highest world z in view: the lid, or below it when cropped
  double px(double x) const { return x0 + scale * x; }
  double py(double z) const { return y0 + scale * z; }
};

View make_view(const Snapshot& s, int width, int height, double view_top) {
  const double w = s.box_width > 0.0 ? s.box_width : 1.0;
  const double box_h = s.box_height > 0.0 ? s.box_height : 1.0;
  const double h = view_top > 0.0 ? std::min(view_top, box_h) : box_h;
  const double pad = std::max(0.04 * std::max(w, h), 1.5 * std::abs(s.base_z));
  const double z_lo = -pad;
  const double margin = std::max(2.0, 0.03 * std::min(width, height));
  const double avail_w = std::max(1.0, width - 2.0 * margin);
  const double avail_h = std::max(1.0, height - 2.0 * margin);
  View v;
  v.scale = std::min(avail_w / w, avail_h / (h - z_lo));
  v.z_lo = z_lo;
  v.top = h;
  v.x0 = 0.5 * (width - v.scale * w);
  v.y0 = 0.5 * (height - v.scale * (h - z_lo)) - v.scale * z_lo;
  return v;
}

void colour(const Rgb& c, float alpha) { glColor4f(c[0], c[1], c[2], alpha); }

/// An axis-aligned rectangle in pixels with feathered edges.
void fill_rect(double x_lo, double y_lo, double x_hi, double y_hi, const Rgb& c) {
  if (x_hi < x_lo) std::swap(x_lo, x_hi);
  if (y_hi < y_lo) std::swap(y_lo, y_hi);
  // A rectangle thinner than a pixel keeps its true coverage as alpha.
  const double cx = 0.5 * (x_lo + x_hi), cy = 0.5 * (y_lo + y_hi);
  const double hw = 0.5 * (x_hi - x_lo), hh = 0.5 * (y_hi - y_lo);
  const float alpha = static_cast<float>(std::min(1.0, 2.0 * hw) * std::min(1.0, 2.0 * hh));
  const double ix = std::max(0.0, hw - 0.5), iy = std::max(0.0, hh - 0.5);
  const double ox = hw + 0.5, oy = hh + 0.5;
  // Inner (opaque) and outer (transparent) corners, counter-clockwise.
  const double in[4][2] = {{cx - ix, cy - iy}, {cx + ix, cy - iy}, {cx + ix, cy + iy},
                           {cx - ix, cy + iy}};
  const double out[4][2] = {{cx - ox, cy - oy}, {cx + ox, cy - oy}, {cx + ox, cy + oy},
                            {cx - ox, cy + oy}};
  glBegin(GL_QUADS);
  colour(c, alpha);
  for (const auto& p : in) glVertex2d(p[0], p[1]);
  glEnd();
  glBegin(GL_TRIANGLE_STRIP);
  for (int k = 0; k <= 4; ++k) {
    colour(c, alpha);
    glVertex2d(in[k % 4][0], in[k % 4][1]);
    colour(c, 0.0f);
    glVertex2d(out[k % 4][0], out[k % 4][1]);
  }
  glEnd();
}

/// Number of polygon sides that keeps a circle of radius r px smooth.
int circle_segments(double r) {
  return std::clamp(static_cast<int>(std::ceil(2.0 * std::numbers::pi * r / 1.5)), 12, 256);
}

/// A ring between radii r_in and r_out (px) whose alpha ramps from a_in to
/// a_out.
void ring(double cx, double cy, double r_in, double r_out, const Rgb& c, float a_in, float a_out,
          int n) {
  glBegin(GL_TRIANGLE_STRIP);
  for (int k = 0; k <= n; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / n;
    const double ux = std::cos(phi), uy = std::sin(phi);
    colour(c, a_in);
    glVertex2d(cx + r_in * ux, cy + r_in * uy);
    colour(c, a_out);
    glVertex2d(cx + r_out * ux, cy + r_out * uy);
  }
  glEnd();
}

/// A filled disk of radius r px with a feathered rim.
void fill_disk(double cx, double cy, double r, const Rgb& c) {
  const int n = circle_segments(r);
  // Below a pixel's radius the disk fades out with its area.
  const float alpha = static_cast<float>(std::min(1.0, 2.0 * r));
  const double r_in = std::max(0.0, r - 0.5);
  if (r_in > 0.0) {
    glBegin(GL_TRIANGLE_FAN);
    colour(c, alpha);
    glVertex2d(cx, cy);
    for (int k = 0; k <= n; ++k) {
      const double phi = 2.0 * std::numbers::pi * k / n;
      glVertex2d(cx + r_in * std::cos(phi), cy + r_in * std::sin(phi));
    }
    glEnd();
  }
  ring(cx, cy, r_in, r + 0.5, c, alpha, 0.0f, n);
}

/// An open circle: background-filled disk inside an outline `line` px wide.
void open_disk(double cx, double cy, double r, double line, const Rgb& c) {
  if (r <= 1.5 * line) {  // too small to show a hole
    fill_disk(cx, cy, r, c);
    return;
  }
  fill_disk(cx, cy, r - line, kBackground);
  const int n = circle_segments(r);
  const double r_hole = r - line;
  ring(cx, cy, r_hole - 0.5, r_hole + 0.5, c, 0.0f, 1.0f, n);
  ring(cx, cy, r_hole + 0.5, r - 0.5, c, 1.0f, 1.0f, n);
  ring(cx, cy, r - 0.5, r + 0.5, c, 1.0f, 0.0f, n);
}

void draw_scene(const Snapshot& s, const View& v) {
  const double w = s.box_width, h = v.top;
  const double wall = std::max(1.5, 0.004 * v.scale * std::max(w, h));  // px
  // Box: side walls from the bottom of the view to the lid, and the lid
  // (not when the view is cropped below it: the walls run out of the picture).
  const bool lid = h >= s.box_height;
  fill_rect(v.px(0.0) - wall, v.py(v.z_lo), v.px(0.0), v.py(h) + (lid ? wall : 0.0), kWall);
  fill_rect(v.px(w), v.py(v.z_lo), v.px(w) + wall, v.py(h) + (lid ? wall : 0.0), kWall);
  if (lid) fill_rect(v.px(0.0) - wall, v.py(h), v.px(w) + wall, v.py(h) + wall, kWall);
  // Barriers: at least two pixels wide so that a zero-thickness wall shows.
  for (const BarrierView& b : s.barriers) {
    const double half = std::max(1.0, 0.5 * v.scale * b.thickness);
    fill_rect(v.px(b.x) - half, v.py(0.0), v.px(b.x) + half, v.py(b.height), kBarrier);
  }
  // Disks.
  for (const DiskView& d : s.disks) {
    const double r = v.scale * d.radius;
    const double cx = v.px(d.x), cy = v.py(d.z);
    if (d.species == 0) {
      open_disk(cx, cy, r, std::clamp(0.2 * r, 1.0, 3.0), species_colour(0));
    } else {
      fill_disk(cx, cy, r, species_colour(d.species));
    }
  }
  // Base: a band from its surface down to the bottom of the view.
  fill_rect(v.px(0.0), v.py(v.z_lo) - 1.0, v.px(w), v.py(s.base_z), kBase);
}

/// One OSMesa context per thread, kept between calls: llvmpipe compiles its
/// shaders per context, which costs more than drawing a picture, so a fresh
/// context per call would be several times slower. A context is only ever
/// current on the thread that owns it, hence no locking.
class ThreadContext {
 public:
  ThreadContext() = default;
  ~ThreadContext() {
    if (ctx_ != nullptr) {
      OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
      OSMesaDestroyContext(ctx_);
    }
  }
  ThreadContext(const ThreadContext&) = delete;
  ThreadContext& operator=(const ThreadContext&) = delete;

  /// Makes the context current on a width x height RGBA buffer.
  void bind(int width, int height) {
    if (ctx_ == nullptr) {
      ctx_ = OSMesaCreateContextExt(OSMESA_RGBA, 0, 0, 0, nullptr);
      if (ctx_ == nullptr) throw std::runtime_error("renderer: OSMesaCreateContextExt failed");
    }
    pixels_.resize(static_cast<size_t>(width) * height * 4);
    if (!OSMesaMakeCurrent(ctx_, pixels_.data(), GL_UNSIGNED_BYTE, width, height)) {
      throw std::runtime_error("renderer: OSMesaMakeCurrent failed for " +
                               std::to_string(width) + "x" + std::to_string(height));
    }
  }
  /// Gives back the memory of an unusually large picture.
  void trim() {
    constexpr size_t kKeepBytes = 1920 * 1080 * 4;
    if (pixels_.size() > kKeepBytes) {
      pixels_.clear();
      pixels_.shrink_to_fit();
      OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
    }
  }
  /// RGBA rows, bottom row first.
  const std::vector<unsigned char>& pixels() const { return pixels_; }

 private:
  std::vector<unsigned char> pixels_;
  OSMesaContext ctx_ = nullptr;
};

/// RGB rows, top row first, from OpenGL's RGBA rows, bottom row first.
RgbImage to_rgb_top_down(const std::vector<unsigned char>& rgba_bottom_up, int width, int height) {
  RgbImage image;
  image.width = width;
  image.height = height;
  image.rgb.resize(static_cast<size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y) {
    const unsigned char* src = &rgba_bottom_up[static_cast<size_t>(height - 1 - y) * width * 4];
    std::uint8_t* dst = &image.rgb[static_cast<size_t>(y) * width * 3];
    for (int x = 0; x < width; ++x) {
      dst[3 * x + 0] = src[4 * x + 0];
      dst[3 * x + 1] = src[4 * x + 1];
      dst[3 * x + 2] = src[4 * x + 2];
    }
  }
  return image;
}

std::string encode_png(const RgbImage& rgb) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(rgb.width);
  image.height = static_cast<png_uint_32>(rgb.height);
  image.format = PNG_FORMAT_RGB;
  image.flags = PNG_IMAGE_FLAG_FAST;
  png_alloc_size_t size = PNG_IMAGE_PNG_SIZE_MAX(image);
  std::string out(size, '\0');
  if (!png_image_write_to_memory(&image, out.data(), &size, 0, rgb.rgb.data(), 0, nullptr)) {
    const std::string why = image.message;
    png_image_free(&image);
    throw std::runtime_error("renderer: libpng failed: " + why);
  }
  out.resize(size);
  return out;
}

/// Rows of the picture the box is fitted into: all but the caption band.
int scene_height(int height, bool captioned) {
  return captioned ? height - caption_band_height(height) : height;
}

}  // namespace

double bed_top(const Snapshot& snapshot) {
  double top = 0.0, radius = 0.0;
  for (const DiskView& d : snapshot.disks) {
    top = std::max(top, d.z + d.radius);
    radius = std::max(radius, d.radius);
  }
  for (const BarrierView& b : snapshot.barriers) top = std::max(top, b.height);
  top += 2.0 * radius;  // room above the highest grain
  return snapshot.box_height > 0.0 ? std::min(top, snapshot.box_height) : top;
}

int fitted_height(const Snapshot& s, int width, double view_top) {
  // make_view's geometry solved for the height: the scale set by the width,
  // the margin 3 % of the smaller side (at least 2 px).
  const double w = s.box_width > 0.0 ? s.box_width : 1.0;
  const double box_h = s.box_height > 0.0 ? s.box_height : 1.0;
  const double h = view_top > 0.0 ? std::min(view_top, box_h) : box_h;
  const double pad = std::max(0.04 * std::max(w, h), 1.5 * std::abs(s.base_z));
  double height = width;
  for (int k = 0; k < 3; ++k) {  // the margin depends on the height: settle it
    const double margin = std::max(2.0, 0.03 * std::min<double>(width, height));
    const double scale = std::max(1.0, width - 2.0 * margin) / w;
    height = scale * (h + pad) + 2.0 * margin;
  }
  return std::clamp(static_cast<int>(std::ceil(height)), 1, kMaxRenderSize);
}

PixelMap snapshot_pixel_map(const Snapshot& snapshot, int width, int height, bool captioned,
                            double view_top) {
  // The scene's rows are the bottom ones in OpenGL's frame, so only its
  // height changes: image y = height - (v.y0 + scale z) as without a band.
  const View v = make_view(snapshot, width, scene_height(height, captioned), view_top);
  PixelMap m;
  m.scale = v.scale;
  m.x0 = v.x0;
  m.y0 = height - v.y0;  // image rows run downwards
  m.z_lo = v.z_lo;
  return m;
}

Rgb species_colour(std::uint16_t species) {
  if (species == 0) return {0.12f, 0.25f, 0.50f};  // light: open, dark blue outline
  if (species == 1) return {0.0f, 0.0f, 0.0f};     // heavy: filled black
  return kExtraSpecies[(species - 2) % std::size(kExtraSpecies)];
}

RgbImage render_snapshot_rgb(const Snapshot& snapshot, int width, int height,
                             const std::string& caption, double view_top) {
  if (width < 1 || width > kMaxRenderSize || height < 1 || height > kMaxRenderSize) {
    throw std::invalid_argument("width and height must be in 1.." +
                                std::to_string(kMaxRenderSize) + " pixels, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  }
  const bool captioned = !caption.empty();
  if (captioned && height < kMinCaptionedHeight) {
    throw std::invalid_argument("a picture with a caption must be at least " +
                                std::to_string(kMinCaptionedHeight) + " pixels high, got " +
                                std::to_string(height));
  }
  thread_local ThreadContext context;
  context.bind(width, height);
  glViewport(0, 0, width, height);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(0.0, width, 0.0, height, -1.0, 1.0);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  glDisable(GL_DEPTH_TEST);
  glShadeModel(GL_SMOOTH);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glClearColor(kBackground[0], kBackground[1], kBackground[2], 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  draw_scene(snapshot, make_view(snapshot, width, scene_height(height, captioned), view_top));
  glFinish();
  if (const GLenum err = glGetError(); err != GL_NO_ERROR) {
    throw std::runtime_error("renderer: OpenGL error " + std::to_string(err));
  }
  RgbImage image = to_rgb_top_down(context.pixels(), width, height);
  context.trim();
  if (captioned) {
    // The scene is fitted below the band; clearing it also takes away the
    // half-pixel feather of the lid that may reach across.
    const int band = caption_band_height(height);
    std::fill(image.rgb.begin(), image.rgb.begin() + static_cast<std::ptrdiff_t>(band) * width * 3,
              std::uint8_t{255});
    draw_caption(image, band, caption);
  }
  return image;
}

std::string render_snapshot_png(const Snapshot& snapshot, int width, int height,
                                const std::string& caption, double view_top) {
  return encode_png(render_snapshot_rgb(snapshot, width, height, caption, view_top));
}

}  // namespace gran

// gcc says __SANITIZE_ADDRESS__, clang __has_feature(address_sanitizer).
#if defined(__SANITIZE_ADDRESS__)
#define GRAN_RENDERER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GRAN_RENDERER_ASAN 1
#endif
#endif

#if defined(GRAN_RENDERER_ASAN)
// Mesa's OSMesa keeps a little bookkeeping per context after
// OSMesaDestroyContext (about 170 bytes, measured with renderer_test under
// ASan), and llvmpipe keeps its compiled shaders. Neither grows with the
// number of pictures: contexts live as long as their thread. fontconfig keeps
// its font cache for the life of the process (captions look the font up once). LeakSanitizer
// reads this hook from any executable that links the renderer.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libOSMesa.so\nleak:libLLVM\nleak:libgallium\nleak:libfontconfig\n";
}
#endif
