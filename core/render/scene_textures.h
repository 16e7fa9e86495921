// A scene's source images as GL textures, uploaded once (not per request) into a GlShareGroup so
// every render worker of the group samples the same textures: all when the scene is loaded, or
// each the first time a render uses it (OnFirstUse: a scene of many views whose requests use a
// few of them).
//
// Texel memory keeps the image's byte order: a BGR image is stored as if it were RGB, so the
// renderer's readback comes out in the same B, G, R order as the scene's cv::Mat pixels with no
// swizzle anywhere (the renderer does no colour maths that could tell the channels apart). Grey
// images become one-channel textures read as (g, g, g).
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <vector>

#include "core/render/gl_context.h"
#include "core/render/gl_objects.h"
#include "core/scene/scene.h"

namespace sv::render {

struct TextureUploadOptions {
  // Build the mip chain at upload so trilinear/anisotropic filtering (renderer.h) is available;
  // costs a third more texture memory and the glGenerateMipmap time once per scene.
  bool mipmaps = true;
};

struct SourceTexture {
  GlTexture texture;
  int width = 0;
  int height = 0;
  int channels = 0;  // 1 (grey) or 3 (colour) as uploaded.
  bool has_mipmaps = false;
  std::size_t gl_bytes = 0;  // Estimated driver memory (colour is stored as RGBA8).
};

class SceneTextures {
 public:
  // Uploads `images` (8-bit, 1, 3 or 4 channels; alpha is ignored) in order through the group's
  // resource context; callable from any thread. Throws sv::InputError for an empty, non-8-bit or
  // too large image (naming its index and size), GlError for driver failures.
  static std::shared_ptr<const SceneTextures> Upload(std::shared_ptr<GlShareGroup> group,
                                                     const std::vector<cv::Mat>& images,
                                                     const TextureUploadOptions& options = {});
  // Every view of `scene` (its decoded `pixels`), view i -> texture i.
  static std::shared_ptr<const SceneTextures> Upload(std::shared_ptr<GlShareGroup> group,
                                                     const Scene& scene,
                                                     const TextureUploadOptions& options = {});

  // The same textures, each uploaded by the first view() that asks for it (from any thread, a
  // render worker's among them: the upload runs in the resource context and is finished before
  // view() returns). The images are kept (cv::Mat shares their pixels) until then. Checks now
  // what Upload would refuse, so that a bad image fails the load and not a request.
  static std::shared_ptr<const SceneTextures> OnFirstUse(std::shared_ptr<GlShareGroup> group,
                                                         const Scene& scene,
                                                         const TextureUploadOptions& options = {});

  // Deletes the textures through the group's resource context (any thread).
  ~SceneTextures();
  SceneTextures(const SceneTextures&) = delete;
  SceneTextures& operator=(const SceneTextures&) = delete;

  std::size_t size() const { return views_.size(); }
  // Throws sv::InputError when `view` is not an index of an image.
  const SourceTexture& view(int view) const;
  // Of the textures uploaded so far.
  std::size_t gl_bytes() const;
  int uploaded() const;
  const GlShareGroup& group() const { return *group_; }

 private:
  SceneTextures() = default;
  std::shared_ptr<GlShareGroup> group_;
  mutable std::vector<SourceTexture> views_;
  // OnFirstUse: the images still to upload, and per view whether it is.
  TextureUploadOptions options_;
  mutable std::vector<cv::Mat> pending_;
  std::unique_ptr<std::once_flag[]> once_;
  std::unique_ptr<std::atomic<bool>[]> ready_;
};

}  // namespace sv::render
