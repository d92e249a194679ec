#include "formats/image_io.h"

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "formats/atomic_file.h"
#include "formats/error.h"
#include "formats/labels.h"

namespace fs = std::filesystem;

namespace bingrasp {

namespace {

void CheckRaster(const std::string& path, int w, int h, int c, size_t n, int want_c) {
  if (w <= 0 || h <= 0) throw WorkError(path + ": cannot write an empty image");
  if (c != want_c || n != static_cast<size_t>(w) * h * c) {
    throw WorkError(path + ": image has " + std::to_string(c) + " channel(s) and " +
                    std::to_string(n) + " values; expected " + std::to_string(want_c) +
                    " channel(s) of " + std::to_string(w) + "x" + std::to_string(h));
  }
}

// Encodes an image in memory (".png" or ".tiff") and writes it atomically.
void WriteMat(const std::string& path, const cv::Mat& mat, const std::string& suffix = ".png") {
  std::vector<uint8_t> bytes;
  bool ok = false;
  try {
    ok = suffix == ".png" ? cv::imencode(suffix, mat, bytes, {cv::IMWRITE_PNG_COMPRESSION, 3})
                          : cv::imencode(suffix, mat, bytes);
  } catch (const cv::Exception& e) {
    ok = false;
  }
  if (!ok) throw WorkError(path + ": cannot encode the image as " + suffix.substr(1));
  WriteFileAtomic(path, bytes.data(), bytes.size());
}

// Turbo colour map polynomial approximation (Mikhailov 2019), t in [0, 1] -> RGB [0, 255].
cv::Vec3b Turbo(double t) {
  t = std::clamp(t, 0.0, 1.0);
  const double r =
      0.13572138 +
      t * (4.61539260 +
           t * (-42.66032258 + t * (132.13108234 + t * (-152.94239396 + t * 59.28637943))));
  const double g =
      0.09140261 +
      t * (2.19418839 + t * (4.84296658 + t * (-14.18503333 + t * (4.27729857 + t * 2.82956604))));
  const double b =
      0.10667330 +
      t * (12.64194608 +
           t * (-60.58204836 + t * (110.36276771 + t * (-89.90310912 + t * 27.34824973))));
  auto to8 = [](double x) {
    return static_cast<uint8_t>(std::lround(std::clamp(x, 0.0, 1.0) * 255));
  };
  return cv::Vec3b(to8(b), to8(g), to8(r));  // BGR for OpenCV
}

cv::Vec3b InstanceColour(uint16_t id) {
  if (id == 0) return cv::Vec3b(0, 0, 0);
  // Golden-ratio hue steps keep neighbouring ids apart.
  const double h = std::fmod(id * 0.618033988749895, 1.0);
  const double s = 0.65 + 0.35 * ((id * 7919) % 3) / 2.0;
  const double v = 0.95;
  const double hh = h * 6;
  const int i = static_cast<int>(hh) % 6;
  const double f = hh - std::floor(hh);
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r, g, b;
  switch (i) {
    case 0:
      r = v;
      g = t;
      b = p;
      break;
    case 1:
      r = q;
      g = v;
      b = p;
      break;
    case 2:
      r = p;
      g = v;
      b = t;
      break;
    case 3:
      r = p;
      g = q;
      b = v;
      break;
    case 4:
      r = t;
      g = p;
      b = v;
      break;
    default:
      r = v;
      g = p;
      b = q;
      break;
  }
  return cv::Vec3b(static_cast<uint8_t>(b * 255), static_cast<uint8_t>(g * 255),
                   static_cast<uint8_t>(r * 255));
}

cv::Vec3b LabelColour(uint8_t label) {
  switch (label) {
    case kLabelBackground:
      return cv::Vec3b(0, 0, 0);
    case kLabelSuccess:
      return cv::Vec3b(0, 200, 0);
    case kLabelFailure:
      return cv::Vec3b(0, 0, 220);
    case kLabelIgnore:
      return cv::Vec3b(128, 128, 128);
    default:
      return cv::Vec3b(255, 0, 255);  // not a class: magenta stands out
  }
}

// libpng and libjpeg print their own complaints ("libpng error: Read Error") to stderr
// before OpenCV returns an empty image. The cheap structural checks below catch truncated
// and bit-flipped files first (PNG: every chunk inside the file with a matching CRC, up to
// IEND; JPEG: SOI ... EOI), so the user reads one message, ours.
void CheckImageBytes(const std::vector<uint8_t>& b, const std::string& context) {
  static const uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  auto be32 = [&](size_t i) {
    return (uint32_t(b[i]) << 24) | (uint32_t(b[i + 1]) << 16) | (uint32_t(b[i + 2]) << 8) |
           uint32_t(b[i + 3]);
  };
  if (b.size() >= 8 && std::memcmp(b.data(), kPng, 8) == 0) {
    // The header first: its size decides what OpenCV allocates (it decodes at most 2^30 pixels).
    if (b.size() >= 8 + 8 + 13 && std::memcmp(b.data() + 12, "IHDR", 4) == 0) {
      const uint64_t w = be32(16), h = be32(20);
      if (w == 0 || h == 0 || w * h > (uint64_t{1} << 30)) {
        throw InputError(context + ": PNG header declares " + std::to_string(w) + "x" +
                         std::to_string(h) + " pixels (expected 1 to 2^30 pixels)");
      }
    }
    size_t pos = 8;
    while (true) {
      if (pos + 12 > b.size()) throw InputError(context + ": truncated PNG (no IEND chunk)");
      const uint32_t len = be32(pos);
      if (len > b.size() - pos - 12) throw InputError(context + ": truncated PNG chunk");
      const uint32_t crc = static_cast<uint32_t>(crc32(0L, b.data() + pos + 4, len + 4));
      if (crc != be32(pos + 8 + len)) {
        throw InputError(context + ": corrupt PNG (CRC mismatch in a '" +
                         std::string(reinterpret_cast<const char*>(b.data() + pos + 4), 4) +
                         "' chunk)");
      }
      if (std::memcmp(b.data() + pos + 4, "IEND", 4) == 0) return;
      pos += 12 + len;
    }
  }
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) {
    size_t end = b.size();
    while (end > 2 && b[end - 1] == 0) --end;  // some writers pad
    if (end < 4 || b[end - 2] != 0xFF || b[end - 1] != 0xD9) {
      throw InputError(context + ": truncated JPEG (no end-of-image marker)");
    }
    return;
  }
  if (b.size() >= 3 && b[0] == 'P' && b[1] == '5' && std::isspace(b[2])) {
    // Binary PGM: "P5", width, height, maxval (comments allowed), one whitespace, samples.
    size_t pos = 2;
    long long field[3] = {0, 0, 0};
    for (long long& f : field) {
      while (pos < b.size() && (std::isspace(b[pos]) || b[pos] == '#')) {
        if (b[pos] == '#') {
          while (pos < b.size() && b[pos] != '\n') ++pos;
        } else {
          ++pos;
        }
      }
      const size_t start = pos;
      while (pos < b.size() && std::isdigit(b[pos]) && pos - start < 9)
        f = f * 10 + (b[pos++] - '0');
      if (pos == start || f <= 0) throw InputError(context + ": malformed PGM header");
    }
    if (field[2] > 65535) throw InputError(context + ": malformed PGM header (maxval)");
    const size_t need =
        static_cast<size_t>(field[0]) * static_cast<size_t>(field[1]) * (field[2] > 255 ? 2 : 1);
    if (pos >= b.size() || b.size() - pos - 1 < need) {
      throw InputError(context + ": truncated PGM (" + std::to_string(field[0]) + "x" +
                       std::to_string(field[1]) + " samples expected)");
    }
    return;
  }
  throw InputError(context + ": not a PNG, JPEG or binary PGM image");
}

void QuietOpenCv() {
  static const bool done = [] {
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    return true;
  }();
  (void)done;
}

cv::Mat DecodeChecked(const std::vector<uint8_t>& bytes, int flags, const std::string& context) {
  CheckImageBytes(bytes, context);
  QuietOpenCv();
  cv::Mat m;
  try {
    m = cv::imdecode(bytes, flags);
  } catch (const cv::Exception&) {
  }
  if (m.empty()) throw InputError(context + ": cannot decode image (not a PNG/JPEG, or corrupt)");
  return m;
}

cv::Mat ReadAny(const std::string& path, int flags) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) throw InputError(path + ": image file not found");
  if (fs::is_directory(st)) throw InputError(path + ": is a directory, not an image file");
  if (!fs::is_regular_file(st)) throw InputError(path + ": is not a regular file, not an image");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read the image file: " + std::strerror(errno));
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path + ": read error");
  return DecodeChecked(bytes, flags, path);
}

}  // namespace

