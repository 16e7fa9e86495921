// Draws a RenderPlan: every triangle is filled from its source image through its exact 2-D
// homography (paper section 5.1, eq. (2); stage 6 "triangle filling" of section 4), not an affine
// approximation. Each vertex carries q_i = T_src * src_from_dst * (dst_i, 1), T_src mapping source
// pixels to texture coordinates (gl_convention.h); q is affine in screen space, so interpolating
// it `noperspective` and dividing per fragment, uv = q.xy / q.z, evaluates the homography exactly
// at every fragment. Within a source, triangles are drawn in the plan's painter's order (the
// visibility-compatible order of section 5.3.2): later triangles overwrite earlier ones.
//
// Combining several sources (Fig. 14 j), selectable so that benchmarks can compare them:
//  * kBlend (default): every source is drawn into its own layer (its triangles in painter's
//    order); per pixel the layers are averaged with weights coverage x quality. Two sources that
//    see the same surface carry independent registration noise, so their average is nearer the
//    truth than either; where they disagree (a surface one of them does not see) it ghosts
//    instead of showing one wrong picture. Measured on leave-one-out renders of synthetic scenes
//    that the reported figures do not use (house, 5 views, 1 px noise, each view from its
//    neighbours: 25.0 -> 26.2 dB; house-occluded, 4 views, 0.25 px, each view from the others:
//    24.4 -> 24.9 dB, gross errors 3.0 -> 2.8%), against kBestQuality. Gating the average by
//    colour agreement with the best layer, or sharpening the weights (quality^p), measured worse
//    on the same scenes. One pass: each source's topmost triangle per sample (the stencil, as for
//    kBestQuality) adds (w rgb, w) and its coverage into float buffers by additive blending; the
//    MSAA resolve averages them and a full-screen pass divides (w = the fragment's quality).
//  * kBestQuality: per sample (MSAA), the source whose topmost triangle there has the highest
//    quality wins; sources that do not cover the sample fill it (the gaps of Fig. 11 f, g), and
//    antialiased seams mix the covering sources sample by sample. Quality = the plan's
//    PlanTriangle::quality (mesh module: uncertainty, foreshortening), times, when
//    weight_by_sampling is on, min(1, s) with s = |det d(src)/d(dst)| the source pixels per novel
//    pixel at that fragment (|det H| / w^3): a source that magnifies has less detail to give.
//    One pass into one multisample buffer: each source's triangles are drawn in reverse painter's
//    order under a stencil test that lets only the first (= topmost) triangle of a source touch a
//    sample, and a depth test on 1 / (2 + quality) that keeps the best source so far. It never
//    mixes two sources' pixels inside a surface (no ghosts, but every registration error shows).
//    With depth keys (RenderOptions::depth_test and a plan whose triangles have depth), the test
//    is on projective depth between sources first: the nearest surface wins, the better-sampled
//    source within the plan's depth tolerance.
//  * kSourcePriority: sources ranked once by their area-weighted mean triangle quality fill the
//    buffer best first (a stencil test lets a source write only samples no better source has
//    covered; its own triangles still overwrite each other in painter's order). Coarsest: a whole
//    source wins, not a triangle. A baseline.

// Texture filtering: mipmaps are on by default because under strong perspective the warp minifies
// the source by large factors and plain bilinear aliases (measured on white noise at 4x
// minification: RMS error vs. the area average 32 grey levels bilinear, 1.1 trilinear). kAuto
// (default) is kAnisotropic (trilinear + up to 16x anisotropy, which keeps the sharp direction of
// a foreshortened plane) on GPUs and kTrilinear on software rasterizers: llvmpipe's anisotropic
// filter blurs even at a 1:1 mapping (one texel spreads over 3x3 pixels, measured), which would
// cost sharpness in the common case of a novel view close to a source. Where the warp magnifies,
// every mode is the same bilinear lookup. kBilinear samples exactly as
// cv::warpPerspective(INTER_LINEAR) does (the exactness test). kNearest fetches the one texel under
// the fragment: for label images (the visibility test renders facet ids through the real
// composition), never for photographs.
//
// Output: straight (not premultiplied) alpha, 0 where no triangle covers a pixel; MSAA (4x by
// default) antialiases triangle edges, so edge pixels get fractional alpha.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/plan/render_plan.h"
#include "core/render/gl_context.h"
#include "core/render/gl_objects.h"
#include "core/render/scene_textures.h"

