#include "thead/render/Renderer.h"

#include "RendererBackends.h"
#include "thead/base/Error.h"

namespace thead::core {

std::unique_ptr<Renderer> makeRenderer(RendererKind kind, const CameraIntrinsics& camera) {
  std::string why;
  if (!camera.isValid(&why)) throw DataError("camera: " + why);
  if (kind == RendererKind::Cpu) return detail::makeCpuRenderer(camera);
  std::string glWhy;
  if (auto gl = detail::makeGlRenderer(camera, &glWhy)) return gl;
  if (kind == RendererKind::OpenGl) throw DataError("no offscreen OpenGL context: " + glWhy);
  return detail::makeCpuRenderer(camera);
}

bool openGlAvailable() {
  static const bool available = [] {
    std::string why;
    return detail::makeGlRenderer(CameraIntrinsics{}, &why) != nullptr;
  }();
  return available;
}

}  // namespace thead::core