void WritePngRgb(const std::string& path, const Raster<uint8_t>& rgb) {
  CheckRaster(path, rgb.width, rgb.height, rgb.channels, rgb.data.size(), 3);
  cv::Mat m(rgb.height, rgb.width, CV_8UC3, const_cast<uint8_t*>(rgb.data.data()));
  cv::Mat bgr;
  cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  WriteMat(path, bgr);
}

void WritePngGray8(const std::string& path, const Raster<uint8_t>& gray) {
  CheckRaster(path, gray.width, gray.height, gray.channels, gray.data.size(), 1);
  WriteMat(path, cv::Mat(gray.height, gray.width, CV_8UC1, const_cast<uint8_t*>(gray.data.data())));
}

void WritePng16(const std::string& path, const Raster<uint16_t>& values) {
  CheckRaster(path, values.width, values.height, values.channels, values.data.size(), 1);
  WriteMat(path, cv::Mat(values.height, values.width, CV_16UC1,
                         const_cast<uint16_t*>(values.data.data())));
}

void WriteTiffFloat(const std::string& path, const Raster<float>& values) {
  CheckRaster(path, values.width, values.height, values.channels, values.data.size(), 1);
  WriteMat(path,
           cv::Mat(values.height, values.width, CV_32FC1, const_cast<float*>(values.data.data())),
           ".tiff");
}

