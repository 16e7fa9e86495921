#include "core/render/gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <dlfcn.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>

#include "core/util/error.h"
#include "core/util/strings.h"

namespace sv::render {
namespace {

thread_local GlContext* t_current = nullptr;

bool HasToken(const char* list, std::string_view token) {
  if (list == nullptr) return false;
  std::string_view rest(list);
  while (!rest.empty()) {
    const size_t space = rest.find(' ');
    if (rest.substr(0, space) == token) return true;
    if (space == std::string_view::npos) break;
    rest.remove_prefix(space + 1);
  }
  return false;
}

// Queries the strings and limits of the current context into `info`.
void QueryInfo(const GlApi& gl, GlContextInfo* info) {
  auto str = [&](GLenum name) {
    const GLubyte* s = gl.GetString(name);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
  };
  info->vendor = str(GL_VENDOR);
  info->renderer = str(GL_RENDERER);
  info->version = str(GL_VERSION);
  info->glsl_version = str(GL_SHADING_LANGUAGE_VERSION);
  const std::string r = AsciiLower(info->renderer);
  info->software = r.find("llvmpipe") != std::string::npos ||
                   r.find("softpipe") != std::string::npos || r.find("swrast") != std::string::npos;
  gl.GetIntegerv(GL_MAX_SAMPLES, &info->max_samples);
  gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &info->max_texture_size);
  GLint num_extensions = 0;
  gl.GetIntegerv(GL_NUM_EXTENSIONS, &num_extensions);
  bool aniso = false;
  for (GLint i = 0; i < num_extensions; ++i) {
    const auto* e = reinterpret_cast<const char*>(gl.GetStringi(GL_EXTENSIONS, i));
    if (e && (std::strcmp(e, "GL_ARB_texture_filter_anisotropic") == 0 ||
              std::strcmp(e, "GL_EXT_texture_filter_anisotropic") == 0)) {
      aniso = true;
    }
  }
  info->max_anisotropy = 0.0f;
  if (aniso) gl.GetFloatv(GL_MAX_TEXTURE_MAX_ANISOTROPY, &info->max_anisotropy);
  while (gl.GetError() != GL_NO_ERROR) {
  }
}

// Parses the GL version "X.Y ..." and checks that it is at least 3.3.
bool AtLeast33(const std::string& version) {
  int major = 0, minor = 0;
  if (std::sscanf(version.c_str(), "%d.%d", &major, &minor) != 2) return false;
  return major > 3 || (major == 3 && minor >= 3);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Backend-independent part of a context.
struct GlContext::Impl {
  virtual ~Impl() = default;
  virtual bool MakeCurrent() = 0;  // false on failure (message in last_error)
  virtual void Release() = 0;
  virtual std::unique_ptr<Impl> CreateShared() const = 0;
  GlApi api;
  GlContextInfo info;
  std::string last_error;
  const void* share_root = this;  // The first context of the share group.
};

namespace {

// ---------------------------------------------------------------------------------------------
// EGL.

// eglTerminate is not reference counted and eglGetPlatformDisplay returns the same handle for the
// same platform and device, so displays are counted here and terminated with their last context.
std::mutex g_egl_display_mutex;
std::map<EGLDisplay, int> g_egl_display_refs;

void RetainEglDisplay(EGLDisplay display) {
  std::lock_guard<std::mutex> lock(g_egl_display_mutex);
  ++g_egl_display_refs[display];
}
void ReleaseEglDisplay(EGLDisplay display) {
  std::lock_guard<std::mutex> lock(g_egl_display_mutex);
  auto it = g_egl_display_refs.find(display);
  if (it == g_egl_display_refs.end()) return;
  if (--it->second == 0) {
    g_egl_display_refs.erase(it);
    eglTerminate(display);
  }
}

std::string EglErrorName(EGLint error) {
  switch (error) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE:
      return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP:
      return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW:
      return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE:
      return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST:
      return "EGL_CONTEXT_LOST";
    default: {
      std::ostringstream s;
      s << "EGL error 0x" << std::hex << error;
      return s.str();
    }
  }
}

struct EglCandidate {
  EGLenum platform = 0;
  void* native = nullptr;  // EGLDeviceEXT or EGL_DEFAULT_DISPLAY.
  std::string platform_name;
  std::string device;
};

struct EglImpl final : GlContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLConfig config = nullptr;
  EGLContext context = EGL_NO_CONTEXT;
  EGLSurface surface = EGL_NO_SURFACE;  // A 1x1 pbuffer only where surfaceless is unsupported.
  bool display_retained = false;

  ~EglImpl() override {
    if (display == EGL_NO_DISPLAY) return;
    if (context != EGL_NO_CONTEXT) {
      eglBindAPI(EGL_OPENGL_API);
      if (eglGetCurrentContext() == context) {
        eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      }
      eglDestroyContext(display, context);
    }
    if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
    if (display_retained) ReleaseEglDisplay(display);
  }

  // eglBindAPI is per thread and defaults to OpenGL ES, so every entry point that acts on "the
  // current context" binds desktop GL first.
  bool MakeCurrent() override {
    eglBindAPI(EGL_OPENGL_API);
    if (eglMakeCurrent(display, surface, surface, context) == EGL_TRUE) return true;
    last_error = "eglMakeCurrent failed: " + EglErrorName(eglGetError());
    return false;
  }
  void Release() override {
    eglBindAPI(EGL_OPENGL_API);
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }

  // Creates the GL 3.3 core context on `display` (already initialized and retained by the
  // caller, which hands the reference over), sharing with `share` when not EGL_NO_CONTEXT.
  // Returns an empty string on success, else why it failed.
  std::string Init(EGLDisplay d, EGLContext share) {
    display = d;
    display_retained = true;
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) return "eglBindAPI(EGL_OPENGL_API) refused";
    const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
    const bool surfaceless = HasToken(extensions, "EGL_KHR_surfaceless_context");
    const EGLint config_attribs[] = {EGL_SURFACE_TYPE, surfaceless ? 0 : EGL_PBUFFER_BIT,
                                     EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLint num_configs = 0;
    if (eglChooseConfig(display, config_attribs, &config, 1, &num_configs) != EGL_TRUE ||
        num_configs < 1) {
      if (!HasToken(extensions, "EGL_KHR_no_config_context") || !surfaceless) {
        return "no EGL config with EGL_OPENGL_BIT";
      }
      config = nullptr;  // EGL_NO_CONFIG_KHR
    }
    const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                      3,
                                      EGL_CONTEXT_MINOR_VERSION,
                                      3,
                                      EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                      EGL_NONE};
    context = eglCreateContext(display, config, share, context_attribs);
    if (context == EGL_NO_CONTEXT) {
      return "eglCreateContext(GL 3.3 core) failed: " + EglErrorName(eglGetError());
    }
    if (!surfaceless) {
      const EGLint pbuffer_attribs[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
      surface = eglCreatePbufferSurface(display, config, pbuffer_attribs);
      if (surface == EGL_NO_SURFACE) {
        return "no surfaceless contexts and eglCreatePbufferSurface failed: " +
               EglErrorName(eglGetError());
      }
    }
    if (!MakeCurrent()) return last_error;
    if (const char* missing = LoadGlApi(
            [](const char* name) { return reinterpret_cast<void*>(eglGetProcAddress(name)); },
            &api)) {
      return std::string("GL entry point ") + missing + " not found";
    }
    QueryInfo(api, &info);
    if (!AtLeast33(info.version)) return "GL version '" + info.version + "' is below 3.3";
    return {};
  }

  std::unique_ptr<GlContext::Impl> CreateShared() const override {
    auto impl = std::make_unique<EglImpl>();
    RetainEglDisplay(display);
    const std::string error = impl->Init(display, context);
    if (!error.empty()) throw GlError("sharing an EGL context failed: " + error);
    impl->info.platform = info.platform;
    impl->info.device = info.device;
    impl->info.backend = GlBackend::kEgl;
    return impl;
  }
};

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return fallback;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  if (*end != '\0' || n < 0 || n > 1000) {
    throw InputError(std::string("environment variable ") + name + "='" + v +
                         "' is not a device index (0, 1, ...)",
                     name);
  }
  return static_cast<int>(n);
}

