# Offscreen GL renderer: headless contexts (EGL device / surfaceless, OSMesa through dlopen),
# scene textures uploaded once, exact projective fill of a RenderPlan, debug overlays.
find_package(OpenGL REQUIRED COMPONENTS EGL)
sv_add_library(sv_render
  SOURCES gl_api.cc gl_context.cc gl_objects.cc scene_textures.cc renderer.cc overlay.cc
          hole_fill.cc
  DEPS sv_plan sv_scene sv_util OpenGL::EGL opencv_core Eigen3::Eigen
  PRIVATE_DEPS opencv_imgproc ${CMAKE_DL_LIBS})
# Renderer::Impl holds vectors of file-local types: compiled on its own in a unity build, where it
# would be an included file and GCC warns about such members (-Wsubobject-linkage).
set_source_files_properties(renderer.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
