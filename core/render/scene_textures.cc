#include "core/render/scene_textures.h"

#include <string>

#include "core/util/error.h"

namespace sv::render {
namespace {

void CheckImage(const GlContextInfo& info, const cv::Mat& image, size_t index) {
  const std::string what = "source image " + std::to_string(index);
  if (image.empty()) throw InputError(what + " is empty (not decoded?)");
  if (image.depth() != CV_8U || image.channels() < 1 || image.channels() > 4 ||
      image.channels() == 2) {
    throw InputError(what + " has OpenCV type " + std::to_string(image.type()) +
                     "; accepted: 8-bit grey, BGR or BGRA");
  }
  if (image.cols > info.max_texture_size || image.rows > info.max_texture_size) {
    throw InputError(what + " is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                     "; this GL (" + info.renderer + ") accepts at most " +
                     std::to_string(info.max_texture_size) + " pixels a side");
  }
}

SourceTexture UploadOne(const GlContextInfo& info, const cv::Mat& image, size_t index,
                        const TextureUploadOptions& options) {
  const std::string what = "source image " + std::to_string(index);
  CheckImage(info, image, index);
  const GlApi& gl = CurrentGl();
  SourceTexture t;
  t.width = image.cols;
  t.height = image.rows;
  t.channels = image.channels() == 1 ? 1 : 3;
  t.texture = GlTexture::Create();
  gl.BindTexture(GL_TEXTURE_2D, t.texture.id());

  cv::Mat pixels = image;
  GLenum internal_format = GL_R8, format = GL_RED;
  if (image.channels() == 3) internal_format = GL_RGBA8, format = GL_RGB;
  if (image.channels() == 4) internal_format = GL_RGBA8, format = GL_RGBA;
  if (image.step[0] % image.elemSize() != 0) pixels = image.clone();
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl.PixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(pixels.step[0] / pixels.elemSize()));
  gl.TexImage2D(GL_TEXTURE_2D, 0, static_cast<GLint>(internal_format), t.width, t.height, 0, format,
                GL_UNSIGNED_BYTE, pixels.data);
  gl.PixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  if (t.channels == 1) {
    const GLint swizzle[4] = {GL_RED, GL_RED, GL_RED, GL_ONE};
    gl.TexParameteriv(GL_TEXTURE_2D, GL_TEXTURE_SWIZZLE_RGBA, swizzle);
  } else {
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_SWIZZLE_A, GL_ONE);
  }
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  double bytes = static_cast<double>(t.width) * t.height * (t.channels == 1 ? 1 : 4);
  if (options.mipmaps) {
    gl.GenerateMipmap(GL_TEXTURE_2D);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    t.has_mipmaps = true;
    bytes *= 4.0 / 3.0;
  } else {
    // Without this the default minification filter needs mipmaps and the texture would be
    // incomplete (sampling returns black).
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
  }
  t.gl_bytes = static_cast<size_t>(bytes);
  gl.BindTexture(GL_TEXTURE_2D, 0);
  CheckGlError(("uploading " + what).c_str());
  return t;
}

}  // namespace

std::shared_ptr<const SceneTextures> SceneTextures::Upload(std::shared_ptr<GlShareGroup> group,
                                                           const std::vector<cv::Mat>& images,
                                                           const TextureUploadOptions& options) {
  std::shared_ptr<SceneTextures> result(new SceneTextures());
  result->group_ = std::move(group);
  result->group_->WithResourceContext([&] {
    try {
      for (size_t i = 0; i < images.size(); ++i) {
        result->views_.push_back(UploadOne(result->group_->info(), images[i], i, options));
      }
      // Other contexts of the group see the texels only once this context's commands are done.
      CurrentGl().Finish();
    } catch (...) {
      result->views_.clear();  // Deleted while the resource context is still current.
      throw;
    }
  });
  return result;
}

std::shared_ptr<const SceneTextures> SceneTextures::Upload(std::shared_ptr<GlShareGroup> group,
                                                           const Scene& scene,
                                                           const TextureUploadOptions& options) {
  std::vector<cv::Mat> images;
  images.reserve(scene.views.size());
  for (const SceneView& v : scene.views)
    images.push_back(v.pixels);
  return Upload(std::move(group), images, options);
}

std::shared_ptr<const SceneTextures> SceneTextures::OnFirstUse(
    std::shared_ptr<GlShareGroup> group, const Scene& scene, const TextureUploadOptions& options) {
  std::shared_ptr<SceneTextures> result(new SceneTextures());
  result->group_ = std::move(group);
  result->options_ = options;
  const size_t n = scene.views.size();
  for (size_t i = 0; i < n; ++i) {
    CheckImage(result->group_->info(), scene.views[i].pixels, i);
    result->pending_.push_back(scene.views[i].pixels);
  }
  result->views_.resize(n);
  result->once_ = std::make_unique<std::once_flag[]>(n);
  result->ready_ = std::make_unique<std::atomic<bool>[]>(n);
  return result;
}

SceneTextures::~SceneTextures() {
  if (!group_ || views_.empty()) return;
  try {
    group_->WithResourceContext([&] { views_.clear(); });
  } catch (...) {
    // Making the resource context current failed: the textures leak (counted by
    // LeakedGlObjects) rather than throwing from a destructor.
    views_.clear();
  }
}

const SourceTexture& SceneTextures::view(int view) const {
  if (view < 0 || static_cast<size_t>(view) >= views_.size()) {
    throw InputError("source view " + std::to_string(view) + " has no texture; the scene has " +
                     std::to_string(views_.size()) + " views");
  }
  const size_t i = static_cast<size_t>(view);
  if (!once_) return views_[i];
  std::call_once(once_[i], [&] {
    group_->WithResourceContext([&] {
      // Written once, here, before call_once lets any reader through.
      views_[i] = UploadOne(group_->info(), pending_[i], i, options_);
      CurrentGl().Finish();
    });
    pending_[i].release();
    ready_[i].store(true, std::memory_order_release);
  });
  return views_[i];
}

size_t SceneTextures::gl_bytes() const {
  size_t total = 0;
  for (size_t i = 0; i < views_.size(); ++i)
    if (!ready_ || ready_[i].load(std::memory_order_acquire)) total += views_[i].gl_bytes;
  return total;
}

int SceneTextures::uploaded() const {
  int n = 0;
  for (size_t i = 0; i < views_.size(); ++i)
    n += !ready_ || ready_[i].load(std::memory_order_acquire);
  return n;
}

}  // namespace sv::render
