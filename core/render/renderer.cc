#include "core/render/renderer.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <string>

#include "core/render/gl_convention.h"
#include "core/util/error.h"

namespace sv::render {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// One vertex of a plan triangle as the draw program reads it.
struct Vertex {
  float ndc[2];   // Position, NdcFromPixel * (dst, 1).
  float q[3];     // Homogeneous texture coordinate, TexcoordFromPixel * H * (dst, 1).
  float quality;  // PlanTriangle::quality (flat).
  float det;      // det(H) for H scaled like q, so |det| / q.z^3 = source px per novel px.
  float depth;    // PlanTriangle::depth_px (affine in screen space), or the plan's far key.
};
static_assert(sizeof(Vertex) == 8 * sizeof(float));

constexpr GLuint kAttribNdc = 0, kAttribQ = 1, kAttribQuality = 2, kAttribDet = 3, kAttribDepth = 4;

const char* kDrawVertex = R"(
in vec2 ndc;
in vec3 q_in;
in float quality_in;
in float det_in;
in float depth_in;
// noperspective: q is affine in window coordinates, so linear interpolation in screen space is the
// exact homography. Not `centroid`: a pixel on an edge shared by two triangles of one plane must
// be sampled at its centre by both, or the MSAA resolve mixes two off-centre samples and every
// internal edge of a tessellated face shows as a seam (the exactness test covers the diagonal).
noperspective out vec3 q;
noperspective out float depth_px;
flat out float quality;
flat out float det;
void main() {
  gl_Position = vec4(ndc, 0.0, 1.0);
  q = q_in;
  depth_px = depth_in;
  quality = quality_in;
  det = det_in;
}
)";

const char* kDrawFragment = R"(
uniform sampler2D source;
uniform bool weight_by_sampling;
// kBlend: out 0 = (w * rgb, w) with w = the fragment's quality (added up over the sources by
// additive blending), out 1 = coverage.
uniform bool accumulate;
uniform float blend_power;
// Depth keys (kBestQuality with a plan that has depth): key = (depth_px + tolerance_px * (1 -
// quality) - depth_lo) * depth_scale, in [0, 1], less is nearer.
uniform bool depth_keys;
uniform float depth_lo;
uniform float depth_scale;
uniform float tolerance_px;
uniform float quality_ref;  // The plan's best triangle quality: qualities count relative to it.
noperspective in vec3 q;
noperspective in float depth_px;
flat in float quality;
flat in float det;
out vec4 color;
out vec4 quality_out;
void main() {
  color = vec4(texture(source, q.xy / q.z).rgb, 1.0);
  // Source pixels per novel pixel at this fragment: |det J| = |det H| / w^3 for a homography.
  float density = abs(det) / (q.z * q.z * q.z);
  float q_fragment = weight_by_sampling ? quality * min(density, 1.0) : quality;
  quality_out = vec4(q_fragment);
  if (accumulate) {
    float w = max(pow(max(q_fragment, 0.0) / quality_ref, blend_power), 1e-6);
    color = vec4(w * color.rgb, w);
    quality_out = vec4(1.0);
  }
  if (depth_keys) {
    float key = depth_px + tolerance_px * (1.0 - clamp(q_fragment / quality_ref, 0.0, 1.0));
    gl_FragDepth = clamp((key - depth_lo) * depth_scale, 0.0, 1.0);
  } else {
    gl_FragDepth = 1.0 / (2.0 + max(q_fragment, 0.0));  // kBestQuality: less is better, < 1.
  }
}
)";

// One source (no composition between sources): the fill alone, with nothing the composition
// needs (no quality, no depth key, one colour output); kDrawVertex feeds it. On llvmpipe the
// shader's arithmetic and the depth write are a quarter of the fill's cost (sv_render_bench
// GlAgainstOpenCv).
const char* kFillFragment = R"(
uniform sampler2D source;
noperspective in vec3 q;
out vec4 color;
void main() { color = vec4(texture(source, q.xy / q.z).rgb, 1.0); }
)";

// A full-screen triangle from gl_VertexID; no vertex buffer.
const char* kFullScreenVertex = R"(
void main() {
  vec2 p = vec2(float((gl_VertexID & 1) * 4) - 1.0, float((gl_VertexID & 2) * 2) - 1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}
)";

// kBlend: the accumulated (sum of w * rgb, sum of w) over the covering sources, resolved over
// the samples, divided; alpha = the resolved coverage (straight alpha out).
const char* kNormalizeFragment = R"(
uniform sampler2D accum;
uniform sampler2D cover;
out vec4 color;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  vec4 a = texelFetch(accum, p, 0);
  float c = texelFetch(cover, p, 0).r;
  color = a.a > 0.0 ? vec4(a.rgb / a.a, c) : vec4(0.0);
}
)";

const char* kCountVertex = R"(
in vec2 ndc;
void main() { gl_Position = vec4(ndc, 0.0, 1.0); }
)";
const char* kCountFragment = R"(
out vec4 count;
void main() { count = vec4(1.0 / 255.0); }  // Additive blending into R8: one unit a triangle.
)";

