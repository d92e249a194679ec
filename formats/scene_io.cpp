#include "formats/scene_io.h"

#include <fcntl.h>
#include <hdf5.h>
#include <libdeflate.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <mutex>
#include <thread>

#include "formats/atomic_file.h"
#include "formats/cli.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/labels.h"
#include "formats/parallel.h"
#include "formats/scene_validate.h"

namespace fs = std::filesystem;

namespace bingrasp {

// ---- float16 (IEEE binary16), converted by hand so results do not depend on the CPU ----

uint16_t FloatToHalf(float value) {
  uint32_t x;
  std::memcpy(&x, &value, 4);
  const uint32_t sign = (x >> 16) & 0x8000u;
  const uint32_t exp = (x >> 23) & 0xFFu;
  uint32_t mant = x & 0x7FFFFFu;
  if (exp == 0xFF) return static_cast<uint16_t>(sign | 0x7C00u | (mant ? 0x200u : 0));  // inf/nan
  int e = static_cast<int>(exp) - 127 + 15;
  if (e >= 31) return static_cast<uint16_t>(sign | 0x7C00u);  // overflow -> inf
  if (e <= 0) {
    if (e < -10) return static_cast<uint16_t>(sign);  // underflow -> signed zero
    mant |= 0x800000u;
    const int shift = 14 - e;
    uint32_t half_mant = mant >> shift;
    const uint32_t rem = mant & ((1u << shift) - 1);
    const uint32_t halfway = 1u << (shift - 1);
    if (rem > halfway || (rem == halfway && (half_mant & 1u))) ++half_mant;
    return static_cast<uint16_t>(sign | half_mant);
  }
  uint32_t half = sign | (static_cast<uint32_t>(e) << 10) | (mant >> 13);
  const uint32_t rem = mant & 0x1FFFu;
  if (rem > 0x1000u || (rem == 0x1000u && (half & 1u))) ++half;  // may carry into exponent: ok
  return static_cast<uint16_t>(half);
}

float HalfToFloat(uint16_t h) {
  const uint32_t sign = (static_cast<uint32_t>(h) & 0x8000u) << 16;
  const uint32_t exp = (h >> 10) & 0x1Fu;
  uint32_t mant = h & 0x3FFu;
  uint32_t x;
  if (exp == 0) {
    if (mant == 0) {
      x = sign;
    } else {
      int e = -1;
      do {
        ++e;
        mant <<= 1;
      } while (!(mant & 0x400u));
      x = sign | (static_cast<uint32_t>(127 - 15 - e) << 23) | ((mant & 0x3FFu) << 13);
    }
  } else if (exp == 0x1F) {
    x = sign | 0x7F800000u | (mant << 13);
  } else {
    x = sign | ((exp - 15 + 127) << 23) | (mant << 13);
  }
  float f;
  std::memcpy(&f, &x, 4);
  return f;
}

namespace {

// Debian's serial libhdf5 is not thread-safe: every HDF5 call runs under this mutex.
std::mutex& HdfMutex() {
  static std::mutex m;
  return m;
}

// HDF5 prints its error stack by default; we report errors ourselves. The setting is per
// thread in thread-safe builds, so it is made on every entry (cheap).
void SilenceHdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// Closes any HDF5 id on scope exit (callers hold HdfMutex).
class Hid {
 public:
  Hid() = default;
  explicit Hid(hid_t id) : id_(id) {}
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  Hid(Hid&& o) noexcept : id_(o.id_) { o.id_ = -1; }
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      Close();
      id_ = o.id_;
      o.id_ = -1;
    }
    return *this;
  }
  ~Hid() { Close(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void Close() {
    if (id_ < 0) return;
    switch (H5Iget_type(id_)) {
      case H5I_FILE:
        H5Fclose(id_);
        break;
      case H5I_GROUP:
        H5Gclose(id_);
        break;
      case H5I_DATASET:
        H5Dclose(id_);
        break;
      case H5I_DATASPACE:
        H5Sclose(id_);
        break;
      case H5I_DATATYPE:
        H5Tclose(id_);
        break;
      case H5I_ATTR:
        H5Aclose(id_);
        break;
      case H5I_GENPROP_LST:
        H5Pclose(id_);
        break;
      default:
        break;
    }
    id_ = -1;
  }

 private:
  hid_t id_ = -1;
};

hid_t HalfType() {
  hid_t t = H5Tcopy(H5T_IEEE_F32LE);
  H5Tset_fields(t, 15, 10, 5, 0, 10);
  H5Tset_size(t, 2);
  H5Tset_ebias(t, 15);
  return t;
}

// ---------------------------------- writing ----------------------------------------------

enum class Elem { kU8, kU16, kF32, kF16 };

size_t ElemSize(Elem e) {
  switch (e) {
    case Elem::kU8:
      return 1;
    case Elem::kU16:
    case Elem::kF16:
      return 2;
    case Elem::kF32:
      return 4;
  }
  return 1;
}

hid_t FileType(Elem e) {
  switch (e) {
    case Elem::kU8:
      return H5Tcopy(H5T_STD_U8LE);
    case Elem::kU16:
      return H5Tcopy(H5T_STD_U16LE);
    case Elem::kF32:
      return H5Tcopy(H5T_IEEE_F32LE);
    case Elem::kF16:
      return HalfType();
  }
  return -1;
}

// One image dataset: where its values are (the scene's raster, alive while the file is
// written) and, after Compress, its chunk exactly as HDF5's shuffle + deflate filters would
// have stored it (or the raw little-endian bytes at level 0).
struct ImageJob {
  std::string group;  // e.g. "/views/000/labels"
  std::string name;
  Elem elem;
  int height = 0, width = 0, channels = 1;
  const void* values = nullptr;  // the raster's data: uint8_t, uint16_t or float
  size_t count = 0;              // elements
  bool values_float = false;
  std::vector<uint8_t> chunk;
};

constexpr bool kLittleEndianHost = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

// The job's values as the file's little-endian elements, into out (count * ElemSize bytes).
void FillElements(const ImageJob& job, uint8_t* out) {
  const size_t es = ElemSize(job.elem);
  if (job.values_float && job.elem == Elem::kF16) {
    const float* v = static_cast<const float*>(job.values);
    for (size_t i = 0; i < job.count; ++i) {
      const uint32_t bits = FloatToHalf(v[i]);
      out[2 * i] = static_cast<uint8_t>(bits);
      out[2 * i + 1] = static_cast<uint8_t>(bits >> 8);
    }
    return;
  }
  // The raster's own layout is the file's (u8, u16, f32) on a little-endian host.
  if (kLittleEndianHost || es == 1) {
    std::memcpy(out, job.values, job.count * es);
    return;
  }
  for (size_t i = 0; i < job.count; ++i) {
    uint32_t bits = 0;
    if (es == 2) {
      bits = static_cast<const uint16_t*>(job.values)[i];
    } else {
      std::memcpy(&bits, static_cast<const float*>(job.values) + i, 4);
    }
    for (size_t b = 0; b < es; ++b) out[i * es + b] = static_cast<uint8_t>(bits >> (8 * b));
  }
}

void Compress(ImageJob* job, int level) {
  const size_t es = ElemSize(job->elem);
  const size_t n = job->count, size = n * es;
  // Scratch kept by each thread from scene to scene: fresh pages for every image cost more
  // than the copying itself (page faults).
  thread_local std::vector<uint8_t> raw, shuffled, out;
  if (level <= 0) {
    job->chunk.resize(size);
    FillElements(*job, job->chunk.data());
    return;
  }
  raw.resize(size);
  FillElements(*job, raw.data());
  const uint8_t* input = raw.data();
  if (es > 1) {
    shuffled.resize(size);
    for (size_t i = 0; i < n; ++i) {
      for (size_t b = 0; b < es; ++b) shuffled[b * n + i] = raw[i * es + b];
    }
    input = shuffled.data();
  }
  // libdeflate's zlib streams are what HDF5's deflate filter stores and reads back (the
  // same format as zlib's compress2, at about half its time on these rasters, and a few
  // per mille smaller).
  struct Compressor {
    int level = -1;
    libdeflate_compressor* c = nullptr;
    ~Compressor() { libdeflate_free_compressor(c); }
  };
  thread_local Compressor compressor;
  if (compressor.level != level) {
    libdeflate_free_compressor(compressor.c);
    compressor.c = libdeflate_alloc_compressor(level);
    compressor.level = level;
    if (compressor.c == nullptr) {
      compressor.level = -1;
      throw WorkError("deflate level " + std::to_string(level) + ": cannot make a compressor");
    }
  }
  out.resize(libdeflate_zlib_compress_bound(compressor.c, size));
  const size_t out_len =
      libdeflate_zlib_compress(compressor.c, input, size, out.data(), out.size());
  if (out_len == 0) throw WorkError("deflate compression failed");
  job->chunk.assign(out.data(), out.data() + out_len);
}

template <typename T>
void AddImage(std::vector<ImageJob>* jobs, const std::string& group, const std::string& name,
              const Raster<T>& r, Elem elem) {
  static_assert(std::is_same_v<T, uint8_t> || std::is_same_v<T, uint16_t> ||
                std::is_same_v<T, float>);
  if (r.empty()) return;  // empty rasters are simply not written
  if (r.width <= 0 || r.height <= 0 || r.channels <= 0 ||
      r.data.size() != static_cast<size_t>(r.width) * r.height * r.channels) {
    throw WorkError(group + "/" + name + ": raster size " + std::to_string(r.data.size()) +
                    " does not match " + std::to_string(r.width) + "x" + std::to_string(r.height) +
                    "x" + std::to_string(r.channels));
  }
  const bool is_float = std::is_same_v<T, float>;
  if ((is_float && elem != Elem::kF32 && elem != Elem::kF16) ||
      (!is_float && ElemSize(elem) != sizeof(T))) {
    throw WorkError(group + "/" + name + ": raster element type does not match the file's");
  }
  ImageJob job;
  job.group = group;
  job.name = name;
  job.elem = elem;
  job.height = r.height;
  job.width = r.width;
  job.channels = r.channels;
  job.values = r.data.data();
  job.count = r.data.size();
  job.values_float = is_float;
  jobs->push_back(std::move(job));
}

class Writer {
 public:
  explicit Writer(hid_t file) : file_(file) {}

  static Hid Gcpl() {
    Hid p(H5Pcreate(H5P_GROUP_CREATE));
    H5Pset_obj_track_times(p.get(), false);
    return p;
  }
  static Hid Dcpl() {
    Hid p(H5Pcreate(H5P_DATASET_CREATE));
    H5Pset_obj_track_times(p.get(), false);
    return p;
  }
  Hid Group(const std::string& path) {
    Hid gcpl = Gcpl();
    Hid g(H5Gcreate2(file_, path.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT));
    if (!g.valid()) throw WorkError("cannot create HDF5 group " + path);
    return g;
  }
  static void Fail(const std::string& what) { throw WorkError("HDF5: cannot write " + what); }

  void AttrString(hid_t obj, const char* name, const std::string& value) {
    Hid type(H5Tcopy(H5T_C_S1));
    H5Tset_size(type.get(), H5T_VARIABLE);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
    Hid space(H5Screate(H5S_SCALAR));
    Hid a(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT));
    const char* p = value.c_str();
    if (!a.valid() || H5Awrite(a.get(), type.get(), &p) < 0) Fail(std::string("attribute ") + name);
  }
  template <typename T>
  void AttrScalar(hid_t obj, const char* name, hid_t file_type, hid_t mem_type, T value) {
    Hid space(H5Screate(H5S_SCALAR));
    Hid a(H5Acreate2(obj, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT));
    if (!a.valid() || H5Awrite(a.get(), mem_type, &value) < 0)
      Fail(std::string("attribute ") + name);
  }
  void Numeric(hid_t loc, const char* name, hid_t file_type, hid_t mem_type,
               const std::vector<hsize_t>& dims, const void* data) {
    Hid space(dims.empty() ? H5Screate(H5S_SCALAR)
                           : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
    Hid dcpl = Dcpl();
    Hid d(H5Dcreate2(loc, name, file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT));
    if (!d.valid()) Fail(std::string("dataset ") + name);
    hsize_t n = 1;
    for (hsize_t x : dims) n *= x;
    if (n > 0 && H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
      Fail(std::string("dataset ") + name);
    }
  }
  void Strings(hid_t loc, const char* name, const std::vector<std::string>& values) {
    Hid type(H5Tcopy(H5T_C_S1));
    H5Tset_size(type.get(), H5T_VARIABLE);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
    std::vector<const char*> ptrs;
    for (const auto& s : values) ptrs.push_back(s.c_str());
    Numeric(loc, name, type.get(), type.get(), {values.size()}, ptrs.data());
  }
  void Image(const ImageJob& job, int level) {
    std::vector<hsize_t> dims = {static_cast<hsize_t>(job.height), static_cast<hsize_t>(job.width)};
    if (job.channels > 1) dims.push_back(static_cast<hsize_t>(job.channels));
    Hid space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
    Hid dcpl = Dcpl();
    H5Pset_chunk(dcpl.get(), static_cast<int>(dims.size()), dims.data());
    if (level > 0) {
      H5Pset_shuffle(dcpl.get());
      H5Pset_deflate(dcpl.get(), static_cast<unsigned>(level));
    }
    H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_NEVER);
    Hid type(FileType(job.elem));
    const std::string path = job.group + "/" + job.name;
    Hid d(H5Dcreate2(file_, path.c_str(), type.get(), space.get(), H5P_DEFAULT, dcpl.get(),
                     H5P_DEFAULT));
    if (!d.valid()) Fail("dataset " + path);
    std::vector<hsize_t> offset(dims.size(), 0);
    if (H5Dwrite_chunk(d.get(), H5P_DEFAULT, 0, offset.data(), job.chunk.size(), job.chunk.data()) <
        0) {
      Fail("chunk of " + path);
    }
  }

 private:
  hid_t file_;
};

std::vector<double> RowMajor(const Eigen::Matrix4d& m) {
  std::vector<double> v(16);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) v[4 * r + c] = m(r, c);
  }
  return v;
}

