// The snapshot renderer: decodes its PNG and looks at the pixels where a
// known snapshot puts the box, the barrier, the base and the disks.
#include "server/render/renderer.h"

#include <png.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace gran {
namespace {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<unsigned char> rgb;  // top row first
  Rgb at(double x, double y) const {
    const int i = static_cast<int>(std::floor(x)), j = static_cast<int>(std::floor(y));
    if (i < 0 || i >= width || j < 0 || j >= height) return {-1.0f, -1.0f, -1.0f};
    const unsigned char* p = &rgb[(static_cast<size_t>(j) * width + i) * 3];
    return {p[0] / 255.0f, p[1] / 255.0f, p[2] / 255.0f};
  }
};

Image decode(const std::string& png) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, png.data(), png.size())) {
    ADD_FAILURE() << "not a PNG: " << image.message;
    return {};
  }
  image.format = PNG_FORMAT_RGB;
  Image out;
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  out.rgb.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, out.rgb.data(), 0, nullptr)) {
    ADD_FAILURE() << "PNG does not decode: " << image.message;
  }
  return out;
}

// Colours are compared per channel; 0.06 (15 of 255) absorbs rounding and
// the blending of a feathered edge that reaches the sampled pixel centre.
constexpr float kTol = 0.06f;

void expect_colour(const Rgb& got, const Rgb& want, const std::string& where) {
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(got[c], want[c], kTol) << where << ", channel " << c;
  }
}

const Rgb kWhite = {1.0f, 1.0f, 1.0f};

// A 40 cm x 20 cm box with a barrier in the middle and one disk of each
// species on each side, well apart.
Snapshot known_snapshot() {
  Snapshot s;
  s.box_width = 40.0;
  s.box_height = 20.0;
  s.base_z = 0.1;
  s.barriers.push_back({20.0, 6.0, 0.4});
  s.species_names = {"light", "heavy", "third"};
  s.disks = {
      {8.0, 3.0, 1.0, 0},   // light, left
      {14.0, 3.0, 1.0, 1},  // heavy, left
      {28.0, 10.0, 1.0, 1}, // heavy, right, high up
      {34.0, 5.0, 1.0, 2},  // a third species
  };
  return s;
}

TEST(Renderer, EncodesAPngOfTheRequestedSize) {
  const Image img = decode(render_snapshot_png(known_snapshot(), 321, 123));
  EXPECT_EQ(img.width, 321);
  EXPECT_EQ(img.height, 123);
}

TEST(Renderer, PreservesTheAspectRatioAndCentresTheBox) {
  const Snapshot s = known_snapshot();
  // Wide and tall images: the scale is the same along x and z by
  // construction, so check the box fits and is centred in the limiting side.
  for (const auto& [w, h] : {std::pair{800, 600}, std::pair{300, 900}}) {
    const PixelMap m = snapshot_pixel_map(s, w, h);
    const double left = m.x(0.0), right = m.x(s.box_width);
    const double top = m.y(s.box_height), bottom = m.y(m.z_lo);
    EXPECT_GT(left, 1.0);
    EXPECT_LT(right, w - 1.0);
    EXPECT_GT(top, 1.0);
    EXPECT_LT(bottom, h - 1.0);
    EXPECT_NEAR(left, w - right, 1e-9) << w << "x" << h;
    EXPECT_NEAR(top, h - bottom, 1e-9) << w << "x" << h;
  }
}

