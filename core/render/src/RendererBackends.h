#pragma once
#include <memory>
#include <string>

#include "thead/render/Renderer.h"

namespace thead::core::detail {
std::unique_ptr<Renderer> makeCpuRenderer(const CameraIntrinsics& camera);
/// nullptr (with the reason) when no OpenGL context can be had.
std::unique_ptr<Renderer> makeGlRenderer(const CameraIntrinsics& camera, std::string* why);
}  // namespace thead::core::detail
