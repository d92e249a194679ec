#include "formats/image_io.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "formats/error.h"
#include "formats/random.h"
#include "formats/test_util.h"

namespace bingrasp {
namespace {

using testing_util::TempDir;

TEST(ImageIo, RgbPngRoundTripExact) {
  TempDir dir;
  RandomStream r(1, 0, "png");
  Raster<uint8_t> rgb(17, 9, 3);
  for (auto& v : rgb.data) v = static_cast<uint8_t>(r.UniformInt(0, 255));
  WritePngRgb(dir.File("a.png"), rgb);
  const Raster<uint8_t> back = ReadPngRgb(dir.File("a.png"));
  EXPECT_EQ(back.width, 17);
  EXPECT_EQ(back.height, 9);
  EXPECT_EQ(back.data, rgb.data);
  const Image8 tex = ReadImage8(dir.File("a.png"));
  EXPECT_EQ(tex.data, rgb.data);
  // Only the finished file remains.
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) n += e.is_regular_file();
  EXPECT_EQ(n, 1);
}

TEST(ImageIo, Depth16UsesTheStatedScale) {
  TempDir dir;
  Raster<float> depth(4, 3, 1, 0.0f);
  depth.at(0, 0) = 0.5004f;  // 500.4 mm -> 500
  depth.at(1, 0) = 1.2346f;  // -> 1235
  depth.at(2, 0) = 0.0f;     // invalid stays 0
  depth.at(3, 0) = 100.0f;   // beyond 65.535 m at mm scale: clamped
  WritePngDepth16(dir.File("d.png"), depth, 1000.0);
  const Raster<uint16_t> raw = ReadPng16(dir.File("d.png"));
  EXPECT_EQ(raw.at(0, 0), 500);
  EXPECT_EQ(raw.at(1, 0), 1235);
  EXPECT_EQ(raw.at(2, 0), 0);
  EXPECT_EQ(raw.at(3, 0), 65535);
  const Raster<float> metres = ReadPngDepth16(dir.File("d.png"), 4000.0);  // L515 units
  EXPECT_FLOAT_EQ(metres.at(0, 0), 500 / 4000.0f);
}

TEST(ImageIo, LabelPaletteAndTypeChecks) {
  TempDir dir;
  Raster<uint8_t> label(3, 1, 1, 0);
  label.at(1, 0) = 1;
  label.at(2, 0) = 2;
  WritePngLabel(dir.File("l.png"), label);
  const Raster<uint8_t> rgb = ReadPngRgb(dir.File("l.png"));
  EXPECT_EQ(rgb.at(0, 0, 0) + rgb.at(0, 0, 1) + rgb.at(0, 0, 2), 0);  // background black
  EXPECT_GT(rgb.at(1, 0, 1), 150);                                    // success green
  EXPECT_GT(rgb.at(2, 0, 0), 150);                                    // failure red
  EXPECT_THROW(ReadPngGray8(dir.File("l.png")), InputError);          // colour, not gray
  EXPECT_THROW(ReadPng16(dir.File("l.png")), InputError);
  EXPECT_THROW(ReadPngRgb(dir.File("missing.png")), InputError);
  testing_util::WriteText(dir.File("junk.png"), "not a png");
  EXPECT_THROW(ReadPngRgb(dir.File("junk.png")), InputError);
  EXPECT_THROW(WritePngRgb(dir.File("no/such/dir/x.png"), Raster<uint8_t>(2, 2, 3)), WorkError);
}

}  // namespace
}  // namespace bingrasp