TEST(Renderer, DrawsDisksOfBothSpeciesBarrierAndBaseWhereTheSnapshotPutsThem) {
  const Snapshot s = known_snapshot();
  const int w = 800, h = 600;
  const Image img = decode(render_snapshot_png(s, w, h));
  const PixelMap m = snapshot_pixel_map(s, w, h);
  ASSERT_GT(m.scale, 15.0);  // disks of radius 1 cm are > 15 px wide

  // Light (species 0): open circle, background inside, outline on its rim.
  const DiskView& light = s.disks[0];
  expect_colour(img.at(m.x(light.x), m.y(light.z)), kWhite, "light disk centre");
  const double rim = light.radius * m.scale - 1.5;  // inside the outline
  expect_colour(img.at(m.x(light.x) + rim, m.y(light.z)), species_colour(0), "light disk rim");
  expect_colour(img.at(m.x(light.x), m.y(light.z) - rim), species_colour(0), "light disk rim");

  // Heavy (species 1): filled black, all the way from centre to near the rim.
  for (int k : {1, 2}) {
    const DiskView& d = s.disks[k];
    const std::string name = "heavy disk " + std::to_string(k);
    expect_colour(img.at(m.x(d.x), m.y(d.z)), species_colour(1), name + " centre");
    expect_colour(img.at(m.x(d.x) + 0.7 * d.radius * m.scale, m.y(d.z)), species_colour(1),
                  name + " inside");
    // Just outside the disk: background again.
    expect_colour(img.at(m.x(d.x) + d.radius * m.scale + 2.0, m.y(d.z)), kWhite,
                  name + " outside");
  }

  // A third species: filled in its own colour, distinct from the first two.
  const DiskView& third = s.disks[3];
  expect_colour(img.at(m.x(third.x), m.y(third.z)), species_colour(2), "third species centre");
  EXPECT_GT(std::abs(species_colour(2)[0] - species_colour(1)[0]) +
                std::abs(species_colour(2)[2] - species_colour(0)[2]),
            0.5);

  // The barrier: its colour along its centre line between base and top,
  // background just above it and beside it.
  const BarrierView& b = s.barriers[0];
  const Rgb barrier = img.at(m.x(b.x), m.y(0.5 * b.height));
  for (double z : {1.0, 3.0, 5.5}) {
    expect_colour(img.at(m.x(b.x), m.y(z)), barrier, "barrier at z=" + std::to_string(z));
  }
  EXPECT_GT(barrier[0], barrier[2] + 0.3) << "the barrier is drawn in its own (red) colour";
  expect_colour(img.at(m.x(b.x), m.y(b.height + 1.0)), kWhite, "above the barrier");
  expect_colour(img.at(m.x(b.x) + 0.5 * b.thickness * m.scale + 3.0, m.y(3.0)), kWhite,
                "beside the barrier");

  // The base: grey below its current height, background above.
  const Rgb base = img.at(m.x(4.0), m.y(s.base_z - 0.3));
  EXPECT_LT(base[0], 0.8f);
  EXPECT_GT(base[0], 0.3f);
  expect_colour(img.at(m.x(4.0), m.y(s.base_z + 0.3)), kWhite, "above the base");

  // The side walls are dark lines at x = 0 and x = W (just outside).
  const Rgb wall = img.at(m.x(0.0) - 0.5, m.y(10.0));
  EXPECT_LT(wall[0], 0.5f);
  EXPECT_LT(img.at(m.x(s.box_width) + 0.5, m.y(10.0))[0], 0.5f);
  // Margins outside the box stay background.
  expect_colour(img.at(2.0, 2.0), kWhite, "margin");
}

// A vibrated bed fills the bottom few percent of the paper's tall boxes: the
// crop to the bed (bed_top()) shows it larger, without a lid that is not there.
TEST(Renderer, CropsToTheBedWithoutDrawingALid) {
  Snapshot s = known_snapshot();
  s.box_height = 200.0;  // ten times the known box: the grains sit near its base
  // The highest grain's top (z 10 + r 1) is above the barrier (6): plus two radii.
  EXPECT_DOUBLE_EQ(bed_top(s), 13.0);
  const int w = 400, h = 200;
  const double top = bed_top(s);
  const PixelMap whole = snapshot_pixel_map(s, w, h);
  const PixelMap cropped = snapshot_pixel_map(s, w, h, false, top);
  EXPECT_GT(cropped.scale, 5.0 * whole.scale);  // 13 + pad cm in view instead of 200 + pad
  const Image img = decode(render_snapshot_png(s, w, h, "", top));
  // The heavy disk on the right, filled, where the cropped map puts it.
  const DiskView& heavy = s.disks[2];
  expect_colour(img.at(cropped.x(heavy.x), cropped.y(heavy.z)), species_colour(1), "heavy disk");
  // No lid: half a pixel above the view's top (where a lid is drawn), background.
  expect_colour(img.at(cropped.x(s.box_width / 2), cropped.y(top) - 0.5), kWhite, "no lid");
  // Uncropped, the lid is drawn.
  const Image full = decode(render_snapshot_png(s, w, h));
  EXPECT_LT(full.at(whole.x(s.box_width / 2), whole.y(s.box_height) - 0.5)[0], 0.5f) << "the lid";
  // fitted_height(): the height at which the cropped view fills the picture,
  // the same margin (3 % of the smaller side) on all four sides, to a pixel.
  const int fit = fitted_height(s, w, top);
  const PixelMap fitted = snapshot_pixel_map(s, w, fit, false, top);
  const double margin = 0.03 * std::min(w, fit);
  EXPECT_NEAR(fitted.x(0.0), margin, 1.0);
  EXPECT_NEAR(fitted.y(top), margin, 1.0);
  EXPECT_NEAR(fit - fitted.y(fitted.z_lo), margin, 1.0);
  EXPECT_LT(fit, w / 2);  // 13 cm of bed in a 40 cm wide box
  // A view_top above the lid is the whole box.
  EXPECT_DOUBLE_EQ(snapshot_pixel_map(s, w, h, false, 500.0).scale, whole.scale);
}