std::string ViewName(size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%03zu", i);
  return buf;
}

void CheckOptions(const SceneWriteOptions& options) {
  if (options.deflate_level < 0 || options.deflate_level > 9) {
    throw WorkError("deflate level " + std::to_string(options.deflate_level) + " outside 0..9");
  }
}

// What a file holds: a whole scene, or (a sidecar) only the views' labels and scores.
enum class FileKind { kScene, kSidecar };

std::vector<ImageJob> CollectImages(const SceneRecord& scene, FileKind kind) {
  std::vector<ImageJob> jobs;
  for (size_t i = 0; i < scene.views.size(); ++i) {
    const ViewRecord& v = scene.views[i];
    const std::string g = "/views/" + ViewName(i);
    if (kind == FileKind::kSidecar) {
      for (const auto& [name, r] : v.labels_u8) AddImage(&jobs, g + "/labels", name, r, Elem::kU8);
      for (const auto& [name, r] : v.labels_u16)
        AddImage(&jobs, g + "/labels", name, r, Elem::kU16);
      for (const auto& [name, r] : v.scores) AddImage(&jobs, g + "/scores", name, r, Elem::kF16);
      continue;
    }
    AddImage(&jobs, g, "rgb", v.rgb, Elem::kU8);
    AddImage(&jobs, g, "depth", v.depth, Elem::kF32);
    AddImage(&jobs, g, "depth_gt", v.depth_gt, Elem::kF32);
    AddImage(&jobs, g, "instance", v.instance, Elem::kU16);
    AddImage(&jobs, g, "normals", v.normals, Elem::kF16);
    AddImage(&jobs, g, "material", v.material, Elem::kU8);
    for (const auto& [name, r] : v.labels_u8) AddImage(&jobs, g + "/labels", name, r, Elem::kU8);
    for (const auto& [name, r] : v.labels_u16) {
      AddImage(&jobs, g + "/labels", name, r, Elem::kU16);
    }
    for (const auto& [name, r] : v.scores) AddImage(&jobs, g + "/scores", name, r, Elem::kF16);
  }
  return jobs;
}

