#include "core/colmap/colmap_model.h"

#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "core/util/error.h"
#include "core/util/fs.h"

namespace sv::colmap {
namespace fs = std::filesystem;
namespace {

// COLMAP's binary files are little-endian; they are read and written with memcpy.
static_assert(std::endian::native == std::endian::little);

struct ModelInfo {
  int id;
  const char* name;
  int params;
};
// colmap/sensor/models.h.
constexpr ModelInfo kModels[] = {
    {0, "SIMPLE_PINHOLE", 3},
    {1, "PINHOLE", 4},
    {2, "SIMPLE_RADIAL", 4},
    {3, "RADIAL", 5},
    {4, "OPENCV", 8},
    {5, "OPENCV_FISHEYE", 8},
    {6, "FULL_OPENCV", 12},
    {7, "FOV", 5},
    {8, "SIMPLE_RADIAL_FISHEYE", 4},
    {9, "RADIAL_FISHEYE", 5},
    {10, "THIN_PRISM_FISHEYE", 12},
};

std::string AcceptedModels() {
  std::string s;
  for (const ModelInfo& m : kModels)
    s += (s.empty() ? "" : ", ") + std::string(m.name);
  return s;
}

// One data line of a text file, split at white space, with its place for messages.
class TextLine {
 public:
  TextLine(std::string where, const std::string& text) : where_(std::move(where)) {
    std::istringstream s(text);
    std::string t;
    while (s >> t)
      tokens_.push_back(t);
  }
  size_t size() const { return tokens_.size(); }
  const std::string& where() const { return where_; }
  [[noreturn]] void Fail(const std::string& msg) const { throw InputError(where_ + ": " + msg); }
  const std::string& Token(size_t i, const char* what) const {
    if (i >= tokens_.size())
      Fail("missing " + std::string(what) + " (column " + std::to_string(i + 1) +
           "; the line has " + std::to_string(tokens_.size()) + " values)");
    return tokens_[i];
  }
  double Double(size_t i, const char* what) const {
    const std::string& t = Token(i, what);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
      Fail(std::string(what) + " \"" + t.substr(0, 40) + "\" (column " + std::to_string(i + 1) +
           ") is not a finite number");
    return v;
  }
  std::uint64_t Unsigned(size_t i, const char* what, std::uint64_t max) const {
    const std::string& t = Token(i, what);
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(t.c_str(), &end, 10);
    if (t.empty() || t[0] == '-' || t[0] == '+' || end == t.c_str() || *end != '\0' ||
        errno == ERANGE || v > max)
      Fail(std::string(what) + " \"" + t.substr(0, 40) + "\" (column " + std::to_string(i + 1) +
           ") is not an integer in [0, " + std::to_string(max) + "]");
    return v;
  }
  std::int64_t Point3DId(size_t i) const {
    const std::string& t = Token(i, "POINT3D_ID");
    if (t == "-1") return kInvalidPoint3D;
    return std::int64_t(Unsigned(i, "POINT3D_ID (-1 = none)", std::uint64_t(INT64_MAX)));
  }

