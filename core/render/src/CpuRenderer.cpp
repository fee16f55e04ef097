// The CPU rasterizer: edge functions over each triangle's bounding box, perspective-correct
// interpolation, a depth buffer of 1/z, bilinear texture lookup. Pixel centres sit at integer
// coordinates; a pixel is covered when its centre is inside or on the triangle's edge
// (top-left rule, so shared edges are drawn once, as OpenGL does).

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "RendererBackends.h"
#include "thead/base/Error.h"

namespace thead::core::detail {
namespace {

struct Projected {
  float x, y, invz;
  float u, v;   // texcoords / z
  float shade;  // shade / z
};

class CpuRenderer final : public Renderer {
 public:
  explicit CpuRenderer(const CameraIntrinsics& c) : Renderer(c) {
    colour_.create(c.height, c.width, CV_32FC3);
    depth_.assign(static_cast<size_t>(c.width) * c.height, 0.0f);
  }
  RendererKind kind() const override { return RendererKind::Cpu; }
  std::string description() const override { return "cpu rasterizer"; }

  void begin(const cv::Scalar& bg) override {
    colour_.setTo(cv::Scalar(bg[0], bg[1], bg[2]));
    std::fill(depth_.begin(), depth_.end(), 0.0f);
  }

  void draw(const DrawCall& call) override {
    THEAD_ASSERT(call.mesh && call.texture && !call.texture->empty(), "a draw call needs a mesh and a texture");
    THEAD_ASSERT(call.texture->depth() == CV_8U && (call.texture->channels() == 3 || call.texture->channels() == 4),
                 "textures are 8-bit BGR or BGRA");
    const RenderMesh& m = *call.mesh;
    const glm::dmat4& M = call.modelToCamera;
    const glm::dmat3 R(M);
    const glm::vec3 toLight = glm::normalize(call.toLight);
    std::vector<Projected> pv(m.positions.size());
    std::vector<char> ok(m.positions.size());
    for (size_t i = 0; i < m.positions.size(); ++i) {
      glm::dvec4 p = M * glm::dvec4(glm::dvec3(m.positions[i]), 1.0);
      ok[i] = p.z > 1.0;
      if (!ok[i]) continue;
      float iz = static_cast<float>(1.0 / p.z);
      float shade = 1.0f;
      if (!m.normals.empty()) {
        glm::vec3 n = glm::normalize(glm::vec3(R * glm::dvec3(m.normals[i])));
        shade = call.ambient + call.diffuse * std::max(0.0f, glm::dot(n, toLight));
      }
      pv[i] = {static_cast<float>(camera_.fx * p.x / p.z + camera_.cx),
               static_cast<float>(camera_.fy * p.y / p.z + camera_.cy),
               iz,
               m.texcoords[i].x * iz,
               m.texcoords[i].y * iz,
               shade * iz};
    }
    for (const auto& t : m.triangles) {
      if (!ok[t.x] || !ok[t.y] || !ok[t.z]) continue;
      triangle(pv[t.x], pv[t.y], pv[t.z], call);
    }
  }

  cv::Mat finish() override {
    cv::Mat out;
    colour_.convertTo(out, CV_8UC3, 1.0, 0.0);
    return out;
  }