void CompressAll(std::vector<ImageJob>* jobs, const SceneWriteOptions& options) {
  ParallelFor(static_cast<int>(jobs->size()), options.compression_threads,
              [&](int i) { Compress(&(*jobs)[i], options.deflate_level); });
}

// Writes everything into an open file (caller holds HdfMutex).
void WriteContents(hid_t file, const SceneRecord& scene, const std::vector<ImageJob>& jobs,
                   int level, FileKind kind) {
  Writer w(file);
  Hid root(H5Gopen2(file, "/", H5P_DEFAULT));
  w.AttrScalar<int32_t>(root.get(), "format_version", H5T_STD_I32LE, H5T_NATIVE_INT32,
                        scene.format_version);
  w.AttrString(root.get(), "generator_version", scene.generator_version);
  w.AttrString(root.get(), "git_sha", scene.git_sha);
  w.AttrScalar<uint64_t>(root.get(), "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64, scene.seed);
  w.AttrScalar<int64_t>(root.get(), "scene_index", H5T_STD_I64LE, H5T_NATIVE_INT64,
                        scene.scene_index);
  w.AttrString(root.get(), "config", scene.config_yaml);
  w.AttrString(root.get(), "manifest", scene.manifest_path);
  if (!scene.manifest_sha256.empty())
    w.AttrString(root.get(), "manifest_sha256", scene.manifest_sha256);

  if (kind == FileKind::kScene) {
    Hid g = w.Group("/objects");
    const size_t n = scene.objects.size();
    std::vector<std::string> names, paths, shas;
    std::vector<uint8_t> material;
    std::vector<double> mass, scale, poses, penetration, floating;
    for (const auto& o : scene.objects) {
      penetration.push_back(o.penetration_m);
      floating.push_back(o.float_m);
      names.push_back(o.name);
      paths.push_back(o.mesh_path);
      shas.push_back(o.mesh_sha256);
      material.push_back(static_cast<uint8_t>(o.material));
      mass.push_back(o.mass_kg);
      scale.push_back(o.scale);
      const auto m = RowMajor(o.world_from_object);
      poses.insert(poses.end(), m.begin(), m.end());
    }
    w.Strings(g.get(), "name", names);
    w.Strings(g.get(), "mesh_path", paths);
    w.Strings(g.get(), "mesh_sha256", shas);
    w.Numeric(g.get(), "material", H5T_STD_U8LE, H5T_NATIVE_UINT8, {n}, material.data());
    w.Numeric(g.get(), "mass_kg", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, mass.data());
    w.Numeric(g.get(), "scale", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, scale.data());
    w.Numeric(g.get(), "world_from_object", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n, 4, 4},
              poses.data());
    w.Numeric(g.get(), "penetration_m", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, penetration.data());
    w.Numeric(g.get(), "float_m", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, floating.data());
    const PhysicsRecord& p = scene.physics;
    w.AttrScalar<uint8_t>(g.get(), "settled", H5T_STD_U8LE, H5T_NATIVE_UINT8, p.settled ? 1 : 0);
    w.AttrScalar<double>(g.get(), "simulated_time_s", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                         p.simulated_time_s);
    w.AttrScalar<double>(g.get(), "max_penetration_m", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                         p.max_penetration_m);
    w.AttrScalar<double>(g.get(), "max_float_m", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, p.max_float_m);
    w.AttrScalar<int32_t>(g.get(), "removed_objects", H5T_STD_I32LE, H5T_NATIVE_INT32,
                          p.removed_objects);
    w.AttrScalar<int32_t>(g.get(), "spawned_objects", H5T_STD_I32LE, H5T_NATIVE_INT32,
                          p.spawned_objects);
  }
  if (kind == FileKind::kScene) {
    Hid g = w.Group("/bin");
    const auto& b = scene.bin;
    w.Numeric(g.get(), "inner_size", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {3}, b.inner_size_m.data());
    w.Numeric(g.get(), "wall_thickness", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {},
              &b.wall_thickness_m);
    const auto m = RowMajor(b.world_from_bin);
    w.Numeric(g.get(), "world_from_bin", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {4, 4}, m.data());
  }
  Hid views = w.Group("/views");
  size_t next_job = 0;
  for (size_t i = 0; i < scene.views.size(); ++i) {
    const ViewRecord& v = scene.views[i];
    const std::string gname = "/views/" + ViewName(i);
    Hid g = w.Group(gname);
    w.AttrScalar<int32_t>(g.get(), "width", H5T_STD_I32LE, H5T_NATIVE_INT32, v.intrinsics.width);
    w.AttrScalar<int32_t>(g.get(), "height", H5T_STD_I32LE, H5T_NATIVE_INT32, v.intrinsics.height);
    if (kind == FileKind::kScene) {
      std::vector<double> K(9);
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) K[3 * r + c] = v.intrinsics.K(r, c);
      }
      w.Numeric(g.get(), "K", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {3, 3}, K.data());
      w.Numeric(g.get(), "distortion", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {5},
                v.intrinsics.distortion.data());
      const auto m = RowMajor(v.world_from_cam);
      w.Numeric(g.get(), "world_from_cam", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {4, 4}, m.data());
    }
    bool made_labels = false, made_scores = false;
    while (next_job < jobs.size() && jobs[next_job].group.compare(0, gname.size(), gname) == 0 &&
           (jobs[next_job].group.size() == gname.size() ||
            jobs[next_job].group[gname.size()] == '/')) {
      const ImageJob& job = jobs[next_job];
      if (job.group == gname + "/labels" && !made_labels) {
        Hid labels = w.Group(job.group);
        for (const auto& [key, text] : v.labels_attrs)
          w.AttrString(labels.get(), key.c_str(), text);
        made_labels = true;
      }
      if (job.group == gname + "/scores" && !made_scores) {
        w.Group(job.group);
        made_scores = true;
      }
      w.Image(job, level);
      ++next_job;
    }
  }
}