namespace sv::render {

enum class Composition { kBestQuality, kBlend, kSourcePriority };
enum class TextureFilter { kAuto, kBilinear, kTrilinear, kAnisotropic, kNearest };

// "best" | "blend" | "priority"; throws sv::InputError naming `field` otherwise.
Composition ParseComposition(const std::string& text, const std::string& field = "composition");
const char* CompositionName(Composition composition);
// "auto" | "bilinear" | "trilinear" | "anisotropic" | "nearest".
TextureFilter ParseTextureFilter(const std::string& text, const std::string& field = "filter");
const char* TextureFilterName(TextureFilter filter);

// Sources per plan (8-bit stencil ids).
inline constexpr int kMaxSources = 255;

struct RenderOptions {
  Composition composition = Composition::kBlend;
  int msaa_samples = 4;  // 1 = off; clamped to GL_MAX_SAMPLES.
  // kTrilinear/kAnisotropic fall back to kBilinear for textures uploaded without mipmaps, and
  // kAnisotropic to kTrilinear without the anisotropic extension.
  TextureFilter filter = TextureFilter::kAuto;
  float max_anisotropy = 16.0f;
  bool weight_by_sampling = true;  // See kBestQuality above.
  // kBlend: each fragment weighs (quality / the plan's best quality)^blend_power; 1 = in
  // proportion to quality, larger values approach kBestQuality.
  float blend_power = 1.0f;
  // kBestQuality with a plan that has depth keys (PlanTriangle::depth_px): the sample goes to the
  // nearest surface, and among surfaces within the plan's depth tolerance to the best quality.
  bool depth_test = true;
  // kBestQuality: only each source's topmost triangle (painter's order) competes for a sample.
  bool topmost_per_source = true;
  // Also read back the depth keys (RenderResult::depth), for the disocclusion fill.
  bool read_depth = false;
};

struct RenderTiming {
  double vertices_ms = 0.0;  // Building and uploading the vertex buffer.
  double draw_ms = 0.0;      // All GL work up to glFinish (layers, resolve, composition).
  double readback_ms = 0.0;  // glReadPixels into the result.
};

struct RenderStats {
  int sources = 0;
  int triangles_drawn = 0;
  // Triangles dropped because the homography sends a vertex to the other side of the source's
  // line at infinity (w changes sign: the triangle crosses the vanishing line) or is not finite.
  int triangles_skipped = 0;
  int msaa_samples = 0;                             // As used, after clamping.
  TextureFilter filter = TextureFilter::kBilinear;  // As used: kAuto resolved, after fall-backs.
};

struct RenderResult {
  // CV_8UC4, plan.width x plan.height, row 0 = image row 0. Channels in the scene images' byte
  // order (B, G, R for OpenCV colour images; g, g, g for grey), then alpha.
  cv::Mat bgra;
  // With RenderOptions::read_depth and more than one source (kBestQuality, kSourcePriority): the
  // depth buffer at pixel centres, CV_32F in [0, 1] (with depth keys: 0 nearest, 1 nothing drawn),
  // row 0 = image row 0; empty otherwise.
  cv::Mat depth;
  RenderTiming timing;
  RenderStats stats;
};

// Per-context renderer: programs, buffers and framebuffers of one GL context. Use it on the thread
// where that context is current (every call makes it current for its duration).
class Renderer {
 public:
  explicit Renderer(GlContext& context);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Throws sv::InputError for a plan this cannot draw (size 0 or above the GL limits, a source
  // view without texture, more than kMaxSources sources),
  // std::logic_error when `textures` belong to another share group, GlError for driver failures.
  RenderResult Render(const RenderPlan& plan, const SceneTextures& textures,
                      const RenderOptions& options = {});

  // Per source of the plan (same order): CV_8U, how many of its triangles cover each pixel centre
  // (single-sampled with GL's fill rule, so a shared edge counts once; saturates at 255). Input to
  // the gap/overlap overlay (overlay.h).
  std::vector<cv::Mat> CoverageCounts(const RenderPlan& plan);

  GlContext& context() const { return context_; }

  struct Impl;

 private:
  GlContext& context_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sv::render