// Draw ranges of the vertex buffer, one per plan source.
struct SourceRange {
  GLint first = 0;
  GLsizei count = 0;
  GLuint texture = 0;
  bool has_mipmaps = false;
  double quality_area = 0.0;  // sum of quality * dst area, for kSourcePriority ranking.
  double area = 0.0;
};

// The MSAA resolve leaves premultiplied colour; only antialiased edge pixels (0 < alpha < 255)
// differ from straight alpha, so they are fixed here on the CPU instead of by a full-screen pass
// (on llvmpipe such a pass cost half as much as the fill itself). Same arithmetic as the blend
// shader: straight = premultiplied * 255 / alpha, rounded.
void UnpremultiplyEdges(cv::Mat& bgra) {
  for (int y = 0; y < bgra.rows; ++y) {
    std::uint8_t* p = bgra.ptr<std::uint8_t>(y);
    for (int x = 0; x < bgra.cols; ++x, p += 4) {
      const unsigned a = p[3];
      if (a == 0 || a == 255) continue;
      for (int c = 0; c < 3; ++c) {
        p[c] = static_cast<std::uint8_t>(std::min(255u, (p[c] * 255u + a / 2) / a));
      }
    }
  }
}

bool Finite(const Eigen::Vector2d& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y());
}

}  // namespace

Composition ParseComposition(const std::string& text, const std::string& field) {
  if (text == "best") return Composition::kBestQuality;
  if (text == "blend") return Composition::kBlend;
  if (text == "priority") return Composition::kSourcePriority;
  throw InputError(field + ": composition '" + text + "' is not one of best, blend, priority",
                   field);
}

const char* CompositionName(Composition composition) {
  switch (composition) {
    case Composition::kBestQuality:
      return "best";
    case Composition::kBlend:
      return "blend";
    case Composition::kSourcePriority:
      return "priority";
  }
  return "?";
}

TextureFilter ParseTextureFilter(const std::string& text, const std::string& field) {
  if (text == "auto") return TextureFilter::kAuto;
  if (text == "bilinear") return TextureFilter::kBilinear;
  if (text == "trilinear") return TextureFilter::kTrilinear;
  if (text == "anisotropic") return TextureFilter::kAnisotropic;
  if (text == "nearest") return TextureFilter::kNearest;
  throw InputError(field + ": texture filter '" + text +
                       "' is not one of auto, bilinear, trilinear, anisotropic, nearest",
                   field);
}

const char* TextureFilterName(TextureFilter filter) {
  switch (filter) {
    case TextureFilter::kAuto:
      return "auto";
    case TextureFilter::kBilinear:
      return "bilinear";
    case TextureFilter::kTrilinear:
      return "trilinear";
    case TextureFilter::kNearest:
      return "nearest";
    case TextureFilter::kAnisotropic:
      return "anisotropic";
  }
  return "?";
}

struct Renderer::Impl {
  GlProgram draw_program, fill_program, count_program;
  GLint u_fill_source = -1;
  GLint u_source = -1, u_weight_by_sampling = -1;
  GLint u_depth_keys = -1, u_depth_lo = -1, u_depth_scale = -1, u_tolerance_px = -1,
        u_quality_ref = -1;
  GLint u_accumulate = -1;
  GLint u_blend_power = -1;
  GlProgram normalize_program;
  GLint u_accum = -1, u_cover = -1;
  GlVertexArray draw_vao, count_vao, empty_vao;
  GlBuffer vertices;
  GlSampler bilinear, trilinear, anisotropic, nearest;
  GLint max_renderbuffer_size = 0;
  GLint max_viewport[2] = {0, 0};

  // Render targets, reallocated when the size or sample count changes; the optional quality and
  // stencil buffers only once a render needs them.
  int width = 0, height = 0, samples = 0;
  GlFramebuffer ms_fbo;
  GlRenderbuffer ms_color, ms_quality, ms_depth_stencil;
  // kBlend: multisample accumulation (RGBA16F sums, R8 coverage; the stencil is ms_depth_stencil)
  // and their single-sample resolves.
  GlFramebuffer accum_fbo, accum_resolve_fbo;
  GlRenderbuffer ms_accum, ms_cover;
  GlTexture accum_tex, cover_tex;
  GlFramebuffer resolve_fbo;
  GlFramebuffer out_fbo;
  GlRenderbuffer out_color;
  GlFramebuffer depth_fbo;  // Single-sample depth, for reading the depth keys back.
  GlRenderbuffer depth_rb;
  int depth_width = 0, depth_height = 0;
  GlFramebuffer count_fbo;
  GlRenderbuffer count_color;
  int count_width = 0, count_height = 0;

  std::vector<Vertex> vertex_data;
  // The last render's image, shared with the caller's RenderResult: the next render reads back
  // into it again when the caller has let go of it, else into a new one (a fresh image per frame
  // cost about a millisecond of first-touch page faults at 768x576 in the service, whose
  // allocator maps every large block anew). Kept up to 1920x1080 only.
  cv::Mat readback;
  // Depth keys of the last BuildVertices: range over the triangles with depth (empty: none).
  bool has_depth = false;
  float depth_lo = 0.0f, depth_hi = 0.0f;
  float quality_max = 0.0f;

