#pragma once
// The colour scale of distances drawn on meshes (the scan fitter's residuals): blue at 0 through
// green to red at the full scale, grey where there is no value; as a one-row texture and the
// texture coordinate of a value, so a RenderMesh shows a value per vertex.

#include <glm/vec2.hpp>
#include <opencv2/core.hpp>

namespace thead::core {

/// The scale's colour at fraction (0..1, clamped) of the full scale, BGR.
cv::Vec3b colourScaleBgr(double fraction);
/// A 1x256 texture of the scale (entries 0-254) and grey (255, no value); BGR, or BGRA with the
/// given alpha.
cv::Mat colourScaleTexture(bool withAlpha = false, uchar alpha = 255);
/// Where value (0..fullScale, clamped; negative: none) falls on colourScaleTexture.
glm::vec2 colourScaleTexcoord(double value, double fullScale);

}  // namespace thead::core