void WritePngDepth16(const std::string& path, const Raster<float>& depth_m, double depth_scale) {
  CheckRaster(path, depth_m.width, depth_m.height, depth_m.channels, depth_m.data.size(), 1);
  if (!(depth_scale > 0)) throw WorkError(path + ": depth scale must be positive");
  cv::Mat m(depth_m.height, depth_m.width, CV_16UC1);
  for (int v = 0; v < depth_m.height; ++v) {
    for (int u = 0; u < depth_m.width; ++u) {
      const double d = depth_m.at(u, v);
      const double s = std::isfinite(d) && d > 0 ? std::round(d * depth_scale) : 0.0;
      m.at<uint16_t>(v, u) = static_cast<uint16_t>(std::clamp(s, 0.0, 65535.0));
    }
  }
  WriteMat(path, m);
}

void WritePngDepthPreview(const std::string& path, const Raster<float>& depth_m, double near_m,
                          double far_m) {
  CheckRaster(path, depth_m.width, depth_m.height, depth_m.channels, depth_m.data.size(), 1);
  cv::Mat m(depth_m.height, depth_m.width, CV_8UC3);
  const double span = far_m > near_m ? far_m - near_m : 1.0;
  for (int v = 0; v < depth_m.height; ++v) {
    for (int u = 0; u < depth_m.width; ++u) {
      const double d = depth_m.at(u, v);
      m.at<cv::Vec3b>(v, u) =
          std::isfinite(d) && d > 0 ? Turbo((d - near_m) / span) : cv::Vec3b(0, 0, 0);
    }
  }
  WriteMat(path, m);
}

void WritePngLabel(const std::string& path, const Raster<uint8_t>& label) {
  CheckRaster(path, label.width, label.height, label.channels, label.data.size(), 1);
  cv::Mat m(label.height, label.width, CV_8UC3);
  for (int v = 0; v < label.height; ++v) {
    for (int u = 0; u < label.width; ++u) m.at<cv::Vec3b>(v, u) = LabelColour(label.at(u, v));
  }
  WriteMat(path, m);
}

void WritePngInstance(const std::string& path, const Raster<uint16_t>& instance) {
  CheckRaster(path, instance.width, instance.height, instance.channels, instance.data.size(), 1);
  cv::Mat m(instance.height, instance.width, CV_8UC3);
  for (int v = 0; v < instance.height; ++v) {
    for (int u = 0; u < instance.width; ++u)
      m.at<cv::Vec3b>(v, u) = InstanceColour(instance.at(u, v));
  }
  WriteMat(path, m);
}

void WritePngOverlay(const std::string& path, const Raster<uint8_t>& rgb,
                     const Raster<uint8_t>& label, double alpha) {
  CheckRaster(path, rgb.width, rgb.height, rgb.channels, rgb.data.size(), 3);
  CheckRaster(path, label.width, label.height, label.channels, label.data.size(), 1);
  if (rgb.width != label.width || rgb.height != label.height) {
    throw WorkError(path + ": overlay label and RGB sizes differ");
  }
  cv::Mat m(rgb.height, rgb.width, CV_8UC3);
  for (int v = 0; v < rgb.height; ++v) {
    for (int u = 0; u < rgb.width; ++u) {
      double c[3] = {double(rgb.at(u, v, 0)), double(rgb.at(u, v, 1)), double(rgb.at(u, v, 2))};
      const uint8_t l = label.at(u, v);
      if (l == kLabelSuccess || l == kLabelFailure) {
        const double over[3] = {l == kLabelFailure ? 255.0 : 0.0, l == kLabelSuccess ? 255.0 : 0.0,
                                0.0};
        for (int k = 0; k < 3; ++k) c[k] = (1 - alpha) * c[k] + alpha * over[k];
      }
      m.at<cv::Vec3b>(v, u) = cv::Vec3b(static_cast<uint8_t>(std::lround(c[2])),
                                        static_cast<uint8_t>(std::lround(c[1])),
                                        static_cast<uint8_t>(std::lround(c[0])));
    }
  }
  WriteMat(path, m);
}