 private:
  std::string where_;
  std::vector<std::string> tokens_;
};

// The physical lines of a text file, numbered from 1.
std::vector<std::string> ReadLines(const fs::path& path) {
  const std::string text = ReadFile(path);
  std::vector<std::string> lines;
  std::string cur;
  for (char c : text) {
    if (c == '\n') {
      if (!cur.empty() && cur.back() == '\r') cur.pop_back();
      lines.push_back(std::move(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) lines.push_back(std::move(cur));
  return lines;
}

bool Skip(const std::string& line) {
  const size_t p = line.find_first_not_of(" \t");
  return p == std::string::npos || line[p] == '#';
}

void ReadCamerasText(const fs::path& path, Model* m) {
  const auto lines = ReadLines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (Skip(lines[i])) continue;
    const TextLine l(path.string() + ":" + std::to_string(i + 1), lines[i]);
    Camera c;
    c.id = std::uint32_t(l.Unsigned(0, "CAMERA_ID", UINT32_MAX));
    c.model = l.Token(1, "MODEL");
    const int np = NumParams(c.model);
    if (np < 0)
      l.Fail("unknown camera model \"" + c.model + "\" (accepted: " + AcceptedModels() + ")");
    c.width = l.Unsigned(2, "WIDTH", 1u << 20);
    c.height = l.Unsigned(3, "HEIGHT", 1u << 20);
    if (c.width == 0 || c.height == 0) l.Fail("WIDTH and HEIGHT must be positive");
    if (l.size() != size_t(4 + np))
      l.Fail(c.model + " has " + std::to_string(np) + " parameters, the line gives " +
             std::to_string(int(l.size()) - 4) +
             " (accepted: CAMERA_ID MODEL WIDTH HEIGHT PARAMS[])");
    for (int k = 0; k < np; ++k)
      c.params.push_back(l.Double(size_t(4 + k), "PARAMS"));
    if (!m->cameras.emplace(c.id, c).second)
      l.Fail("camera " + std::to_string(c.id) + " is defined twice");
  }
}

void ReadImagesText(const fs::path& path, Model* m) {
  const auto lines = ReadLines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (Skip(lines[i])) continue;
    const TextLine l(path.string() + ":" + std::to_string(i + 1), lines[i]);
    Image im;
    im.id = std::uint32_t(l.Unsigned(0, "IMAGE_ID", UINT32_MAX));
    im.qvec = {l.Double(1, "QW"), l.Double(2, "QX"), l.Double(3, "QY"), l.Double(4, "QZ")};
    im.tvec = {l.Double(5, "TX"), l.Double(6, "TY"), l.Double(7, "TZ")};
    im.camera_id = std::uint32_t(l.Unsigned(8, "CAMERA_ID", UINT32_MAX));
    im.name = l.Token(9, "NAME");
    if (l.size() != 10)
      l.Fail("expected 10 values (IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME), got " +
             std::to_string(l.size()));
    // The observations are the next line, which may be empty.
    ++i;
    if (i < lines.size()) {
      const TextLine p(path.string() + ":" + std::to_string(i + 1), lines[i]);
      if (!lines[i].empty() && lines[i].find_first_not_of(" \t") != std::string::npos &&
          lines[i][lines[i].find_first_not_of(" \t")] == '#')
        p.Fail("expected the POINTS2D line of image " + std::to_string(im.id) +
               " (X Y POINT3D_ID triples, or an empty line), found a comment");
      if (p.size() % 3 != 0)
        p.Fail("POINTS2D of image " + std::to_string(im.id) + " has " + std::to_string(p.size()) +
               " values, not a multiple of 3 (accepted: X Y POINT3D_ID triples)");
      for (size_t k = 0; k < p.size(); k += 3)
        im.points2D.push_back({p.Double(k, "X"), p.Double(k + 1, "Y"), p.Point3DId(k + 2)});
    }
    m->image_where[im.id] = l.where();
    if (!m->images.emplace(im.id, im).second)
      l.Fail("image " + std::to_string(im.id) + " is defined twice");
  }
}

void ReadPointsText(const fs::path& path, Model* m) {
  const auto lines = ReadLines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (Skip(lines[i])) continue;
    const TextLine l(path.string() + ":" + std::to_string(i + 1), lines[i]);
    Point3D p;
    p.id = l.Unsigned(0, "POINT3D_ID", std::uint64_t(INT64_MAX));
    p.xyz = {l.Double(1, "X"), l.Double(2, "Y"), l.Double(3, "Z")};
    p.r = std::uint8_t(l.Unsigned(4, "R", 255));
    p.g = std::uint8_t(l.Unsigned(5, "G", 255));
    p.b = std::uint8_t(l.Unsigned(6, "B", 255));
    p.error = l.Double(7, "ERROR");
    if ((l.size() - 8) % 2 != 0)
      l.Fail("the TRACK has an odd number of values (accepted: IMAGE_ID POINT2D_IDX pairs)");
    for (size_t k = 8; k < l.size(); k += 2)
      p.track.push_back({std::uint32_t(l.Unsigned(k, "IMAGE_ID", UINT32_MAX)),
                         std::uint32_t(l.Unsigned(k + 1, "POINT2D_IDX", UINT32_MAX))});
    m->point_where[p.id] = l.where();
    if (!m->points3D.emplace(p.id, p).second)
      l.Fail("point " + std::to_string(p.id) + " is defined twice");
  }
}

// Little-endian binary reads with the record named in messages.
class BinaryReader {
 public:
  explicit BinaryReader(const fs::path& path) : path_(path), data_(ReadFile(path)) {}
  void SetRecord(std::string r) { record_ = std::move(r); }
  [[noreturn]] void Fail(const std::string& msg) const {
    throw InputError(path_.string() + (record_.empty() ? "" : ": " + record_) + ": " + msg);
  }
  template <class T>
  T Read(const char* what) {
    if (pos_ + sizeof(T) > data_.size())
      Fail("truncated: the file ends at byte " + std::to_string(data_.size()) + " while reading " +
           what);
    T v;
    std::memcpy(&v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  double Double(const char* what) {
    const double v = Read<double>(what);
    if (!std::isfinite(v)) Fail(std::string(what) + " is not finite");
    return v;
  }
  std::string String(const char* what) {
    const size_t end = data_.find('\0', pos_);
    if (end == std::string::npos) Fail(std::string("truncated: no end to ") + what);
    std::string s = data_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return s;
  }
  // A count that the rest of the file must be able to hold (`min_bytes` per item).
  std::uint64_t Count(const char* what, std::uint64_t min_bytes) {
    const std::uint64_t n = Read<std::uint64_t>(what);
    if (min_bytes > 0 && n > (data_.size() - pos_) / min_bytes)
      Fail(std::string(what) + " " + std::to_string(n) + " needs more bytes than the file has (" +
           std::to_string(data_.size() - pos_) + " left): truncated or not a COLMAP model");
    return n;
  }
  void ExpectEnd() {
    record_.clear();
    if (pos_ != data_.size())
      Fail(std::to_string(data_.size() - pos_) + " bytes after the last record");
  }

 private:
  fs::path path_;
  std::string data_;
  size_t pos_ = 0;
  std::string record_;
};

void ReadCamerasBinary(const fs::path& path, Model* m) {
  BinaryReader r(path);
  const std::uint64_t n = r.Count("number of cameras", 24);
  for (std::uint64_t i = 0; i < n; ++i) {
    r.SetRecord("camera " + std::to_string(i + 1) + " of " + std::to_string(n));
    Camera c;
    c.id = r.Read<std::uint32_t>("CAMERA_ID");
    const int model_id = r.Read<std::int32_t>("MODEL_ID");
    c.model = ModelName(model_id);
    if (c.model.empty())
      r.Fail("unknown camera model id " + std::to_string(model_id) + " (accepted: 0.." +
             std::to_string(std::size(kModels) - 1) + ": " + AcceptedModels() + ")");
    c.width = r.Read<std::uint64_t>("WIDTH");
    c.height = r.Read<std::uint64_t>("HEIGHT");
    if (c.width == 0 || c.height == 0 || c.width > (1u << 20) || c.height > (1u << 20))
      r.Fail("size " + std::to_string(c.width) + "x" + std::to_string(c.height) +
             " is not accepted (1..1048576 each)");
    for (int k = 0; k < NumParams(c.model); ++k)
      c.params.push_back(r.Double("PARAMS"));
    if (!m->cameras.emplace(c.id, c).second)
      r.Fail("camera " + std::to_string(c.id) + " is defined twice");
  }
  r.ExpectEnd();
}

void ReadImagesBinary(const fs::path& path, Model* m) {
  BinaryReader r(path);
  const std::uint64_t n = r.Count("number of images", 64);
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::string rec = "image " + std::to_string(i + 1) + " of " + std::to_string(n);
    r.SetRecord(rec);
    Image im;
    im.id = r.Read<std::uint32_t>("IMAGE_ID");
    r.SetRecord(rec + " (IMAGE_ID " + std::to_string(im.id) + ")");
    for (int k = 0; k < 4; ++k)
      im.qvec[k] = r.Double("QVEC");
    for (int k = 0; k < 3; ++k)
      im.tvec[k] = r.Double("TVEC");
    im.camera_id = r.Read<std::uint32_t>("CAMERA_ID");
    im.name = r.String("NAME");
    const std::uint64_t np = r.Count("number of POINTS2D", 24);
    im.points2D.reserve(np);
    for (std::uint64_t k = 0; k < np; ++k) {
      Point2D p;
      p.x = r.Double("X");
      p.y = r.Double("Y");
      const std::uint64_t id = r.Read<std::uint64_t>("POINT3D_ID");
      if (id == UINT64_MAX) {
        p.point3D_id = kInvalidPoint3D;
      } else if (id > std::uint64_t(INT64_MAX)) {
        r.Fail("POINT3D_ID " + std::to_string(id) + " of observation " + std::to_string(k) +
               " is out of range");
      } else {
        p.point3D_id = std::int64_t(id);
      }
      im.points2D.push_back(p);
    }
    m->image_where[im.id] =
        path.string() + ": " + rec + " (IMAGE_ID " + std::to_string(im.id) + ")";
    if (!m->images.emplace(im.id, im).second)
      r.Fail("image " + std::to_string(im.id) + " is defined twice");
  }
  r.ExpectEnd();
}

void ReadPointsBinary(const fs::path& path, Model* m) {
  BinaryReader r(path);
  const std::uint64_t n = r.Count("number of points", 51);
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::string rec = "point " + std::to_string(i + 1) + " of " + std::to_string(n);
    r.SetRecord(rec);
    Point3D p;
    p.id = r.Read<std::uint64_t>("POINT3D_ID");
    if (p.id > std::uint64_t(INT64_MAX))
      r.Fail("POINT3D_ID " + std::to_string(p.id) + " is out of range");
    r.SetRecord(rec + " (POINT3D_ID " + std::to_string(p.id) + ")");
    for (int k = 0; k < 3; ++k)
      p.xyz[k] = r.Double("XYZ");
    p.r = r.Read<std::uint8_t>("R");
    p.g = r.Read<std::uint8_t>("G");
    p.b = r.Read<std::uint8_t>("B");
    p.error = r.Double("ERROR");
    const std::uint64_t len = r.Count("track length", 8);
    for (std::uint64_t k = 0; k < len; ++k) {
      TrackElement e;
      e.image_id = r.Read<std::uint32_t>("IMAGE_ID");
      e.point2D_idx = r.Read<std::uint32_t>("POINT2D_IDX");
      p.track.push_back(e);
    }
    m->point_where[p.id] =
        path.string() + ": " + rec + " (POINT3D_ID " + std::to_string(p.id) + ")";
    if (!m->points3D.emplace(p.id, p).second)
      r.Fail("point " + std::to_string(p.id) + " is defined twice");
  }
  r.ExpectEnd();
}

// Cross-references: tracks first (their image and observation), then each image's camera and
// each observation's point.
void Validate(const Model& m) {
  for (const auto& [id, p] : m.points3D) {
    const std::string& where = m.point_where.at(id);
    std::set<std::uint32_t> seen;
    for (const TrackElement& e : p.track) {
      auto it = m.images.find(e.image_id);
      if (it == m.images.end())
        throw InputError(where + ": the track of point " + std::to_string(id) + " names image " +
                         std::to_string(e.image_id) + ", which the images file does not define");
      if (e.point2D_idx >= it->second.points2D.size())
        throw InputError(where + ": the track of point " + std::to_string(id) +
                         " names observation " + std::to_string(e.point2D_idx) + " of image " +
                         std::to_string(e.image_id) + ", which has " +
                         std::to_string(it->second.points2D.size()) + " (POINT2D_IDX is 0-based)");
      if (it->second.points2D[e.point2D_idx].point3D_id != std::int64_t(id))
        throw InputError(where + ": the track of point " + std::to_string(id) +
                         " names observation " + std::to_string(e.point2D_idx) + " of image " +
                         std::to_string(e.image_id) + ", which " + m.image_where.at(e.image_id) +
                         " gives to point " +
                         std::to_string(it->second.points2D[e.point2D_idx].point3D_id));
      if (!seen.insert(e.image_id).second)
        throw InputError(where + ": point " + std::to_string(id) + " is observed twice in image " +
                         std::to_string(e.image_id) + " (a scene point has one position per view)");
    }
  }
  for (const auto& [id, im] : m.images) {
    const std::string& where = m.image_where.at(id);
    if (!m.cameras.count(im.camera_id))
      throw InputError(where + ": image " + std::to_string(id) + " names camera " +
                       std::to_string(im.camera_id) + ", which the cameras file does not define");
    if (im.name.empty()) throw InputError(where + ": image " + std::to_string(id) + " has no NAME");
    for (size_t k = 0; k < im.points2D.size(); ++k) {
      const Point2D& p = im.points2D[k];
      if (p.point3D_id == kInvalidPoint3D) continue;
      auto it = m.points3D.find(std::uint64_t(p.point3D_id));
      if (it == m.points3D.end())
        throw InputError(where + ": observation " + std::to_string(k) + " of image " +
                         std::to_string(id) + " names point " + std::to_string(p.point3D_id) +
                         ", which the points3D file does not define");
      bool listed = false;
      for (const TrackElement& e : it->second.track)
        listed = listed || (e.image_id == id && e.point2D_idx == k);
      if (!listed)
        throw InputError(where + ": observation " + std::to_string(k) + " of image " +
                         std::to_string(id) + " names point " + std::to_string(p.point3D_id) +
                         ", whose track (" + m.point_where.at(it->first) + ") does not list it");
    }
  }
}

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

template <class T>
void Put(std::string* out, T v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

}  // namespace

int NumParams(const std::string& model) {
  for (const ModelInfo& m : kModels)
    if (model == m.name) return m.params;
  return -1;
}
std::string ModelName(int model_id) {
  for (const ModelInfo& m : kModels)
    if (model_id == m.id) return m.name;
  return {};
}
int ModelId(const std::string& model) {
  for (const ModelInfo& m : kModels)
    if (model == m.name) return m.id;
  return -1;
}

Model ReadModel(const fs::path& dir, Format format, Format* used) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(dir.string() +
                     ": not a directory (expected a COLMAP sparse model: cameras, images and "
                     "points3D as .txt or .bin)");
  const auto all = [&](const char* ext) {
    for (const char* f : {"cameras", "images", "points3D"})
      if (!fs::is_regular_file(dir / (std::string(f) + ext), ec)) return false;
    return true;
  };
  if (format == Format::kAuto) {
    if (all(".bin"))
      format = Format::kBinary;
    else if (all(".txt"))
      format = Format::kText;
    else
      throw InputError(dir.string() +
                       ": no complete COLMAP model (accepted: cameras.txt, images.txt and "
                       "points3D.txt, or cameras.bin, images.bin and points3D.bin; a model "
                       "folder such as sparse/0)");
  }
  const char* ext = format == Format::kBinary ? ".bin" : ".txt";
  for (const char* f : {"cameras", "images", "points3D"})
    if (!fs::is_regular_file(dir / (std::string(f) + ext), ec))
      throw InputError((dir / (std::string(f) + ext)).string() + ": missing");
  Model m;
  if (format == Format::kBinary) {
    ReadCamerasBinary(dir / "cameras.bin", &m);
    ReadImagesBinary(dir / "images.bin", &m);
    ReadPointsBinary(dir / "points3D.bin", &m);
  } else {
    ReadCamerasText(dir / "cameras.txt", &m);
    ReadImagesText(dir / "images.txt", &m);
    ReadPointsText(dir / "points3D.txt", &m);
  }
  Validate(m);
  if (used) *used = format;
  return m;
}

void WriteModelText(const Model& m, const fs::path& dir) {
  fs::create_directories(dir);
  std::string cams =
      "# Camera list with one line of data per camera:\n"
      "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
      "# Number of cameras: " +
      std::to_string(m.cameras.size()) + "\n";
  for (const auto& [id, c] : m.cameras) {
    cams += std::to_string(id) + " " + c.model + " " + std::to_string(c.width) + " " +
            std::to_string(c.height);
    for (double p : c.params)
      cams += " " + Num(p);
    cams += "\n";
  }
  WriteFileAtomic(dir / "cameras.txt", cams);
  std::string ims =
      "# Image list with two lines of data per image:\n"
      "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
      "# Number of images: " +
      std::to_string(m.images.size()) + "\n";
  for (const auto& [id, im] : m.images) {
    ims += std::to_string(id);
    for (int k = 0; k < 4; ++k)
      ims += " " + Num(im.qvec[k]);
    for (int k = 0; k < 3; ++k)
      ims += " " + Num(im.tvec[k]);
    ims += " " + std::to_string(im.camera_id) + " " + im.name + "\n";
    for (size_t k = 0; k < im.points2D.size(); ++k) {
      const Point2D& p = im.points2D[k];
      ims += (k ? " " : "") + Num(p.x) + " " + Num(p.y) + " " + std::to_string(p.point3D_id);
    }
    ims += "\n";
  }
  WriteFileAtomic(dir / "images.txt", ims);
  std::string pts =
      "# 3D point list with one line of data per point:\n"
      "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
      "# Number of points: " +
      std::to_string(m.points3D.size()) + "\n";
  for (const auto& [id, p] : m.points3D) {
    pts += std::to_string(id) + " " + Num(p.xyz.x()) + " " + Num(p.xyz.y()) + " " + Num(p.xyz.z()) +
           " " + std::to_string(p.r) + " " + std::to_string(p.g) + " " + std::to_string(p.b) + " " +
           Num(p.error);
    for (const TrackElement& e : p.track)
      pts += " " + std::to_string(e.image_id) + " " + std::to_string(e.point2D_idx);
    pts += "\n";
  }
  WriteFileAtomic(dir / "points3D.txt", pts);
}

void WriteModelBinary(const Model& m, const fs::path& dir) {
  fs::create_directories(dir);
  std::string cams;
  Put<std::uint64_t>(&cams, m.cameras.size());
  for (const auto& [id, c] : m.cameras) {
    Put<std::uint32_t>(&cams, id);
    Put<std::int32_t>(&cams, ModelId(c.model));
    Put<std::uint64_t>(&cams, c.width);
    Put<std::uint64_t>(&cams, c.height);
    for (double p : c.params)
      Put<double>(&cams, p);
  }
  WriteFileAtomic(dir / "cameras.bin", cams);
  std::string ims;
  Put<std::uint64_t>(&ims, m.images.size());
  for (const auto& [id, im] : m.images) {
    Put<std::uint32_t>(&ims, id);
    for (int k = 0; k < 4; ++k)
      Put<double>(&ims, im.qvec[k]);
    for (int k = 0; k < 3; ++k)
      Put<double>(&ims, im.tvec[k]);
    Put<std::uint32_t>(&ims, im.camera_id);
    ims += im.name;
    ims += '\0';
    Put<std::uint64_t>(&ims, im.points2D.size());
    for (const Point2D& p : im.points2D) {
      Put<double>(&ims, p.x);
      Put<double>(&ims, p.y);
      Put<std::uint64_t>(
          &ims, p.point3D_id == kInvalidPoint3D ? UINT64_MAX : std::uint64_t(p.point3D_id));
    }
  }
  WriteFileAtomic(dir / "images.bin", ims);
  std::string pts;
  Put<std::uint64_t>(&pts, m.points3D.size());
  for (const auto& [id, p] : m.points3D) {
    Put<std::uint64_t>(&pts, id);
    for (int k = 0; k < 3; ++k)
      Put<double>(&pts, p.xyz[k]);
    Put<std::uint8_t>(&pts, p.r);
    Put<std::uint8_t>(&pts, p.g);
    Put<std::uint8_t>(&pts, p.b);
    Put<double>(&pts, p.error);
    Put<std::uint64_t>(&pts, p.track.size());
    for (const TrackElement& e : p.track) {
      Put<std::uint32_t>(&pts, e.image_id);
      Put<std::uint32_t>(&pts, e.point2D_idx);
    }
  }
  WriteFileAtomic(dir / "points3D.bin", pts);
}

}  // namespace sv::colmap
