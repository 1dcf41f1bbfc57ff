#include <cairo.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "core/error.h"
#include "render/stick_render.h"
#include "test_util.h"

namespace psp::render {
namespace {

TEST(StickRender, DrawsSomethingOnEveryPanel) {
  std::mt19937 rng(61);
  const body::Motion m = test::random_motion(rng, 30, 60, body::template_body());
  const std::string path = ::testing::TempDir() + "/stick.png";
  StickRenderParams p;
  p.n_frames = 3;
  p.panel_px = 120;
  render_stick_png(m, path, p);
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  ASSERT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
  EXPECT_EQ(cairo_image_surface_get_width(s), 360);
  EXPECT_EQ(cairo_image_surface_get_height(s), 240);
  // every panel has coloured (non-grey) pixels: the left (blue) and right (red) limbs
  const unsigned char* d = cairo_image_surface_get_data(s);
  const int stride = cairo_image_surface_get_stride(s);
  for (int panel = 0; panel < 6; ++panel) {
    int coloured = 0;
    const int x0 = (panel % 3) * 120, y0 = (panel / 3) * 120;
    for (int y = y0; y < y0 + 120; ++y)
      for (int x = x0; x < x0 + 120; ++x) {
        const unsigned char* px = d + y * stride + 4 * x;  // BGRx
        coloured += std::abs(int(px[0]) - int(px[2])) > 80;
      }
    EXPECT_GT(coloured, 50) << "panel " << panel;
  }
  cairo_surface_destroy(s);
}

// a PNG is written whole or not at all (issue 16: a killed track left a truncated preview)
TEST(StickRender, AFailedWriteLeavesTheOldFileWhole) {
  std::mt19937 rng(62);
  const body::Motion m = test::random_motion(rng, 10, 60, body::template_body());
  const std::string dir = ::testing::TempDir() + "/png_atomic";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/p.png";
  render_stick_png(m, path);
  const auto size = std::filesystem::file_size(path);
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename(), "p.png");  // no temporary left
  std::filesystem::permissions(
      dir, std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
  if (::access((dir + "/x").c_str(), W_OK) != 0 && ::getuid() != 0) {  // root may write anyway
    EXPECT_THROW(render_stick_png(m, path), Error);
    EXPECT_EQ(std::filesystem::file_size(path), size);
  }
  std::filesystem::permissions(dir, std::filesystem::perms::owner_all);
}

TEST(StickRender, EmptyMotionIsAnError) {
  body::Motion m;
  EXPECT_THROW(render_stick_png(m, ::testing::TempDir() + "/x.png"), Error);
}

}  // namespace
}  // namespace psp::render