// The whole file is built in memory (HDF5's core driver, no backing store) and then written
// with plain calls: HDF5 itself never meets a full disk, so no half-closed HDF5 file is left
// for the library's exit handler to trip over, and a failed write leaves no temporary file.
void BuildFileImage(const SceneRecord& scene, const std::vector<ImageJob>& jobs, int level,
                    const std::string& path, FileKind kind, std::vector<uint8_t>* bytes) {
  size_t estimate = 1 << 20;
  for (const ImageJob& job : jobs) estimate += job.chunk.size() + 4096;
  Hid fapl(H5Pcreate(H5P_FILE_ACCESS));
  if (H5Pset_fapl_core(fapl.get(), estimate, 0) < 0) throw WorkError(path + ": HDF5 core driver");
  Hid fcpl(H5Pcreate(H5P_FILE_CREATE));
  H5Pset_obj_track_times(fcpl.get(), false);
  Hid file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()));
  if (!file.valid()) throw WorkError(path + ": cannot create the scene file in memory");
  WriteContents(file.get(), scene, jobs, level, kind);
  if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) throw WorkError(path + ": HDF5 flush failed");
  const ssize_t size = H5Fget_file_image(file.get(), nullptr, 0);
  if (size <= 0) throw WorkError(path + ": cannot take the HDF5 file image");
  bytes->resize(static_cast<size_t>(size));
  if (H5Fget_file_image(file.get(), bytes->data(), bytes->size()) != size) {
    throw WorkError(path + ": cannot take the HDF5 file image");
  }
}