  void EnsureTargets(int w, int h, int s, bool need_stencil, bool need_accum);
  void EnsureCountTarget(int w, int h);
  // Builds the vertex buffer for `plan`; returns one range per source.
  // With `reverse`, each source's triangles are emitted last first.
  std::vector<SourceRange> BuildVertices(const RenderPlan& plan, const SceneTextures* textures,
                                         bool reverse, RenderStats* stats);
};

namespace {

void AllocRenderbuffer(GlRenderbuffer* rb, GLenum format, int samples, int w, int h) {
  const GlApi& gl = CurrentGl();
  *rb = GlRenderbuffer::Create();
  gl.BindRenderbuffer(GL_RENDERBUFFER, rb->id());
  gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples > 1 ? samples : 0, format, w, h);
  gl.BindRenderbuffer(GL_RENDERBUFFER, 0);
}

void AllocTexture2D(GlTexture* texture, GLenum internal_format, GLenum format, GLenum type, int w,
                    int h) {
  const GlApi& gl = CurrentGl();
  *texture = GlTexture::Create();
  gl.BindTexture(GL_TEXTURE_2D, texture->id());
  gl.TexImage2D(GL_TEXTURE_2D, 0, static_cast<GLint>(internal_format), w, h, 0, format, type,
                nullptr);
  // Read with texelFetch only, but a texture must be complete to be read at all.
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
  gl.BindTexture(GL_TEXTURE_2D, 0);
}

}  // namespace

void Renderer::Impl::EnsureTargets(int w, int h, int s, bool need_stencil, bool need_accum) {
  const GlApi& gl = CurrentGl();
  if (w != width || h != height || s != samples) {
    width = w, height = h, samples = s;
    ms_depth_stencil.reset();
    ms_accum.reset();
    AllocRenderbuffer(&ms_color, GL_RGBA8, s, w, h);
    ms_fbo = GlFramebuffer::Create();
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, ms_fbo.id());
    gl.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                               ms_color.id());
    AllocRenderbuffer(&out_color, GL_RGBA8, 1, w, h);
    out_fbo = GlFramebuffer::Create();
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, out_fbo.id());
    gl.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                               out_color.id());
    CheckFramebufferComplete("output framebuffer");
  }
  if ((need_stencil || need_accum) && !ms_depth_stencil) {
    AllocRenderbuffer(&ms_depth_stencil, GL_DEPTH24_STENCIL8, s, w, h);
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, ms_fbo.id());
    gl.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER,
                               ms_depth_stencil.id());
    CheckFramebufferComplete("multisample framebuffer");
  }
  if (need_accum && !ms_accum) {
    AllocRenderbuffer(&ms_accum, GL_RGBA16F, s, w, h);
    AllocRenderbuffer(&ms_cover, GL_R8, s, w, h);
    accum_fbo = GlFramebuffer::Create();
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, accum_fbo.id());
    gl.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                               ms_accum.id());
    gl.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER,
                               ms_cover.id());
    gl.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER,
                               ms_depth_stencil.id());
    CheckFramebufferComplete("accumulation framebuffer");
    AllocTexture2D(&accum_tex, GL_RGBA16F, GL_RGBA, GL_FLOAT, w, h);
    AllocTexture2D(&cover_tex, GL_R8, GL_RED, GL_UNSIGNED_BYTE, w, h);
    accum_resolve_fbo = GlFramebuffer::Create();
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, accum_resolve_fbo.id());
    gl.FramebufferTexture2D(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D,
                            accum_tex.id(), 0);
    gl.FramebufferTexture2D(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D,
                            cover_tex.id(), 0);
    CheckFramebufferComplete("accumulation resolve framebuffer");
  }
  CheckGlError("allocating render targets");
}

void Renderer::Impl::EnsureCountTarget(int w, int h) {
  if (count_color && count_width == w && count_height == h) return;
  count_width = w, count_height = h;
  AllocRenderbuffer(&count_color, GL_R8, 1, w, h);
  const GlApi& gl = CurrentGl();
  count_fbo = GlFramebuffer::Create();
  gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, count_fbo.id());
  gl.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                             count_color.id());
  CheckFramebufferComplete("coverage count framebuffer");
}