Raster<uint8_t> ReadPngRgb(const std::string& path) {
  cv::Mat m = ReadAny(path, cv::IMREAD_COLOR);
  cv::Mat rgb;
  cv::cvtColor(m, rgb, cv::COLOR_BGR2RGB);
  Raster<uint8_t> out(rgb.cols, rgb.rows, 3);
  for (int v = 0; v < rgb.rows; ++v) {
    std::memcpy(&out.at(0, v), rgb.ptr<uint8_t>(v), static_cast<size_t>(rgb.cols) * 3);
  }
  return out;
}

Raster<uint8_t> ReadPngGray8(const std::string& path) {
  cv::Mat m = ReadAny(path, cv::IMREAD_UNCHANGED);
  if (m.type() != CV_8UC1) {
    throw InputError(path + ": expected an 8-bit single-channel image, got " +
                     std::to_string(m.channels()) + " channel(s) of " +
                     (m.depth() == CV_16U ? "16" : "8") + " bits");
  }
  Raster<uint8_t> out(m.cols, m.rows, 1);
  for (int v = 0; v < m.rows; ++v) std::memcpy(&out.at(0, v), m.ptr<uint8_t>(v), m.cols);
  return out;
}

Raster<uint16_t> ReadPng16(const std::string& path) {
  cv::Mat m = ReadAny(path, cv::IMREAD_UNCHANGED);
  if (m.type() != CV_16UC1) {
    throw InputError(path + ": expected a 16-bit single-channel image, got " +
                     std::to_string(m.channels()) + " channel(s) of " +
                     (m.depth() == CV_16U ? "16" : "8") + " bits");
  }
  Raster<uint16_t> out(m.cols, m.rows, 1);
  for (int v = 0; v < m.rows; ++v) {
    std::memcpy(&out.at(0, v), m.ptr<uint16_t>(v), static_cast<size_t>(m.cols) * 2);
  }
  return out;
}

Raster<float> ReadPngDepth16(const std::string& path, double depth_scale) {
  if (!(depth_scale > 0)) throw InputError(path + ": depth scale must be positive");
  Raster<uint16_t> raw = ReadPng16(path);
  Raster<float> out(raw.width, raw.height, 1);
  for (size_t i = 0; i < raw.data.size(); ++i) {
    out.data[i] = static_cast<float>(raw.data[i] / depth_scale);
  }
  return out;
}

namespace {
Image8 FromMat(const cv::Mat& decoded) {
  cv::Mat bgr = decoded;
  if (bgr.depth() != CV_8U) bgr.convertTo(bgr, CV_8U, 1.0 / 257.0);
  if (bgr.channels() == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
  if (bgr.channels() == 4) cv::cvtColor(bgr, bgr, cv::COLOR_BGRA2BGR);
  Image8 img;
  img.width = bgr.cols;
  img.height = bgr.rows;
  img.channels = 3;
  img.data.resize(static_cast<size_t>(img.width) * img.height * 3);
  // One pass that swaps to RGB while copying: a 4096^2 texture is 50 MB, and cvtColor plus a
  // copy doubled the load time of a YCB scan.
  for (int v = 0; v < bgr.rows; ++v) {
    const uint8_t* src = bgr.ptr<uint8_t>(v);
    uint8_t* dst = img.data.data() + static_cast<size_t>(v) * img.width * 3;
    for (int u = 0; u < bgr.cols; ++u) {
      dst[3 * u + 0] = src[3 * u + 2];
      dst[3 * u + 1] = src[3 * u + 1];
      dst[3 * u + 2] = src[3 * u + 0];
    }
  }
  return img;
}
}  // namespace

Image8 ReadImage8(const std::string& path) { return FromMat(ReadAny(path, cv::IMREAD_COLOR)); }

Image8 DecodeImage8(const std::vector<uint8_t>& bytes, const std::string& context) {
  return FromMat(DecodeChecked(bytes, cv::IMREAD_COLOR, context));
}

Image8 HalveImage8(const Image8& image) {
  if (image.empty()) return image;
  const int type = CV_8UC(image.channels);
  const cv::Mat in(image.height, image.width, type, const_cast<uint8_t*>(image.data.data()));
  Image8 out;
  out.width = (image.width + 1) / 2;
  out.height = (image.height + 1) / 2;
  out.channels = image.channels;
  out.data.resize(static_cast<size_t>(out.width) * out.height * out.channels);
  cv::Mat half(out.height, out.width, type, out.data.data());
  cv::resize(in, half, half.size(), 0, 0, cv::INTER_AREA);
  return out;
}

}  // namespace bingrasp