void WriteSceneImpl(const std::string& path, const SceneRecord& scene,
                    const SceneWriteOptions& options, FileKind kind) {
  CheckOptions(options);
  std::vector<ImageJob> jobs = CollectImages(scene, kind);
  CompressAll(&jobs, options);  // outside the HDF5 lock: this is the slow part

  // The file image, kept by each thread for the next scene (as Compress's scratch).
  thread_local std::vector<uint8_t> bytes;
  {
    std::lock_guard<std::mutex> lock(HdfMutex());
    SilenceHdf5();
    try {
      BuildFileImage(scene, jobs, options.deflate_level, path, kind, &bytes);
    } catch (const std::exception& e) {
      const std::string what = e.what();
      if (what.rfind(path, 0) == 0) throw;
      throw WorkError(path + ": " + what);
    }
  }
  jobs.clear();
  WriteFileAtomic(path, bytes.data(), bytes.size());
  constexpr size_t kKeepBytes = size_t{64} << 20;  // a compressed scene of 20 views
  if (bytes.capacity() > kKeepBytes) std::vector<uint8_t>().swap(bytes);
}

// ---------------------------------- reading ----------------------------------------------

class Reader {
 public:
  Reader(const std::string& path, hid_t file) : path_(path), file_(file) {}

  [[noreturn]] void Fail(const std::string& what) const { throw InputError(path_ + ": " + what); }
  bool Exists(const std::string& p) const {
    // Check each path component, as H5Lexists requires.
    size_t pos = 1;
    while (true) {
      size_t next = p.find('/', pos);
      const std::string part = p.substr(0, next);
      if (H5Lexists(file_, part.c_str(), H5P_DEFAULT) <= 0) return false;
      if (next == std::string::npos) return true;
      pos = next + 1;
    }
  }
  Hid OpenAttr(hid_t obj, const std::string& where, const char* name) const {
    if (H5Aexists(obj, name) <= 0) Fail("lacks the attribute " + where + "@" + name);
    return Hid(H5Aopen(obj, name, H5P_DEFAULT));
  }
  std::string AttrString(hid_t obj, const std::string& where, const char* name) const {
    Hid a = OpenAttr(obj, where, name);
    Hid ftype(H5Aget_type(a.get()));
    if (H5Tget_class(ftype.get()) != H5T_STRING) Fail(where + "@" + name + " is not a string");
    if (H5Tis_variable_str(ftype.get()) > 0) {
      Hid mtype(H5Tcopy(H5T_C_S1));
      H5Tset_size(mtype.get(), H5T_VARIABLE);
      H5Tset_cset(mtype.get(), H5Tget_cset(ftype.get()));
      char* p = nullptr;
      if (H5Aread(a.get(), mtype.get(), &p) < 0) Fail("cannot read " + where + "@" + name);
      std::string s = p ? p : "";
      Hid space(H5Aget_space(a.get()));
      H5Dvlen_reclaim(mtype.get(), space.get(), H5P_DEFAULT, &p);
      return s;
    }
    const size_t n = H5Tget_size(ftype.get());
    std::string s(n, '\0');
    if (H5Aread(a.get(), ftype.get(), s.data()) < 0) Fail("cannot read " + where + "@" + name);
    s.resize(std::strlen(s.c_str()));
    return s;
  }
  template <typename T>
  T AttrNumber(hid_t obj, const std::string& where, const char* name, hid_t mem_type) const {
    Hid a = OpenAttr(obj, where, name);
    T v{};
    if (H5Aread(a.get(), mem_type, &v) < 0) Fail("cannot read " + where + "@" + name);
    return v;
  }
  Hid Dataset(const std::string& p) const {
    if (!Exists(p)) Fail("lacks the dataset " + p);
    Hid d(H5Dopen2(file_, p.c_str(), H5P_DEFAULT));
    if (!d.valid()) Fail("cannot open the dataset " + p);
    return d;
  }
  std::vector<hsize_t> Dims(hid_t d) const {
    Hid space(H5Dget_space(d));
    const int nd = H5Sget_simple_extent_ndims(space.get());
    std::vector<hsize_t> dims(nd > 0 ? nd : 0);
    if (nd > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    return dims;
  }
  static hsize_t Count(const std::vector<hsize_t>& dims) {
    hsize_t n = 1;
    for (hsize_t x : dims) n *= x;
    return n;
  }
  std::vector<double> Doubles(const std::string& p, const std::vector<hsize_t>& want) const {
    Hid d = Dataset(p);
    const auto dims = Dims(d.get());
    if (dims != want) {
      std::string a, b;
      for (auto x : dims) a += (a.empty() ? "" : "x") + std::to_string(x);
      for (auto x : want) b += (b.empty() ? "" : "x") + std::to_string(x);
      Fail(p + " has shape " + (a.empty() ? "()" : a) + ", expected " + (b.empty() ? "()" : b));
    }
    std::vector<double> v(Count(dims));
    if (!v.empty() &&
        H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0) {
      Fail("cannot read " + p);
    }
    return v;
  }
  std::vector<std::string> Strings(const std::string& p, hsize_t n) const {
    Hid d = Dataset(p);
    const auto dims = Dims(d.get());
    if (dims.size() != 1 || dims[0] != n)
      Fail(p + " should hold " + std::to_string(n) + " strings");
    Hid ftype(H5Dget_type(d.get()));
    if (H5Tget_class(ftype.get()) != H5T_STRING) Fail(p + " is not a string dataset");
    std::vector<std::string> out(n);
    if (n == 0) return out;
    if (H5Tis_variable_str(ftype.get()) > 0) {
      Hid mtype(H5Tcopy(H5T_C_S1));
      H5Tset_size(mtype.get(), H5T_VARIABLE);
      H5Tset_cset(mtype.get(), H5Tget_cset(ftype.get()));
      std::vector<char*> ptrs(n, nullptr);
      if (H5Dread(d.get(), mtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) < 0) {
        Fail("cannot read " + p);
      }
      for (hsize_t i = 0; i < n; ++i) out[i] = ptrs[i] ? ptrs[i] : "";
      Hid space(H5Dget_space(d.get()));
      H5Dvlen_reclaim(mtype.get(), space.get(), H5P_DEFAULT, ptrs.data());
    } else {
      const size_t len = H5Tget_size(ftype.get());
      std::vector<char> buf(len * n);
      if (H5Dread(d.get(), ftype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) {
        Fail("cannot read " + p);
      }
      for (hsize_t i = 0; i < n; ++i) {
        out[i] = std::string(buf.data() + i * len, strnlen(buf.data() + i * len, len));
      }
    }
    return out;
  }
  // Reads an image dataset into a raster, checking rank and element type.
  template <typename T>
  Raster<T> Image(const std::string& p, int channels) const {
    Hid d = Dataset(p);
    const auto dims = Dims(d.get());
    const size_t want_rank = channels > 1 ? 3 : 2;
    if (dims.size() != want_rank || (channels > 1 && dims[2] != static_cast<hsize_t>(channels))) {
      Fail(p + " has the wrong shape (expected H x W" +
           (channels > 1 ? " x " + std::to_string(channels) : std::string()) + ")");
    }
    Raster<T> r(static_cast<int>(dims[1]), static_cast<int>(dims[0]), channels);
    Hid ftype(H5Dget_type(d.get()));
    const H5T_class_t cls = H5Tget_class(ftype.get());
    const size_t size = H5Tget_size(ftype.get());
    herr_t rc;
    if constexpr (std::is_same_v<T, float>) {
      if (cls != H5T_FLOAT) Fail(p + " is not a floating-point dataset");
      if (size == 2) {
        Hid half(HalfType());
        std::vector<uint16_t> bits(r.data.size());
        rc = H5Dread(d.get(), half.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, bits.data());
        for (size_t i = 0; i < bits.size(); ++i) r.data[i] = HalfToFloat(bits[i]);
      } else {
        rc = H5Dread(d.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, r.data.data());
      }
    } else {
      if (cls != H5T_INTEGER || size != sizeof(T)) {
        Fail(p + " has element type of " + std::to_string(size) + " byte(s), expected " +
             std::to_string(sizeof(T)) + "-byte unsigned integers");
      }
      rc = H5Dread(d.get(), sizeof(T) == 1 ? H5T_NATIVE_UINT8 : H5T_NATIVE_UINT16, H5S_ALL, H5S_ALL,
                   H5P_DEFAULT, r.data.data());
    }
    if (rc < 0) Fail("cannot read " + p + " (corrupt or truncated file?)");
    return r;
  }
  std::vector<std::string> Children(const std::string& group) const {
    std::vector<std::string> names;
    if (!Exists(group)) return names;
    Hid g(H5Gopen2(file_, group.c_str(), H5P_DEFAULT));
    H5G_info_t info;
    if (H5Gget_info(g.get(), &info) < 0) Fail("cannot list " + group);
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      const ssize_t len =
          H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
      std::string name(static_cast<size_t>(std::max<ssize_t>(len, 0)), '\0');
      H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size() + 1,
                         H5P_DEFAULT);
      names.push_back(name);
    }
    return names;
  }
  Eigen::Matrix4d Pose(const std::string& p) const {
    const auto v = Doubles(p, {4, 4});
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) m(r, c) = v[4 * r + c];
    }
    return m;
  }
  hid_t file() const { return file_; }

 private:
  std::string path_;
  hid_t file_;
};

