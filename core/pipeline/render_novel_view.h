// The GL end of the per-request chain (paper section 4, stage 6): a NovelViewPlan drawn by the
// renderer (core/render), debug overlays on request (Fig. 8 uncertainty polygons, Fig. 11 gap and
// overlap maps, the triangle wireframe, epipolar lines) and the encoded image (core/codec), with
// the per-stage times that the report and the HTTP Server-Timing header carry.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/codec/codec.h"
#include "core/pipeline/novel_view.h"
#include "core/render/hole_fill.h"
#include "core/render/overlay.h"
#include "core/render/renderer.h"
#include "core/render/scene_textures.h"

namespace sv {

struct NovelViewOutputOptions {
  render::RenderOptions render;
  // Fill disocclusion holes from the background beside them (core/render/hole_fill.h).
  bool fill_holes = true;
  render::HoleFillOptions hole_fill;
  render::OverlaySet overlay;
  codec::EncodeOptions encode;
  bool encode_image = true;  // false: stop after readback (and overlays).
};

struct RenderedNovelView {
  cv::Mat bgra;                     // CV_8UC4 readback, overlays drawn.
  std::vector<std::uint8_t> bytes;  // Encoded (when requested).
  TimingList timing_ms;             // "draw", "readback", "overlay" (when drawn), "encode".
  render::RenderStats stats;
  // Overlay figures (when the gap overlay ran): pixels painted as gap / overlap, all sources.
  int gap_pixels = 0;
  int overlap_pixels = 0;
  int filled_pixels = 0;  // Disocclusion fill.
};

// The interactive request mode (`"interactive": true`, `render --interactive`): the settings of a
// frame shown while the user moves, where latency matters more than antialiased edges. No MSAA
// (one sample per pixel: the draw and resolve of 4 samples is most of the draw on llvmpipe) and
// plain bilinear lookups (no mipmap level selection). Measured on the leave-one-out scenes
// (`sparseview eval --interactive`): demo -0.02 dB, 5-view occlusion scene -0.09 dB mean PSNR.
// JPEG quality kInteractiveJpegQuality where the request does not give one.
inline constexpr int kInteractiveJpegQuality = 75;
void UseInteractiveSettings(NovelViewOutputOptions* options);

// Throws what Renderer::Render and EncodeImage throw (InputError for bad options, GlError).
RenderedNovelView RenderNovelView(render::Renderer& renderer, const render::SceneTextures& textures,
                                  const NovelViewPlan& plan,
                                  const NovelViewOutputOptions& options = {});

}  // namespace sv
