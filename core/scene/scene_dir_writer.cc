#include "core/scene/scene_dir_writer.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "core/util/fs.h"

namespace sv {
namespace fs = std::filesystem;
namespace {

// `out` made absolute and without a trailing slash, so that parent_path() is the real parent.
fs::path Normalize(const fs::path& out) {
  fs::path p = fs::absolute(out).lexically_normal();
  if (p.filename().empty() && p.has_parent_path()) p = p.parent_path();
  return p;
}

fs::path MakeTempDir(const fs::path& parent, const std::string& base, const char* tag) {
  std::string tmpl = (parent / ("." + base + tag + "XXXXXX")).string();
  // Failing here means the --out location is unusable (permissions, read-only): bad input.
  if (!::mkdtemp(tmpl.data()))
    throw InputError("cannot create a temporary directory in " + parent.string() +
                     " (next to "
                     "the output directory): " +
                     std::strerror(errno));
  // mkdtemp makes it 0700; a scene directory gets the usual permissions.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::chmod(tmpl.c_str(), 0777 & ~mask);
  return tmpl;
}

void Rename(const fs::path& from, const fs::path& to) {
  if (::rename(from.c_str(), to.c_str()) != 0)
    throw std::runtime_error("cannot rename " + from.string() + " to " + to.string() + ": " +
                             std::strerror(errno));
}

}  // namespace

void CheckSceneDirTarget(const fs::path& out_arg, const SceneDirWriteOptions& options) {
  const fs::path out = Normalize(out_arg);
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(out, ec);
  if (!fs::exists(st)) return;
  if (!fs::is_directory(st))
    throw InputError(out_arg.string() +
                     ": exists and is not a directory (accepted for --out: a "
                     "new path, an empty directory, or an existing scene directory with --force)");
  if (fs::is_empty(out, ec)) return;
  if (!options.force)
    throw InputError(out_arg.string() +
                     ": already exists and is not empty; pass --force to "
                     "replace the scene in it, or choose another --out");
  if (!fs::exists(out / "scene.json", ec))
    throw InputError(out_arg.string() +
                     ": is a non-empty directory without scene.json; refusing "
                     "to replace it even with --force (it does not look like a scene directory)");
}

void WriteSceneDirAtomic(const Scene& scene, const std::vector<fs::path>& image_sources,
                         const fs::path& out_arg, const SceneDirWriteOptions& options) {
  std::vector<SceneImageSource> images;
  for (const fs::path& f : image_sources)
    images.push_back({f, {}});
  WriteSceneDirAtomic(scene, images, out_arg, options);
}

void WriteSceneDirAtomic(const Scene& scene, const std::vector<SceneImageSource>& image_sources,
                         const fs::path& out_arg, const SceneDirWriteOptions& options) {
  if (image_sources.size() != scene.views.size())
    throw std::logic_error("WriteSceneDirAtomic: " + std::to_string(image_sources.size()) +
                           " images for " + std::to_string(scene.views.size()) + " views");
  CheckSceneDirTarget(out_arg, options);
  const fs::path out = Normalize(out_arg);
  const fs::path parent = out.parent_path();
  const std::string base = out.filename().string();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec)
    throw InputError(out_arg.string() + ": cannot create the parent directory " + parent.string() +
                     ": " + ec.message());

  const fs::path tmp = MakeTempDir(parent, base, ".tmp-");
  fs::path old;  // Where the replaced scene waits until the new one is in place.
  try {
    for (size_t i = 0; i < scene.views.size(); ++i) {
      const std::string& rel = scene.views[i].image;
      if (!IsRelativeInside(rel))
        throw std::logic_error("view " + std::to_string(i) + " image \"" + rel +
                               "\" is not a path inside the scene directory");
      const fs::path dst = tmp / rel;
      fs::create_directories(dst.parent_path());
      const SceneImageSource& src = image_sources[i];
      // Byte for byte, fsynced.
      WriteFileAtomic(dst, src.file.empty() ? src.bytes : ReadFile(src.file));
    }
    WriteFileAtomic(tmp / "scene.json", SceneToJson(scene).dump(1) + "\n");
    try {
      LoadScene(tmp);
    } catch (const InputError& e) {
      throw InputError(std::string("the imported scene does not pass validation: ") + e.what(),
                       e.field());
    }

    const fs::file_status st = fs::symlink_status(out, ec);
    if (fs::exists(st)) {
      // Checked again: the target may have changed while we worked.
      CheckSceneDirTarget(out_arg, options);
      if (fs::is_empty(out, ec)) {
        fs::remove(out);
      } else {
        old = MakeTempDir(parent, base, ".old-");
        fs::remove(old);  // rename() wants the name free (or an empty directory on Linux).
        Rename(out, old);
      }
    }
    try {
      Rename(tmp, out);
    } catch (...) {
      if (!old.empty()) {
        std::error_code ec2;
        fs::rename(old, out, ec2);  // Put the old scene back.
        old.clear();
      }
      throw;
    }
    SyncDirectory(parent);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  if (!old.empty()) {
    std::error_code ec;
    fs::remove_all(old, ec);  // Best effort: the new scene is already in place.
  }
}

}  // namespace sv