// The label maps of DESIGN.md hold only their classes (formats/labels.h, MapClasses); maps of
// other names are a registered labeler's own. Another value means the file was damaged or not
// written by us.
void CheckLabelValues(const Reader& r, const std::string& g, const ViewRecord& v) {
  struct Rule {
    const char* name;
    const char* meaning;  // the classes, as the message names them
  };
  static const char* kClasses = "a label class: 0 background, 1 success, 2 failure, 255 ignore";
  static const Rule kRules[] = {
      {"suction", kClasses},
      {"finger", kClasses},
      {"region", "0 interior, 1 edge, 2 corner or 255 outside"},
      {"suction_mode", "0 none, 1 plain or 2 avoidance"},
      {"finger_push", "0 or 1"},
  };
  auto fail = [&](const std::string& name, const auto& m, size_t i, const std::string& what) {
    r.Fail(g + "/labels/" + name + ": pixel (u " + std::to_string(i % m.width) + ", v " +
           std::to_string(i / m.width) + ") holds " + what);
  };
  for (const Rule& rule : kRules) {
    const auto it = v.labels_u8.find(rule.name);
    if (it == v.labels_u8.end()) continue;
    bool ok[256] = {};
    for (const LabelClass& c : MapClasses(rule.name)) ok[c.value] = true;
    const Raster<uint8_t>& m = it->second;
    for (size_t i = 0; i < m.data.size(); ++i) {
      if (!ok[m.data[i]]) {
        fail(rule.name, m, i,
             std::to_string(m.data[i]) + " (expected " + std::string(rule.meaning) + ")");
      }
    }
  }
  const auto angles = v.labels_u16.find("finger_angles");
  if (angles != v.labels_u16.end()) {
    const Raster<uint16_t>& m = angles->second;
    for (size_t i = 0; i < m.data.size(); ++i) {
      if (m.data[i] >> kNumAngleBins) {
        fail("finger_angles", m, i,
             std::to_string(m.data[i]) + " (expected a mask of the " +
                 std::to_string(kNumAngleBins) + " angle bins, below " +
                 std::to_string(1 << kNumAngleBins) + ")");
      }
    }
  }
}

// labels/ and scores/ of the view group `g` (a scene file's or a sidecar's).
void ReadViewLabels(const Reader& r, const std::string& g, ViewRecord* v) {
  v->labels_u8.clear();
  v->labels_u16.clear();
  v->scores.clear();
  for (const auto& name : r.Children(g + "/labels")) {
    const std::string p = g + "/labels/" + name;
    Hid d = r.Dataset(p);
    Hid t(H5Dget_type(d.get()));
    if (H5Tget_size(t.get()) == 2) {
      v->labels_u16[name] = r.Image<uint16_t>(p, 1);
    } else {
      v->labels_u8[name] = r.Image<uint8_t>(p, 1);
    }
  }
  for (const auto& name : r.Children(g + "/scores")) {
    v->scores[name] = r.Image<float>(g + "/scores/" + name, 1);
  }
  CheckLabelValues(r, g, *v);
}