std::unique_ptr<GlContext::Impl> CreateEgl(const GlContextOptions& options,
                                           std::vector<std::string>* attempts) {
  const char* client_extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client_extensions == nullptr) {
    attempts->push_back("egl: no client extensions (EGL 1.5 / EGL_EXT_client_extensions absent)");
    return nullptr;
  }
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display == nullptr) {
    attempts->push_back("egl: eglGetPlatformDisplayEXT absent");
    return nullptr;
  }

  // Candidates in order of preference.
  std::vector<EglCandidate> hardware, software;
  if (HasToken(client_extensions, "EGL_EXT_platform_device")) {
    auto query_devices =
        reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
        eglGetProcAddress("eglQueryDeviceStringEXT"));
    std::array<EGLDeviceEXT, 16> devices{};
    EGLint num_devices = 0;
    if (query_devices && query_device_string &&
        query_devices(static_cast<EGLint>(devices.size()), devices.data(), &num_devices)) {
      for (EGLint i = 0; i < num_devices; ++i) {
        const char* dev_ext = query_device_string(devices[i], EGL_EXTENSIONS);
        const bool is_software = HasToken(dev_ext, "EGL_MESA_device_software");
        std::string name = "EGL device " + std::to_string(i);
        if (HasToken(dev_ext, "EGL_EXT_device_drm")) {
          if (const char* file = query_device_string(devices[i], EGL_DRM_DEVICE_FILE_EXT)) {
            name += std::string(" (") + file + ")";
          }
        }
        if (is_software) name += " (software)";
        EglCandidate c{EGL_PLATFORM_DEVICE_EXT, devices[i], "egl-device", name};
        (is_software ? software : hardware).push_back(c);
        if (i == options.egl_device) {
          // An explicit device: only that one.
          hardware = {c};
          software.clear();
          break;
        }
      }
      if (options.egl_device >= num_devices) {
        attempts->push_back("egl: device index " + std::to_string(options.egl_device) +
                            " requested but only " + std::to_string(num_devices) + " found");
        return nullptr;
      }
    }
  }
  std::vector<EglCandidate> candidates = hardware;
  if (options.egl_device < 0 && HasToken(client_extensions, "EGL_MESA_platform_surfaceless")) {
    candidates.push_back(
        {EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, "egl-surfaceless", ""});
  }
  candidates.insert(candidates.end(), software.begin(), software.end());
  if (candidates.empty()) {
    attempts->push_back("egl: neither EGL_EXT_platform_device nor EGL_MESA_platform_surfaceless");
  }

  for (const EglCandidate& c : candidates) {
    const std::string label =
        "egl " + c.platform_name + (c.device.empty() ? "" : " " + c.device) + ": ";
    EGLDisplay display = get_platform_display(c.platform, c.native, nullptr);
    if (display == EGL_NO_DISPLAY) {
      attempts->push_back(label + "no display (" + EglErrorName(eglGetError()) + ")");
      continue;
    }
    EGLint major = 0, minor = 0;
    if (eglInitialize(display, &major, &minor) != EGL_TRUE) {
      attempts->push_back(label + "eglInitialize failed (" + EglErrorName(eglGetError()) + ")");
      continue;
    }
    RetainEglDisplay(display);
    auto impl = std::make_unique<EglImpl>();
    const std::string error = impl->Init(display, EGL_NO_CONTEXT);
    if (!error.empty()) {
      attempts->push_back(label + error);
      continue;  // ~EglImpl releases the display.
    }
    impl->info.backend = GlBackend::kEgl;
    impl->info.platform = c.platform_name;
    impl->info.device = c.device;
    return impl;
  }
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
// OSMesa, loaded at run time: declared here so that neither its header nor its library is needed
// to build.
using OSMesaContextHandle = void*;
using OsmesaCreateContextAttribsFn = OSMesaContextHandle (*)(const int*, OSMesaContextHandle);
using OsmesaDestroyContextFn = void (*)(OSMesaContextHandle);
using OsmesaMakeCurrentFn = unsigned char (*)(OSMesaContextHandle, void*, GLenum, int, int);
using OsmesaGetProcAddressFn = void* (*)(const char*);
constexpr int kOsmesaFormat = 0x22, kOsmesaDepthBits = 0x30, kOsmesaStencilBits = 0x31,
              kOsmesaProfile = 0x33, kOsmesaCoreProfile = 0x34, kOsmesaMajor = 0x36,
              kOsmesaMinor = 0x37;