std::vector<SourceRange> Renderer::Impl::BuildVertices(const RenderPlan& plan,
                                                       const SceneTextures* textures, bool reverse,
                                                       RenderStats* stats) {
  const Eigen::Matrix3d ndc_from_dst = NdcFromPixel(plan.width, plan.height);
  std::vector<SourceRange> ranges;
  ranges.reserve(plan.sources.size());
  vertex_data.clear();
  size_t total = 0;
  has_depth = false;
  quality_max = 0.0f;
  for (const SourcePlan& s : plan.sources) {
    total += s.triangles.size();
    for (const PlanTriangle& t : s.triangles) {
      if (std::isfinite(t.quality)) quality_max = std::max(quality_max, t.quality);
      if (!t.has_depth) continue;
      for (float d : t.depth_px) {
        if (!std::isfinite(d)) continue;
        depth_lo = has_depth ? std::min(depth_lo, d) : d;
        depth_hi = has_depth ? std::max(depth_hi, d) : d;
        has_depth = true;
      }
    }
  }
  // Triangles without depth rank behind every triangle with depth (and among themselves by
  // quality through the tolerance term).
  const float far_key = depth_hi + 2.0f * std::max(1.0f, plan.depth_tolerance_px);
  vertex_data.reserve(3 * total);

  for (const SourcePlan& source : plan.sources) {
    SourceRange range;
    range.first = static_cast<GLint>(vertex_data.size());
    Eigen::Matrix3d texcoord_from_src = Eigen::Matrix3d::Identity();
    if (textures != nullptr) {
      const SourceTexture& t = textures->view(source.view);
      range.texture = t.texture.id();
      range.has_mipmaps = t.has_mipmaps;
      texcoord_from_src = TexcoordFromPixel(t.width, t.height);
    }
    const size_t n = source.triangles.size();
    for (size_t k = 0; k < n; ++k) {
      const PlanTriangle& tri = source.triangles[reverse ? n - 1 - k : k];
      const Eigen::Matrix3d& h = tri.src_from_dst;
      bool ok = h.allFinite() && Finite(tri.dst[0]) && Finite(tri.dst[1]) && Finite(tri.dst[2]) &&
                std::isfinite(tri.quality);
      // Scale H so that w = 1 at the centroid: keeps q and det(H) in a comfortable float range
      // and makes w positive inside the triangle.
      double scale = 0.0;
      if (ok) {
        const Eigen::Vector2d centroid = (tri.dst[0] + tri.dst[1] + tri.dst[2]) / 3.0;
        const double w = h.row(2).dot(centroid.homogeneous());
        ok = std::isfinite(w) && std::abs(w) > 1e-300;
        if (ok) scale = 1.0 / w;
      }
      std::array<Eigen::Vector3d, 3> hx;
      for (int i = 0; ok && i < 3; ++i) {
        hx[i] = scale * (h * tri.dst[i].homogeneous());
        ok = hx[i].z() > 0.0 && hx[i].allFinite();  // All three on the centroid's side of w=0.
      }
      if (!ok) {
        ++stats->triangles_skipped;
        continue;
      }
      const float det = static_cast<float>(scale * scale * scale * h.determinant());
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3d p = ndc_from_dst * tri.dst[i].homogeneous();
        const Eigen::Vector3d q = texcoord_from_src * hx[i];
        const float depth =
            tri.has_depth && std::isfinite(tri.depth_px[i]) ? tri.depth_px[i] : far_key;
        vertex_data.push_back(
            {{static_cast<float>(p.x()), static_cast<float>(p.y())},
             {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())},
             tri.quality,
             det,
             depth});
      }
      const Eigen::Vector2d e1 = tri.dst[1] - tri.dst[0], e2 = tri.dst[2] - tri.dst[0];
      const double area = 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x());
      range.area += area;
      range.quality_area += area * tri.quality;
      ++stats->triangles_drawn;
    }
    range.count = static_cast<GLsizei>(vertex_data.size()) - range.first;
    ranges.push_back(range);
  }

  const GlApi& gl = CurrentGl();
  gl.BindBuffer(GL_ARRAY_BUFFER, vertices.id());
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertex_data.size() * sizeof(Vertex)),
                vertex_data.empty() ? nullptr : vertex_data.data(), GL_STREAM_DRAW);
  gl.BindBuffer(GL_ARRAY_BUFFER, 0);
  return ranges;
}