TEST(Renderer, FollowsTheBaseHeight) {
  Snapshot s = known_snapshot();
  const int w = 400, h = 300;
  s.base_z = -0.4;
  const PixelMap lo = snapshot_pixel_map(s, w, h);
  const Image down = decode(render_snapshot_png(s, w, h));
  s.base_z = 0.4;
  const Image up = decode(render_snapshot_png(s, w, h));
  const PixelMap hi = snapshot_pixel_map(s, w, h);
  ASSERT_NEAR(lo.scale, hi.scale, 1e-12);  // same view for both heights
  // Halfway between the two base heights: above the low base, below the high.
  const double y = lo.y(0.0);
  EXPECT_GT(down.at(lo.x(4.0), y)[0], 0.9f);
  EXPECT_LT(up.at(lo.x(4.0), y)[0], 0.8f);
}

TEST(Renderer, AntiAliasesDiskEdges) {
  Snapshot s = known_snapshot();
  const Image img = decode(render_snapshot_png(s, 800, 600));
  const PixelMap m = snapshot_pixel_map(s, 800, 600);
  // Along a radius of the heavy disk, some pixel near the rim is neither
  // black nor white: the edge is blended, not stair-stepped.
  const DiskView& d = s.disks[1];
  bool grey = false;
  for (double t = -2.0; t <= 2.0; t += 1.0) {
    const double x = m.x(d.x) + d.radius * m.scale * std::cos(0.4) + t;
    const double y = m.y(d.z) - d.radius * m.scale * std::sin(0.4);
    const float v = img.at(x, y)[0];
    grey = grey || (v > 0.15f && v < 0.85f);
  }
  EXPECT_TRUE(grey);
}