 private:
  void triangle(Projected a, Projected b, Projected c, const DrawCall& call) {
    float area = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
    if (call.cullBackFaces && area >= 0) return;  // front faces are clockwise on screen (y down)
    if (std::abs(area) < 1e-8f) return;
    if (area > 0) std::swap(b, c), area = -area;
    // Edge functions e_i(p) >= 0 inside (for a clockwise-on-screen triangle, negated).
    auto edge = [](const Projected& p, const Projected& q, float x, float y) {
      return (q.x - p.x) * (y - p.y) - (q.y - p.y) * (x - p.x);
    };
    // Top-left rule: an edge owns its pixels when it is a top or a left edge.
    auto owns = [](const Projected& p, const Projected& q) {
      float dx = q.x - p.x, dy = q.y - p.y;
      return (dy == 0 && dx > 0) || dy < 0;
    };
    const bool own0 = owns(b, c), own1 = owns(c, a), own2 = owns(a, b);
    const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x, b.x, c.x}))));
    const int x1 = std::min(camera_.width - 1, static_cast<int>(std::floor(std::max({a.x, b.x, c.x}))));
    const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y, b.y, c.y}))));
    const int y1 = std::min(camera_.height - 1, static_cast<int>(std::floor(std::max({a.y, b.y, c.y}))));
    if (x0 > x1 || y0 > y1) return;
    const float inv = 1.0f / -area;
    const cv::Mat& tex = *call.texture;
    const int ch = tex.channels();
    for (int y = y0; y <= y1; ++y) {
      float* row = colour_.ptr<float>(y);
      for (int x = x0; x <= x1; ++x) {
        float w0 = -edge(b, c, static_cast<float>(x), static_cast<float>(y));
        float w1 = -edge(c, a, static_cast<float>(x), static_cast<float>(y));
        float w2 = -edge(a, b, static_cast<float>(x), static_cast<float>(y));
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        if ((w0 == 0 && !own0) || (w1 == 0 && !own1) || (w2 == 0 && !own2)) continue;
        w0 *= inv, w1 *= inv, w2 *= inv;
        float iz = w0 * a.invz + w1 * b.invz + w2 * c.invz;
        float& d = depth_[static_cast<size_t>(y) * camera_.width + x];
        if (call.depthTest && iz <= d) continue;
        float z = 1.0f / iz;
        float u = (w0 * a.u + w1 * b.u + w2 * c.u) * z;
        float v = (w0 * a.v + w1 * b.v + w2 * c.v) * z;
        float s = (w0 * a.shade + w1 * b.shade + w2 * c.shade) * z;
        float texel[4];
        sample(tex, ch, u, v, texel);
        float* px = row + 3 * x;
        float alpha = call.blend && ch == 4 ? texel[3] / 255.0f : 1.0f;
        for (int k = 0; k < 3; ++k) {
          float src = std::min(255.0f, texel[k] * s);
          px[k] = alpha * src + (1 - alpha) * px[k];
        }
        if (call.depthWrite && alpha > 0) d = iz;
      }
    }
  }

  static void sample(const cv::Mat& tex, int ch, float u, float v, float* out) {
    float fx = u * tex.cols - 0.5f, fy = (1.0f - v) * tex.rows - 0.5f;
    fx = std::clamp(fx, 0.0f, static_cast<float>(tex.cols - 1));
    fy = std::clamp(fy, 0.0f, static_cast<float>(tex.rows - 1));
    int ix = std::min(static_cast<int>(fx), tex.cols - 2 < 0 ? 0 : tex.cols - 2);
    int iy = std::min(static_cast<int>(fy), tex.rows - 2 < 0 ? 0 : tex.rows - 2);
    float ax = fx - ix, ay = fy - iy;
    int ix1 = std::min(ix + 1, tex.cols - 1), iy1 = std::min(iy + 1, tex.rows - 1);
    const uchar* r0 = tex.ptr<uchar>(iy);
    const uchar* r1 = tex.ptr<uchar>(iy1);
    for (int k = 0; k < ch; ++k) {
      float top = r0[ix * ch + k] * (1 - ax) + r0[ix1 * ch + k] * ax;
      float bot = r1[ix * ch + k] * (1 - ax) + r1[ix1 * ch + k] * ax;
      out[k] = top * (1 - ay) + bot * ay;
    }
  }

  cv::Mat colour_;
  std::vector<float> depth_;
};

}  // namespace

std::unique_ptr<Renderer> makeCpuRenderer(const CameraIntrinsics& camera) {
  return std::make_unique<CpuRenderer>(camera);
}

#ifndef THEAD_HAVE_EGL
std::unique_ptr<Renderer> makeGlRenderer(const CameraIntrinsics&, std::string* why) {
  if (why) *why = "built without EGL/OpenGL";
  return nullptr;
}
#endif

}  // namespace thead::core::detail
