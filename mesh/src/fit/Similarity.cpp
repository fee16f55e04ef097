// Stage 1: Umeyama's similarity from point pairs; the fit points' names and places.
#include <Eigen/Geometry>

#include "FitGeometry.h"
#include "thead/base/Error.h"
#include "thead/mesh/ScanFit.h"

namespace thead::mesh {

Similarity similarityFromPairs(const std::vector<glm::dvec3>& from, const std::vector<glm::dvec3>& to, bool withScale) {
  THEAD_ASSERT(from.size() == to.size(), "pairs of equal length");
  const int n = int(from.size());
  if (n < 4) throw core::DataError("a similarity needs at least 4 landmark pairs, " + std::to_string(n) + " given");
  Eigen::Matrix3Xd a(3, n), b(3, n);
  for (int i = 0; i < n; ++i) {
    a.col(i) = Eigen::Vector3d(from[size_t(i)].x, from[size_t(i)].y, from[size_t(i)].z);
    b.col(i) = Eigen::Vector3d(to[size_t(i)].x, to[size_t(i)].y, to[size_t(i)].z);
  }
  // Not all on one line (nor at one point): the second singular value of the centred points.
  Eigen::Matrix3Xd ca = a.colwise() - a.rowwise().mean(), cb = b.colwise() - b.rowwise().mean();
  Eigen::JacobiSVD<Eigen::Matrix3Xd> sa(ca), sb(cb);
  if (sa.singularValues()(1) < 1e-6 * std::max(1.0, sa.singularValues()(0)) ||
      sb.singularValues()(1) < 1e-6 * std::max(1.0, sb.singularValues()(0)))
    throw core::DataError("the landmark pairs lie on one line; pick points spread over the face");
  Eigen::Matrix4d m = Eigen::umeyama(a, b, withScale);
  Similarity s;
  Eigen::Matrix3d sr = m.block<3, 3>(0, 0);
  s.scale = std::cbrt(sr.determinant());
  if (!(s.scale > 0)) throw core::DataError("the landmark pairs give a mirrored or degenerate similarity");
  Eigen::Matrix3d r = sr / s.scale;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s.rotation[j][i] = r(i, j);  // glm is column-major
  s.translation = {m(0, 3), m(1, 3), m(2, 3)};
  return s;
}

const std::vector<std::string>& scanLandmarkNames() {
  using namespace core::landmarks;
  static const std::vector<std::string> names{kEyeLeftOuter,  kEyeLeftInner,   kEyeRightInner, kEyeRightOuter,
                                              kNoseTip,       kNostrilLeft,    kNostrilRight,  kMouthLeft,
                                              kMouthRight,    kUpperLipOuter,  kLowerLipOuter, kBrowLeftInner,
                                              kBrowLeftOuter, kBrowRightInner, kBrowRightOuter};
  return names;
}

namespace detail {
/// The base's vertex at the nose tip: the most forward one near the midline between the eye line
/// and the nostrils.
int noseTipVertex(const core::HeadModel& model) {
  const core::HeadPart* base = model.part(core::parts::kBase);
  if (!base) throw core::DataError("the model has no base part");
  double eyeY =
      model.landmark(core::landmarks::kEyeLeftInner) ? model.landmarkPosition(core::landmarks::kEyeLeftInner).y : 0;
  double nostrilY =
      model.landmark(core::landmarks::kNostrilLeft) ? model.landmarkPosition(core::landmarks::kNostrilLeft).y : -50;
  double halfWidth = 8.0;
  int best = -1;
  for (size_t i = 0; i < base->vertices.size(); ++i) {
    const auto& v = base->vertices[i];
    if (std::abs(v.x) > halfWidth || v.y > eyeY || v.y < nostrilY - 5) continue;
    if (best < 0 || v.z > base->vertices[size_t(best)].z) best = int(i);
  }
  if (best < 0) throw core::DataError("the model's base has no vertex at the nose");
  return best;
}
}  // namespace detail

glm::dvec3 fitPointPosition(const core::HeadModel& model, const std::string& name) {
  if (name == kNoseTip) return model.part(core::parts::kBase)->vertices[size_t(detail::noseTipVertex(model))];
  if (!model.landmark(name))
    throw core::DataError("\"" + name + "\" is not a landmark of the model (known: the model's landmarks and " +
                          std::string(kNoseTip) + ")");
  return model.landmarkPosition(name);
}

}  // namespace thead::mesh