TEST(Renderer, RejectsSizesOutsideTheAllowedRange) {
  const Snapshot s = known_snapshot();
  for (const auto& [w, h] : {std::pair{0, 10}, std::pair{10, 0}, std::pair{-5, 10},
                             std::pair{4097, 10}, std::pair{10, 5000}}) {
    try {
      render_snapshot_png(s, w, h);
      ADD_FAILURE() << w << "x" << h << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("1..4096"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(render_snapshot_png(s, 1, 1));
  EXPECT_NO_THROW(render_snapshot_png(s, 4096, 8));
}

TEST(Renderer, RendersTheSamePictureFromConcurrentThreads) {
  const Snapshot s = known_snapshot();
  const std::string reference = render_snapshot_png(s, 200, 150);
  std::vector<std::string> results(4);
  std::vector<std::thread> threads;
  for (size_t k = 0; k < results.size(); ++k) {
    threads.emplace_back([&, k] {
      for (int rep = 0; rep < 3; ++rep) results[k] = render_snapshot_png(s, 200, 150);
    });
  }
  for (auto& t : threads) t.join();
  for (const std::string& r : results) EXPECT_EQ(r, reference);
}

TEST(Renderer, DrawsAnEmptyBox) {
  Snapshot s;
  s.box_width = 10.0;
  s.box_height = 5.0;
  const Image img = decode(render_snapshot_png(s, 64, 48));
  EXPECT_EQ(img.width, 64);
  EXPECT_EQ(img.height, 48);
}

// --- Captions -----------------------------------------------------------

/// Rows [y0, y1) hold a pixel darker than `level` (0..255) in every channel.
bool has_ink(const Image& img, int y0, int y1, int level = 128) {
  for (int y = std::max(0, y0); y < std::min(y1, img.height); ++y) {
    for (int x = 0; x < img.width; ++x) {
      const unsigned char* p = &img.rgb[(static_cast<size_t>(y) * img.width + x) * 3];
      if (p[0] < level && p[1] < level && p[2] < level) return true;
    }
  }
  return false;
}

TEST(Caption, NamesTimeCyclePresetAndTheLeftCompartmentPerSpecies) {
  Snapshot s = known_snapshot();
  s.t = 1.5;
  s.cycle = 70.5;
  // known_snapshot(): light and heavy at x = 8 and 14 (left of the barrier
  // at 20), a heavy and a third-species disk at 28 and 34 (right).
  EXPECT_EQ(snapshot_caption(s, "panels4-C"),
            "t = 1.5 s \u00b7 cycle 70.50 \u00b7 panels4-C \u00b7 left: light 1, heavy 1, third 0");
  s.barriers.clear();
  EXPECT_EQ(snapshot_caption(s, ""), "t = 1.5 s \u00b7 cycle 70.50 \u00b7 N: light 1, heavy 2, third 1");
}

TEST(Caption, IsDrawnInTheBandAboveTheBoxWhichMovesDownBelowIt) {
  const Snapshot s = known_snapshot();
  const int w = 800, h = 600;
  const int band = caption_band_height(h);
  EXPECT_EQ(band, 33);  // 5.5 % of 600, rounded
  const Image plain = decode(render_snapshot_png(s, w, h));
  const Image stamped = decode(render_snapshot_png(s, w, h, snapshot_caption(s, "test")));
  // Without a caption the top rows are margin: white. With one, the text.
  EXPECT_FALSE(has_ink(plain, 0, band));
  EXPECT_TRUE(has_ink(stamped, 0, band));
  // The box is fitted below the band (the lid moves down, by half the band
  // when the width limits the scale as here), and the disks sit where the
  // captioned map says.
  const PixelMap m = snapshot_pixel_map(s, w, h, true);
  const PixelMap m0 = snapshot_pixel_map(s, w, h);
  EXPECT_GT(m.y(s.box_height), band);
  EXPECT_GT(m.y(s.box_height), m0.y(s.box_height) + 0.4 * band);
  const DiskView& heavy = s.disks[1];
  expect_colour(stamped.at(m.x(heavy.x), m.y(heavy.z)), species_colour(1), "captioned heavy disk");
  expect_colour(stamped.at(m.x(s.disks[0].x), m.y(s.disks[0].z)), kWhite, "captioned light centre");
  // Another text draws other pixels.
  const Image other = decode(render_snapshot_png(s, w, h, "something else"));
  EXPECT_NE(std::vector<unsigned char>(other.rgb.begin(), other.rgb.begin() + band * w * 3),
            std::vector<unsigned char>(stamped.rgb.begin(), stamped.rgb.begin() + band * w * 3));
}

TEST(Caption, ALineTooLongForThePictureShrinksAndStaysInTheBand) {
  const Snapshot s = known_snapshot();
  const int w = 160, h = 120;
  const int band = caption_band_height(h);  // 16 px: the smallest band
  const std::string longer(400, 'W');
  const Image img = decode(render_snapshot_png(s, w, h, longer));
  EXPECT_TRUE(has_ink(img, 0, band));
  // Nothing of the text below the band: the rows just under it are the
  // view's top margin, white as without a caption.
  const PixelMap m = snapshot_pixel_map(s, w, h, true);
  EXPECT_FALSE(has_ink(img, band, static_cast<int>(m.y(s.box_height)) - 3));
}

TEST(Caption, MalformedUtf8AndEmptyTextDoNotBreakTheRenderer) {
  const Snapshot s = known_snapshot();
  // Truncated and stray continuation bytes read as U+FFFD.
  const Image img = decode(render_snapshot_png(s, 200, 100, std::string("t \xe2\x82 \x80\xff x", 9)));
  EXPECT_EQ(img.width, 200);
  // An empty caption is no caption: the same picture as without.
  EXPECT_EQ(render_snapshot_png(s, 200, 100, ""), render_snapshot_png(s, 200, 100));
}

TEST(Caption, NeedsAPictureTallEnoughForItsBand) {
  const Snapshot s = known_snapshot();
  EXPECT_THROW(render_snapshot_png(s, 200, kMinCaptionedHeight - 1, "x"), std::invalid_argument);
  EXPECT_NO_THROW(render_snapshot_png(s, 200, kMinCaptionedHeight, "x"));
}

}  // namespace
}  // namespace gran