// Opens an existing HDF5 file read-only; `what` names it in the message when it is not one.
Hid OpenHdf5ForReading(const std::string& path, const std::string& what) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) throw InputError(path + ": " + what + " not found");
  if (fs::is_directory(st)) throw InputError(path + ": is a directory, not a " + what);
  if (!fs::is_regular_file(st)) throw InputError(path + ": is not a regular file (FIFO, device?)");
  if (::access(path.c_str(), R_OK) != 0) {
    throw InputError(path + ": cannot read the " + what + ": " + std::strerror(errno));
  }
  SilenceHdf5();
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    throw InputError(path + ": not an HDF5 file (truncated, or another format)");
  }
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file.valid()) throw InputError(path + ": cannot open as HDF5 (corrupt or truncated?)");
  return file;
}

SceneRecord ReadSceneLocked(const std::string& path, const SceneReadOptions& options) {
  Hid file = OpenHdf5ForReading(path, "scene file");
  Reader r(path, file.get());
  Hid root(H5Gopen2(file.get(), "/", H5P_DEFAULT));
  SceneRecord s;
  if (H5Aexists(root.get(), "format_version") <= 0) {
    r.Fail("not a bingrasp scene file (no format_version attribute)");
  }
  s.format_version = r.AttrNumber<int32_t>(root.get(), "/", "format_version", H5T_NATIVE_INT32);
  if (s.format_version != kFormatVersion) {
    r.Fail("has format_version " + std::to_string(s.format_version) + "; this build of bingrasp (" +
           BingraspVersion() + ") reads format_version " + std::to_string(kFormatVersion) +
           (s.format_version > kFormatVersion ? " (the file is newer: update bingrasp)"
                                              : " (the file is older: regenerate it)"));
  }
  s.generator_version = r.AttrString(root.get(), "/", "generator_version");
  s.git_sha = r.AttrString(root.get(), "/", "git_sha");
  s.seed = r.AttrNumber<uint64_t>(root.get(), "/", "seed", H5T_NATIVE_UINT64);
  s.scene_index = r.AttrNumber<int64_t>(root.get(), "/", "scene_index", H5T_NATIVE_INT64);
  s.config_yaml = r.AttrString(root.get(), "/", "config");
  s.manifest_path = r.AttrString(root.get(), "/", "manifest");
  if (H5Aexists(root.get(), "manifest_sha256") > 0)
    s.manifest_sha256 = r.AttrString(root.get(), "/", "manifest_sha256");

  {
    Hid mass_d = r.Dataset("/objects/mass_kg");
    const auto dims = r.Dims(mass_d.get());
    if (dims.size() != 1) r.Fail("/objects/mass_kg is not one-dimensional");
    const hsize_t n = dims[0];
    const auto names = r.Strings("/objects/name", n);
    const auto paths = r.Strings("/objects/mesh_path", n);
    const auto shas = r.Strings("/objects/mesh_sha256", n);
    const auto mass = r.Doubles("/objects/mass_kg", {n});
    const auto scale = r.Doubles("/objects/scale", {n});
    const auto poses = r.Doubles("/objects/world_from_object", {n, 4, 4});
    // Render-mesh figures per object: absent from files written before them (NaN).
    auto optional_doubles = [&](const char* path) {
      if (H5Lexists(file.get(), path, H5P_DEFAULT) > 0) return r.Doubles(path, {n});
      return std::vector<double>(n, std::numeric_limits<double>::quiet_NaN());
    };
    const auto penetration = optional_doubles("/objects/penetration_m");
    const auto floating = optional_doubles("/objects/float_m");
    std::vector<uint8_t> material(n);
    {
      Hid d = r.Dataset("/objects/material");
      if (r.Dims(d.get()) != std::vector<hsize_t>{n})
        r.Fail("/objects/material has the wrong shape");
      if (n &&
          H5Dread(d.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, material.data()) < 0) {
        r.Fail("cannot read /objects/material");
      }
    }
    for (hsize_t i = 0; i < n; ++i) {
      SceneObject o;
      o.name = names[i];
      o.mesh_path = paths[i];
      o.mesh_sha256 = shas[i];
      if (material[i] > 2)
        r.Fail("/objects/material[" + std::to_string(i) + "] = " + std::to_string(material[i]) +
               " is not a material class (0..2)");
      o.material = static_cast<MaterialClass>(material[i]);
      o.mass_kg = mass[i];
      o.scale = scale[i];
      o.penetration_m = penetration[i];
      o.float_m = floating[i];
      for (int a = 0; a < 4; ++a) {
        for (int b = 0; b < 4; ++b) o.world_from_object(a, b) = poses[16 * i + 4 * a + b];
      }
      s.objects.push_back(o);
    }
    Hid g(H5Gopen2(file.get(), "/objects", H5P_DEFAULT));
    s.physics.settled =
        r.AttrNumber<uint8_t>(g.get(), "/objects", "settled", H5T_NATIVE_UINT8) != 0;
    s.physics.simulated_time_s =
        r.AttrNumber<double>(g.get(), "/objects", "simulated_time_s", H5T_NATIVE_DOUBLE);
    s.physics.max_penetration_m =
        r.AttrNumber<double>(g.get(), "/objects", "max_penetration_m", H5T_NATIVE_DOUBLE);
    // Files written before render-mesh gaps were measured lack max_float_m: NaN = unknown.
    s.physics.max_float_m =
        H5Aexists(g.get(), "max_float_m") > 0
            ? r.AttrNumber<double>(g.get(), "/objects", "max_float_m", H5T_NATIVE_DOUBLE)
            : std::numeric_limits<double>::quiet_NaN();
    s.physics.removed_objects =
        r.AttrNumber<int32_t>(g.get(), "/objects", "removed_objects", H5T_NATIVE_INT32);
    s.physics.spawned_objects =
        r.AttrNumber<int32_t>(g.get(), "/objects", "spawned_objects", H5T_NATIVE_INT32);
  }
  {
    const auto inner = r.Doubles("/bin/inner_size", {3});
    s.bin.inner_size_m = Eigen::Vector3d(inner[0], inner[1], inner[2]);
    s.bin.wall_thickness_m = r.Doubles("/bin/wall_thickness", {})[0];
    s.bin.world_from_bin = r.Pose("/bin/world_from_bin");
  }
  if (!r.Exists("/views")) r.Fail("lacks the group /views");
  const auto names = r.Children("/views");
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] != ViewName(i)) {
      r.Fail("/views holds '" + names[i] + "' where view '" + ViewName(i) + "' was expected");
    }
    const std::string g = "/views/" + names[i];
    ViewRecord v;
    Hid vg(H5Gopen2(file.get(), g.c_str(), H5P_DEFAULT));
    v.intrinsics.width = r.AttrNumber<int32_t>(vg.get(), g, "width", H5T_NATIVE_INT32);
    v.intrinsics.height = r.AttrNumber<int32_t>(vg.get(), g, "height", H5T_NATIVE_INT32);
    const auto K = r.Doubles(g + "/K", {3, 3});
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) v.intrinsics.K(a, b) = K[3 * a + b];
    }
    const auto dist = r.Doubles(g + "/distortion", {5});
    for (int k = 0; k < 5; ++k) v.intrinsics.distortion[k] = dist[k];
    v.world_from_cam = r.Pose(g + "/world_from_cam");
    if (r.Exists(g + "/labels")) {
      Hid lg(H5Gopen2(file.get(), (g + "/labels").c_str(), H5P_DEFAULT));
      for (const char* key : kLabelAttrNames) {
        if (H5Aexists(lg.get(), key) > 0)
          v.labels_attrs[key] = r.AttrString(lg.get(), g + "/labels", key);
      }
    }
    if (options.images && !options.labels_only) {
      if (r.Exists(g + "/rgb")) v.rgb = r.Image<uint8_t>(g + "/rgb", 3);
      if (r.Exists(g + "/depth")) v.depth = r.Image<float>(g + "/depth", 1);
      if (r.Exists(g + "/depth_gt")) v.depth_gt = r.Image<float>(g + "/depth_gt", 1);
      if (r.Exists(g + "/instance")) v.instance = r.Image<uint16_t>(g + "/instance", 1);
      if (r.Exists(g + "/normals")) v.normals = r.Image<float>(g + "/normals", 3);
      if (r.Exists(g + "/material")) v.material = r.Image<uint8_t>(g + "/material", 1);
    }
    if (options.images) {
      ReadViewLabels(r, g, &v);
    }
    s.views.push_back(std::move(v));
  }
  ValidateSceneRecord(s, path, options.images && !options.labels_only);
  return s;
}

}  // namespace