Renderer::Renderer(GlContext& context) : context_(context), impl_(std::make_unique<Impl>()) {
  ScopedCurrent current(context_);
  const GlApi& gl = CurrentGl();
  Impl& m = *impl_;
  m.draw_program = BuildProgram("draw", kDrawVertex, kDrawFragment,
                                {{"ndc", kAttribNdc},
                                 {"q_in", kAttribQ},
                                 {"quality_in", kAttribQuality},
                                 {"det_in", kAttribDet},
                                 {"depth_in", kAttribDepth}},
                                {{"color", 0}, {"quality_out", 1}});
  m.u_source = gl.GetUniformLocation(m.draw_program.id(), "source");
  m.u_weight_by_sampling = gl.GetUniformLocation(m.draw_program.id(), "weight_by_sampling");
  m.u_accumulate = gl.GetUniformLocation(m.draw_program.id(), "accumulate");
  m.u_blend_power = gl.GetUniformLocation(m.draw_program.id(), "blend_power");
  m.normalize_program = BuildProgram("blend normalization", kFullScreenVertex, kNormalizeFragment,
                                     {}, {{"color", 0}});
  m.u_accum = gl.GetUniformLocation(m.normalize_program.id(), "accum");
  m.u_cover = gl.GetUniformLocation(m.normalize_program.id(), "cover");
  m.u_depth_keys = gl.GetUniformLocation(m.draw_program.id(), "depth_keys");
  m.u_depth_lo = gl.GetUniformLocation(m.draw_program.id(), "depth_lo");
  m.u_depth_scale = gl.GetUniformLocation(m.draw_program.id(), "depth_scale");
  m.u_tolerance_px = gl.GetUniformLocation(m.draw_program.id(), "tolerance_px");
  m.u_quality_ref = gl.GetUniformLocation(m.draw_program.id(), "quality_ref");
  m.fill_program = BuildProgram("single-source fill", kDrawVertex, kFillFragment,
                                {{"ndc", kAttribNdc},
                                 {"q_in", kAttribQ},
                                 {"quality_in", kAttribQuality},
                                 {"det_in", kAttribDet},
                                 {"depth_in", kAttribDepth}},
                                {{"color", 0}});
  m.u_fill_source = gl.GetUniformLocation(m.fill_program.id(), "source");
  m.count_program = BuildProgram("coverage count", kCountVertex, kCountFragment,
                                 {{"ndc", kAttribNdc}}, {{"count", 0}});

  m.vertices = GlBuffer::Create();
  m.draw_vao = GlVertexArray::Create();
  m.count_vao = GlVertexArray::Create();
  m.empty_vao = GlVertexArray::Create();
  gl.BindBuffer(GL_ARRAY_BUFFER, m.vertices.id());
  gl.BindVertexArray(m.draw_vao.id());
  const auto offset = [](size_t bytes) { return reinterpret_cast<const void*>(bytes); };
  constexpr GLsizei kStride = sizeof(Vertex);
  gl.EnableVertexAttribArray(kAttribNdc);
  gl.VertexAttribPointer(kAttribNdc, 2, GL_FLOAT, GL_FALSE, kStride, offset(offsetof(Vertex, ndc)));
  gl.EnableVertexAttribArray(kAttribQ);
  gl.VertexAttribPointer(kAttribQ, 3, GL_FLOAT, GL_FALSE, kStride, offset(offsetof(Vertex, q)));
  gl.EnableVertexAttribArray(kAttribQuality);
  gl.VertexAttribPointer(kAttribQuality, 1, GL_FLOAT, GL_FALSE, kStride,
                         offset(offsetof(Vertex, quality)));
  gl.EnableVertexAttribArray(kAttribDet);
  gl.VertexAttribPointer(kAttribDet, 1, GL_FLOAT, GL_FALSE, kStride, offset(offsetof(Vertex, det)));
  gl.EnableVertexAttribArray(kAttribDepth);
  gl.VertexAttribPointer(kAttribDepth, 1, GL_FLOAT, GL_FALSE, kStride,
                         offset(offsetof(Vertex, depth)));
  gl.BindVertexArray(m.count_vao.id());
  gl.EnableVertexAttribArray(kAttribNdc);
  gl.VertexAttribPointer(kAttribNdc, 2, GL_FLOAT, GL_FALSE, kStride, offset(offsetof(Vertex, ndc)));
  gl.BindVertexArray(0);
  gl.BindBuffer(GL_ARRAY_BUFFER, 0);

  m.bilinear = GlSampler::Create();
  m.trilinear = GlSampler::Create();
  m.anisotropic = GlSampler::Create();
  m.nearest = GlSampler::Create();
  for (const GlSampler* s : {&m.bilinear, &m.trilinear, &m.anisotropic, &m.nearest}) {
    gl.SamplerParameteri(s->id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl.SamplerParameteri(s->id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    gl.SamplerParameteri(s->id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  }
  gl.SamplerParameteri(m.bilinear.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  gl.SamplerParameteri(m.trilinear.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  gl.SamplerParameteri(m.anisotropic.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  gl.SamplerParameteri(m.nearest.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl.SamplerParameteri(m.nearest.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);

  gl.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &m.max_renderbuffer_size);
  gl.GetIntegerv(GL_MAX_VIEWPORT_DIMS, m.max_viewport);
  CheckGlError("creating the renderer");
}

Renderer::~Renderer() {
  try {
    ScopedCurrent current(context_);
    impl_.reset();
  } catch (...) {
    impl_.reset();  // Context unusable: the objects leak (counted), nothing else to do.
  }
}

RenderResult Renderer::Render(const RenderPlan& plan, const SceneTextures& textures,
                              const RenderOptions& options) {
  if (!textures.group().Contains(context_)) {
    throw std::logic_error("Renderer::Render: the scene textures belong to another GL share group");
  }
  const int max_size =
      std::min({impl_->max_renderbuffer_size, impl_->max_viewport[0], impl_->max_viewport[1]});
  if (plan.width < 1 || plan.height < 1 || plan.width > max_size || plan.height > max_size) {
    throw InputError("render size " + std::to_string(plan.width) + "x" +
                         std::to_string(plan.height) + " is not between 1x1 and " +
                         std::to_string(max_size) + "x" + std::to_string(max_size),
                     "size");
  }
  const int num_sources = static_cast<int>(plan.sources.size());
  // Every composition draws all sources into one multisample buffer, deciding per sample with the
  // stencil (each source's topmost triangle) and the depth test (kBestQuality) or adding up
  // weighted colours (kBlend).
  const bool accumulate = options.composition == Composition::kBlend && num_sources > 1;
  if (num_sources > kMaxSources) {
    throw InputError("at most " + std::to_string(kMaxSources) + " sources; the plan has " +
                         std::to_string(num_sources),
                     "sources");
  }

  ScopedCurrent current(context_);
  const GlApi& gl = CurrentGl();
  Impl& m = *impl_;
  RenderResult result;
  result.stats.sources = num_sources;
  const GlContextInfo& info = context_.info();
  const int samples = std::clamp(options.msaa_samples, 1, std::max(1, info.max_samples));
  result.stats.msaa_samples = samples;
  TextureFilter filter = options.filter;
  if (filter == TextureFilter::kAuto) {
    filter = info.software ? TextureFilter::kTrilinear : TextureFilter::kAnisotropic;
  }
  if (filter == TextureFilter::kAnisotropic && info.max_anisotropy < 1.0f) {
    filter = TextureFilter::kTrilinear;
  }

  Clock::time_point t0 = Clock::now();
  // kBestQuality and kBlend keep a source's topmost triangle by letting only the first triangle of
  // the source touch a sample, so they draw each source's triangles in reverse painter's order.
  const bool reverse =
      (options.composition == Composition::kBestQuality || accumulate) && num_sources > 1;
  const std::vector<SourceRange> ranges = m.BuildVertices(plan, &textures, reverse, &result.stats);
  result.timing.vertices_ms = MsSince(t0);

  t0 = Clock::now();
  const bool depth_stencil = num_sources > 1;
  m.EnsureTargets(plan.width, plan.height, samples, depth_stencil, accumulate);
  gl.Viewport(0, 0, plan.width, plan.height);
  gl.Disable(GL_BLEND);
  gl.Disable(GL_DEPTH_TEST);
  gl.Disable(GL_STENCIL_TEST);
  gl.Disable(GL_CULL_FACE);
  gl.Disable(GL_SCISSOR_TEST);
  if (samples > 1) gl.Enable(GL_MULTISAMPLE);

  // One source: the plain fill program, drawn straight into the output buffer when there is no
  // multisample buffer to resolve (no blit).
  const bool fill_only = num_sources <= 1;
  const bool direct = fill_only && samples == 1;
  // Depth keys: nearest surface first, the better-sampled source within the tolerance.
  const bool depth_keys =
      options.composition == Composition::kBestQuality && options.depth_test && m.has_depth;
  if (fill_only) {
    gl.UseProgram(m.fill_program.id());
    gl.Uniform1i(m.u_fill_source, 0);
  } else {
    gl.UseProgram(m.draw_program.id());
    gl.Uniform1i(m.u_source, 0);
    gl.Uniform1i(m.u_weight_by_sampling, options.weight_by_sampling ? 1 : 0);
    gl.Uniform1i(m.u_accumulate, accumulate ? 1 : 0);
    gl.Uniform1f(m.u_blend_power, std::max(0.0f, options.blend_power));
    gl.Uniform1i(m.u_depth_keys, depth_keys ? 1 : 0);
    const float tol = std::max(0.0f, plan.depth_tolerance_px);
    const float lo = m.depth_lo - 1.0f, hi = m.depth_hi + 3.0f * std::max(1.0f, tol) + tol + 1.0f;
    gl.Uniform1f(m.u_depth_lo, lo);
    gl.Uniform1f(m.u_depth_scale, 1.0f / std::max(1e-6f, hi - lo));
    gl.Uniform1f(m.u_tolerance_px, tol);
    gl.Uniform1f(m.u_quality_ref, std::max(1e-6f, m.quality_max));
  }
  gl.BindVertexArray(m.draw_vao.id());
  gl.ActiveTexture(GL_TEXTURE0);
  const float anisotropy =
      std::clamp(options.max_anisotropy, 1.0f, std::max(1.0f, info.max_anisotropy));
  if (info.max_anisotropy >= 1.0f) {
    gl.SamplerParameterf(m.anisotropic.id(), GL_TEXTURE_MAX_ANISOTROPY, anisotropy);
  }
  bool any_without_mipmaps = false;
  auto draw_source = [&](const SourceRange& r) {
    if (r.count == 0) return;
    GLuint sampler = m.bilinear.id();
    if (r.has_mipmaps && filter == TextureFilter::kTrilinear) sampler = m.trilinear.id();
    if (r.has_mipmaps && filter == TextureFilter::kAnisotropic) sampler = m.anisotropic.id();
    if (filter == TextureFilter::kNearest) sampler = m.nearest.id();
    if (!r.has_mipmaps) any_without_mipmaps = true;
    gl.BindTexture(GL_TEXTURE_2D, r.texture);
    gl.BindSampler(0, sampler);
    gl.DrawArrays(GL_TRIANGLES, r.first, r.count);
  };
  const GLfloat zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  const GLenum both[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  const GLenum color_only[2] = {GL_COLOR_ATTACHMENT0, GL_NONE};
  const GLenum quality_only[2] = {GL_NONE, GL_COLOR_ATTACHMENT1};
  auto blit = [&] {
    gl.BlitFramebuffer(0, 0, plan.width, plan.height, 0, 0, plan.width, plan.height,
                       GL_COLOR_BUFFER_BIT, GL_NEAREST);
  };
  auto begin_pass = [&] {
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, direct ? m.out_fbo.id() : m.ms_fbo.id());
    gl.DrawBuffers(1, color_only);
    gl.ClearBufferfv(GL_COLOR, 0, zero);
    if (depth_stencil) gl.ClearBufferfi(GL_DEPTH_STENCIL, 0, 1.0f, 0);
  };

  if (accumulate) {
    // kBlend: each source's topmost triangle per sample adds (w rgb, w) and its coverage; the
    // resolve averages sums and coverage over the samples, the normalization divides.
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, m.accum_fbo.id());
    gl.DrawBuffers(2, both);
    gl.ClearBufferfv(GL_COLOR, 0, zero);
    gl.ClearBufferfv(GL_COLOR, 1, zero);
    gl.ClearBufferfi(GL_DEPTH_STENCIL, 0, 1.0f, 0);
    gl.Enable(GL_STENCIL_TEST);
    gl.StencilMask(0xff);
    gl.StencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
    gl.Enable(GL_BLEND);
    gl.BlendFunc(GL_ONE, GL_ONE);
    for (int i = 0; i < num_sources; ++i) {
      gl.StencilFunc(GL_NOTEQUAL, i + 1, 0xff);
      draw_source(ranges[size_t(i)]);
    }
    gl.Disable(GL_BLEND);
    gl.Disable(GL_STENCIL_TEST);
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, m.accum_fbo.id());
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, m.accum_resolve_fbo.id());
    gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl.DrawBuffers(2, color_only);
    blit();
    gl.ReadBuffer(GL_COLOR_ATTACHMENT1);
    gl.DrawBuffers(2, quality_only);
    blit();
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, m.out_fbo.id());
    gl.DrawBuffers(1, color_only);
    gl.UseProgram(m.normalize_program.id());
    gl.Uniform1i(m.u_accum, 1);
    gl.Uniform1i(m.u_cover, 2);
    gl.ActiveTexture(GL_TEXTURE1);
    gl.BindTexture(GL_TEXTURE_2D, m.accum_tex.id());
    gl.BindSampler(1, 0);
    gl.ActiveTexture(GL_TEXTURE2);
    gl.BindTexture(GL_TEXTURE_2D, m.cover_tex.id());
    gl.BindSampler(2, 0);
    gl.BindVertexArray(m.empty_vao.id());
    gl.DrawArrays(GL_TRIANGLES, 0, 3);
  } else {
    begin_pass();
    if (depth_stencil) {
      gl.Enable(GL_STENCIL_TEST);
      gl.StencilMask(0xff);
    }
    if (options.composition == Composition::kBestQuality && depth_stencil) {
      // Stencil = id of the last source that touched the sample; NOTEQUAL lets only the first
      // triangle of source s (its topmost, drawn in reverse order) reach each sample. Its depth is
      // 1 / (2 + quality), so GL_LESS keeps the best source so far; the stencil is set whether
      // or not the depth test passes, so a worse source's lower triangles never show through.
      gl.Enable(GL_DEPTH_TEST);
      gl.DepthFunc(GL_LESS);
      gl.DepthMask(GL_TRUE);
      gl.StencilOp(GL_KEEP, GL_REPLACE, GL_REPLACE);
      if (depth_keys && !options.topmost_per_source) gl.Disable(GL_STENCIL_TEST);
      for (int i = 0; i < num_sources; ++i) {
        gl.StencilFunc(GL_NOTEQUAL, i + 1, 0xff);
        draw_source(ranges[i]);
      }
      gl.Disable(GL_DEPTH_TEST);
    } else if (depth_stencil) {
      // kSourcePriority: sources ranked by area-weighted mean quality, best first (stable for
      // ties). The best writes stencil 255, the next 254, ...; GL_GEQUAL passes where the stored
      // value is 0 (empty) or the source's own, never where a better source has drawn.
      std::vector<int> order(ranges.size());
      std::iota(order.begin(), order.end(), 0);
      auto mean_quality = [&](int i) {
        return ranges[i].area > 0.0 ? ranges[i].quality_area / ranges[i].area : 0.0;
      };
      std::stable_sort(order.begin(), order.end(),
                       [&](int a, int b) { return mean_quality(a) > mean_quality(b); });
      gl.StencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
      for (size_t rank = 0; rank < order.size(); ++rank) {
        gl.StencilFunc(GL_GEQUAL, 255 - static_cast<GLint>(rank), 0xff);
        draw_source(ranges[static_cast<size_t>(order[rank])]);
      }
    } else {
      for (const SourceRange& r : ranges)
        draw_source(r);  // One source: painter's order.
    }
    gl.Disable(GL_STENCIL_TEST);
    if (!direct) {
      // Resolve straight into the output buffer: premultiplied, fixed after readback.
      gl.BindFramebuffer(GL_READ_FRAMEBUFFER, m.ms_fbo.id());
      gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, m.out_fbo.id());
      gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
      gl.DrawBuffers(1, color_only);
      blit();
    }
    if (options.read_depth && depth_stencil) {
      if (!m.depth_rb || m.depth_width != plan.width || m.depth_height != plan.height) {
        AllocRenderbuffer(&m.depth_rb, GL_DEPTH24_STENCIL8, 1, plan.width, plan.height);
        m.depth_fbo = GlFramebuffer::Create();
        gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, m.depth_fbo.id());
        gl.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT,
                                   GL_RENDERBUFFER, m.depth_rb.id());
        gl.DrawBuffers(1, color_only);
        m.depth_width = plan.width, m.depth_height = plan.height;
      }
      gl.BindFramebuffer(GL_READ_FRAMEBUFFER, m.ms_fbo.id());
      gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, m.depth_fbo.id());
      gl.BlitFramebuffer(0, 0, plan.width, plan.height, 0, 0, plan.width, plan.height,
                         GL_DEPTH_BUFFER_BIT, GL_NEAREST);
    }
  }
  if (any_without_mipmaps && filter != TextureFilter::kBilinear &&
      filter != TextureFilter::kNearest)
    filter = TextureFilter::kBilinear;
  result.stats.filter = filter;
  gl.Finish();
  result.timing.draw_ms = MsSince(t0);

  t0 = Clock::now();
  constexpr long kKeptReadbackPixels = 1920L * 1080L;
  const bool keep = long(plan.width) * long(plan.height) <= kKeptReadbackPixels;
  const bool reusable = keep && m.readback.rows == plan.height && m.readback.cols == plan.width &&
                        m.readback.u != nullptr && m.readback.u->refcount == 1;
  if (!reusable) m.readback = cv::Mat(plan.height, plan.width, CV_8UC4);
  result.bgra = m.readback;
  if (!keep) m.readback.release();
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, m.out_fbo.id());
  gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 4);
  gl.ReadPixels(0, 0, plan.width, plan.height, GL_RGBA, GL_UNSIGNED_BYTE, result.bgra.data);
  if (!accumulate) UnpremultiplyEdges(result.bgra);  // kBlend's normalization is straight.
  if (options.read_depth && depth_stencil && !accumulate) {
    result.depth.create(plan.height, plan.width, CV_32F);
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, m.depth_fbo.id());
    gl.ReadPixels(0, 0, plan.width, plan.height, GL_DEPTH_COMPONENT, GL_FLOAT, result.depth.data);
  }
  result.timing.readback_ms = MsSince(t0);

  // Leave no texture of the scene bound, so a later delete of the scene frees it at once.
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindTexture(GL_TEXTURE_2D, 0);
  gl.BindSampler(0, 0);
  gl.ActiveTexture(GL_TEXTURE1);
  gl.BindTexture(GL_TEXTURE_2D, 0);
  gl.ActiveTexture(GL_TEXTURE2);
  gl.BindTexture(GL_TEXTURE_2D, 0);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindVertexArray(0);
  gl.UseProgram(0);
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  CheckGlError("rendering a plan");
  return result;
}

