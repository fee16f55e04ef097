#pragma once
// The project's textured-mesh renderer: triangles with texture coordinates, drawn through a
// pinhole camera (CameraIntrinsics) into an offscreen image, with a depth buffer, Lambert
// shading and alpha blending (thesis Eq. 2-1: D' = a S + (1 - a) D). Two back ends give the
// same picture within a small tolerance: OpenGL through EGL (offscreen, no window; Mesa's
// llvmpipe on a machine without a GPU), and a CPU rasterizer used when no context can be had.
//
// Conventions: pixel centres at integer coordinates (OpenCV), camera frame of Pose.h, texture
// coordinate v pointing up (v = 0 is the bottom row of the texture image).

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <opencv2/core.hpp>

#include "thead/geometry/Camera.h"
#include "thead/model/HeadModel.h"

namespace thead::core {

/// Triangles ready to draw, in model coordinates (mm).
struct RenderMesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec2> texcoords;   ///< one per position
  std::vector<glm::vec3> normals;     ///< one per position (unit, outward); empty: unlit
  std::vector<glm::uvec3> triangles;  ///< counter-clockwise seen from outside

  /// Triangulates a part's polygons (fans) and computes smooth vertex normals.
  static RenderMesh fromPart(const HeadPart& part);
  /// Recomputes the normals from the triangles (area-weighted).
  void computeNormals();
};

struct DrawCall {
  const RenderMesh* mesh = nullptr;
  const cv::Mat* texture = nullptr;  ///< 8-bit BGR or BGRA (alpha used when blend is set)
  /// Nonzero: a texture that does not change between draws under this key, so a back end may
  /// keep it (OpenGL uploads it once). 0: uploaded at every draw (a changing sample).
  uint64_t textureKey = 0;
  glm::dmat4 modelToCamera{1.0};  ///< e.g. Pose::headToCamera()
  bool depthTest = true;
  bool depthWrite = true;
  bool blend = false;  ///< alpha-blend with the texture's alpha
  bool cullBackFaces = true;
  float ambient = 0.45f;  ///< shade = ambient + diffuse * max(0, n . toLight)
  float diffuse = 0.65f;
  glm::vec3 toLight{-0.35f, -0.45f, -0.82f};  ///< camera frame, towards the light (up-left-front)
};

enum class RendererKind { Auto, Cpu, OpenGl };

class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual RendererKind kind() const = 0;
  /// A short description ("cpu", "opengl: llvmpipe (LLVM 15.0.6, 256 bits)").
  virtual std::string description() const = 0;
  const CameraIntrinsics& camera() const { return camera_; }
  /// Clears colour (BGR) and depth.
  virtual void begin(const cv::Scalar& background) = 0;
  virtual void draw(const DrawCall& call) = 0;
  /// The picture: 8-bit BGR of the camera's size.
  virtual cv::Mat finish() = 0;

 protected:
  explicit Renderer(const CameraIntrinsics& camera) : camera_(camera) {}
  CameraIntrinsics camera_;
};

/// Makes a renderer. Auto: OpenGL when a context can be had, else the CPU. OpenGl: throws
/// DataError when no context can be had. Throws DataError for invalid intrinsics.
std::unique_ptr<Renderer> makeRenderer(RendererKind kind, const CameraIntrinsics& camera);

/// Whether an offscreen OpenGL context can be created here (cached after the first call).
bool openGlAvailable();

}  // namespace thead::core