void WriteScene(const std::string& path, const SceneRecord& scene,
                const SceneWriteOptions& options) {
  WriteSceneImpl(path, scene, options, FileKind::kScene);
}

void WriteSidecarLabels(const std::string& path, const SceneRecord& scene,
                        const SceneWriteOptions& options) {
  WriteSceneImpl(path, scene, options, FileKind::kSidecar);
}

SceneRecord ReadScene(const std::string& path, const SceneReadOptions& options) {
  std::lock_guard<std::mutex> lock(HdfMutex());
  return ReadSceneLocked(path, options);
}

void ReadSidecarLabels(const std::string& path, SceneRecord* scene) {
  std::lock_guard<std::mutex> lock(HdfMutex());
  Hid file = OpenHdf5ForReading(path, "sidecar label file");
  Reader r(path, file.get());
  const auto names = r.Children("/views");
  if (names.size() != scene->views.size()) {
    r.Fail("holds labels for " + std::to_string(names.size()) + " views; the scene has " +
           std::to_string(scene->views.size()));
  }
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] != ViewName(i)) {
      r.Fail("/views holds '" + names[i] + "' where view '" + ViewName(i) + "' was expected");
    }
    ViewRecord& v = scene->views[i];
    ReadViewLabels(r, "/views/" + names[i], &v);
    auto check = [&](const std::string& what, int w, int h) {
      if (w != v.intrinsics.width || h != v.intrinsics.height) {
        r.Fail("/views/" + names[i] + "/" + what + " is " + std::to_string(w) + "x" +
               std::to_string(h) + " but the scene's view is " +
               std::to_string(v.intrinsics.width) + "x" + std::to_string(v.intrinsics.height));
      }
    };
    for (const auto& [name, m] : v.labels_u8) check("labels/" + name, m.width, m.height);
    for (const auto& [name, m] : v.labels_u16) check("labels/" + name, m.width, m.height);
    for (const auto& [name, m] : v.scores) check("scores/" + name, m.width, m.height);
  }
}

void RewriteSceneLabels(const std::string& path, const SceneRecord& scene,
                        const SceneWriteOptions& options, const std::string& out_path) {
  // Read everything, swap in the new labels and write a fresh file: the result is
  // byte-identical to writing the whole record at once, and HDF5 leaves no freed space.
  SceneRecord full = ReadScene(path);
  if (full.views.size() != scene.views.size()) {
    throw InputError(path + ": has " + std::to_string(full.views.size()) +
                     " views but the new labels are for " + std::to_string(scene.views.size()));
  }
  for (size_t i = 0; i < full.views.size(); ++i) {
    full.views[i].labels_u8 = scene.views[i].labels_u8;
    full.views[i].labels_u16 = scene.views[i].labels_u16;
    full.views[i].scores = scene.views[i].scores;
    full.views[i].labels_attrs = scene.views[i].labels_attrs;
  }
  full.config_yaml = scene.config_yaml;  // its annotate: section says how the labels were made
  WriteScene(out_path.empty() ? path : out_path, full, options);
}

}  // namespace bingrasp
