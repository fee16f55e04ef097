# core/render: the textured-mesh renderer (offscreen OpenGL through EGL, or a CPU rasterizer).
find_package(OpenGL COMPONENTS OpenGL EGL)
set(render_sources src/Renderer.cpp src/CpuRenderer.cpp src/RenderMesh.cpp src/ColourScale.cpp)
set(render_private_deps)
if(OpenGL_OpenGL_FOUND AND OpenGL_EGL_FOUND)
  list(APPEND render_sources src/GlRenderer.cpp)
  set(render_private_deps OpenGL::OpenGL OpenGL::EGL)
endif()
thead_core_library(render
  SOURCES ${render_sources}
  PUBLIC_DEPS thead::base thead::geometry thead::model opencv_core
  PRIVATE_DEPS ${render_private_deps})
if(OpenGL_OpenGL_FOUND AND OpenGL_EGL_FOUND)
  target_compile_definitions(thead_render PRIVATE THEAD_HAVE_EGL=1)
endif()