std::vector<cv::Mat> Renderer::CoverageCounts(const RenderPlan& plan) {
  const int max_size =
      std::min({impl_->max_renderbuffer_size, impl_->max_viewport[0], impl_->max_viewport[1]});
  if (plan.width < 1 || plan.height < 1 || plan.width > max_size || plan.height > max_size) {
    throw InputError("coverage size " + std::to_string(plan.width) + "x" +
                         std::to_string(plan.height) + " is not between 1x1 and " +
                         std::to_string(max_size) + "x" + std::to_string(max_size),
                     "size");
  }
  ScopedCurrent current(context_);
  const GlApi& gl = CurrentGl();
  Impl& m = *impl_;
  RenderStats stats;
  const std::vector<SourceRange> ranges = m.BuildVertices(plan, nullptr, false, &stats);
  m.EnsureCountTarget(plan.width, plan.height);
  gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, m.count_fbo.id());
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, m.count_fbo.id());
  gl.Viewport(0, 0, plan.width, plan.height);
  gl.Disable(GL_DEPTH_TEST);
  gl.Disable(GL_STENCIL_TEST);
  gl.Disable(GL_CULL_FACE);
  gl.Enable(GL_BLEND);
  gl.BlendFunc(GL_ONE, GL_ONE);
  gl.UseProgram(m.count_program.id());
  gl.BindVertexArray(m.count_vao.id());
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  const GLfloat zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  std::vector<cv::Mat> counts;
  for (const SourceRange& r : ranges) {
    gl.ClearBufferfv(GL_COLOR, 0, zero);
    if (r.count > 0) gl.DrawArrays(GL_TRIANGLES, r.first, r.count);
    cv::Mat count(plan.height, plan.width, CV_8UC1);
    gl.ReadPixels(0, 0, plan.width, plan.height, GL_RED, GL_UNSIGNED_BYTE, count.data);
    counts.push_back(count);
  }
  gl.Disable(GL_BLEND);
  gl.BindVertexArray(0);
  gl.UseProgram(0);
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  CheckGlError("counting coverage");
  return counts;
}

}  // namespace sv::render