struct OsmesaLibrary {
  void* handle = nullptr;
  OsmesaCreateContextAttribsFn create = nullptr;
  OsmesaDestroyContextFn destroy = nullptr;
  OsmesaMakeCurrentFn make_current = nullptr;
  OsmesaGetProcAddressFn get_proc = nullptr;
  std::string error;
};

const OsmesaLibrary& Osmesa() {
  static const OsmesaLibrary lib = [] {
    OsmesaLibrary l;
    for (const char* name : {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"}) {
      l.handle = dlopen(name, RTLD_NOW | RTLD_LOCAL);
      if (l.handle) break;
    }
    if (l.handle == nullptr) {
      l.error = "libOSMesa.so.8 not found (Debian package libosmesa6; removed in Mesa 25.1)";
      return l;
    }
    l.create = reinterpret_cast<OsmesaCreateContextAttribsFn>(
        dlsym(l.handle, "OSMesaCreateContextAttribs"));
    l.destroy = reinterpret_cast<OsmesaDestroyContextFn>(dlsym(l.handle, "OSMesaDestroyContext"));
    l.make_current = reinterpret_cast<OsmesaMakeCurrentFn>(dlsym(l.handle, "OSMesaMakeCurrent"));
    l.get_proc = reinterpret_cast<OsmesaGetProcAddressFn>(dlsym(l.handle, "OSMesaGetProcAddress"));
    if (!l.create || !l.destroy || !l.make_current || !l.get_proc) {
      l.error = "libOSMesa lacks OSMesaCreateContextAttribs (needs Mesa >= 11.2)";
    }
    return l;
  }();
  return lib;
}

struct OsmesaImpl final : GlContext::Impl {
  OSMesaContextHandle context = nullptr;
  // OSMesa needs a colour buffer to make a context current; the renderer draws into FBOs, so a
  // single pixel suffices.
  std::array<unsigned char, 16> buffer{};

  ~OsmesaImpl() override {
    if (context) Osmesa().destroy(context);
  }
  bool MakeCurrent() override {
    if (Osmesa().make_current(context, buffer.data(), GL_UNSIGNED_BYTE, 1, 1)) return true;
    last_error = "OSMesaMakeCurrent failed";
    return false;
  }
  void Release() override { Osmesa().make_current(nullptr, nullptr, 0, 0, 0); }

  std::string Init(OSMesaContextHandle share) {
    const int attribs[] = {kOsmesaFormat,
                           GL_RGBA,
                           kOsmesaDepthBits,
                           0,
                           kOsmesaStencilBits,
                           0,
                           kOsmesaProfile,
                           kOsmesaCoreProfile,
                           kOsmesaMajor,
                           3,
                           kOsmesaMinor,
                           3,
                           0};
    context = Osmesa().create(attribs, share);
    if (context == nullptr) return "OSMesaCreateContextAttribs(GL 3.3 core) failed";
    if (!MakeCurrent()) return last_error;
    if (const char* missing = LoadGlApi(Osmesa().get_proc, &api)) {
      return std::string("GL entry point ") + missing + " not found";
    }
    QueryInfo(api, &info);
    if (!AtLeast33(info.version)) return "GL version '" + info.version + "' is below 3.3";
    info.backend = GlBackend::kOsmesa;
    info.platform = "osmesa";
    return {};
  }

  std::unique_ptr<GlContext::Impl> CreateShared() const override {
    auto impl = std::make_unique<OsmesaImpl>();
    const std::string error = impl->Init(context);
    if (!error.empty()) throw GlError("sharing an OSMesa context failed: " + error);
    return impl;
  }
};

std::unique_ptr<GlContext::Impl> CreateOsmesa(std::vector<std::string>* attempts) {
  const OsmesaLibrary& lib = Osmesa();
  if (!lib.error.empty()) {
    attempts->push_back("osmesa: " + lib.error);
    return nullptr;
  }
  auto impl = std::make_unique<OsmesaImpl>();
  const std::string error = impl->Init(nullptr);
  if (!error.empty()) {
    attempts->push_back("osmesa: " + error);
    return nullptr;
  }
  return impl;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

GlBackend ParseGlBackend(std::string_view text, const std::string& field) {
  if (text == "auto") return GlBackend::kAuto;
  if (text == "egl") return GlBackend::kEgl;
  if (text == "osmesa") return GlBackend::kOsmesa;
  throw InputError(
      field + ": GL backend '" + std::string(text) + "' is not one of auto, egl, osmesa", field);
}

const char* GlBackendName(GlBackend backend) {
  switch (backend) {
    case GlBackend::kAuto:
      return "auto";
    case GlBackend::kEgl:
      return "egl";
    case GlBackend::kOsmesa:
      return "osmesa";
  }
  return "?";
}

GlContext::GlContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

GlContext::~GlContext() {
  if (t_current == this) t_current = nullptr;
  // The backend's destructor releases the context where it is current and destroys it.
}

std::unique_ptr<GlContext> GlContext::Create(const GlContextOptions& options) {
  GlContextOptions resolved = options;
  if (resolved.backend == GlBackend::kAuto) {
    if (const char* env = std::getenv(kGlBackendEnv); env != nullptr && *env != '\0') {
      resolved.backend = ParseGlBackend(env, kGlBackendEnv);
    }
  }
  if (resolved.egl_device < 0) resolved.egl_device = EnvInt(kEglDeviceEnv, -1);

  std::vector<std::string> attempts;
  std::unique_ptr<Impl> impl;
  if (resolved.backend != GlBackend::kOsmesa) impl = CreateEgl(resolved, &attempts);
  if (!impl && resolved.backend != GlBackend::kEgl) impl = CreateOsmesa(&attempts);
  if (!impl) {
    std::string message = std::string("no headless GL 3.3 context (backend ") +
                          GlBackendName(resolved.backend) + "):";
    for (const std::string& a : attempts)
      message += "\n  " + a;
    throw GlUnavailableError(message);
  }
  impl->info.attempts = std::move(attempts);
  std::unique_ptr<GlContext> context(new GlContext(std::move(impl)));
  t_current = context.get();  // Init left it current.
  return context;
}

std::unique_ptr<GlContext> GlContext::CreateShared(const GlContext& share) {
  std::unique_ptr<Impl> impl = share.impl_->CreateShared();
  impl->share_root = share.impl_->share_root;
  std::unique_ptr<GlContext> context(new GlContext(std::move(impl)));
  t_current = context.get();
  return context;
}

void GlContext::MakeCurrent() {
  if (t_current == this) return;
  if (!impl_->MakeCurrent()) throw GlError(impl_->last_error);
  t_current = this;
}

void GlContext::ReleaseCurrent() {
  if (t_current != this) return;
  impl_->Release();
  t_current = nullptr;
}

bool GlContext::IsCurrent() const {
  return t_current == this;
}
const GlContextInfo& GlContext::info() const {
  return impl_->info;
}
const GlApi& GlContext::api() const {
  return impl_->api;
}
const void* GlContext::share_group_id() const {
  return impl_->share_root;
}

GlContext* CurrentGlContext() {
  return t_current;
}

const GlApi& CurrentGl() {
  if (t_current == nullptr) {
    throw std::logic_error("a GL call on a thread with no current sparseview GL context");
  }
  return t_current->api();
}

ScopedCurrent::ScopedCurrent(GlContext& context)
    : previous_(CurrentGlContext()), context_(context) {
  context_.MakeCurrent();
}

ScopedCurrent::~ScopedCurrent() {
  if (previous_ == &context_) return;
  try {
    if (previous_ != nullptr) {
      previous_->MakeCurrent();
    } else {
      context_.ReleaseCurrent();
    }
  } catch (...) {
    // Restoring can only fail if the previous context was made current elsewhere meanwhile,
    // which breaks the one-thread-per-context rule; nothing sensible to do in a destructor.
  }
}

std::shared_ptr<GlShareGroup> GlShareGroup::Create(const GlContextOptions& options) {
  GlContext* previous = CurrentGlContext();
  std::shared_ptr<GlShareGroup> group(new GlShareGroup());
  group->resource_ = GlContext::Create(options);
  group->resource_->ReleaseCurrent();
  if (previous != nullptr) previous->MakeCurrent();
  return group;
}

std::unique_ptr<GlContext> GlShareGroup::CreateContext() const {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  return GlContext::CreateShared(*resource_);
}

}  // namespace sv::render
