// Automatic landmark proposals: the face's frame found from its nose and its symmetry, the
// generic face aligned to the scan from it, then fitted non-rigidly; its landmarks are the
// proposals.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include <Eigen/Eigenvalues>

#include "FitGeometry.h"
#include "NearestPoints.h"
#include "thead/base/Error.h"
#include "thead/mesh/ScanLandmarks.h"

namespace thead::mesh {
namespace {

/// The model's face: skin vertices in front of the head's axis inside the landmarks' box grown
/// by marginMm.
std::vector<glm::dvec3> faceTemplate(const core::HeadModel& m, double marginMm) {
  const auto cyl = detail::HeadCylinder::of(m);
  glm::dvec3 lo(1e300), hi(-1e300);
  for (const auto& n : scanLandmarkNames()) {
    glm::dvec3 p = fitPointPosition(m, n);
    lo = glm::min(lo, p), hi = glm::max(hi, p);
  }
  lo -= glm::dvec3(marginMm), hi += glm::dvec3(marginMm);
  std::vector<glm::dvec3> out;
  for (const auto& part : m.parts)
    if (detail::isSkinPart(part.name))
      for (const auto& v : part.vertices)
        if (v.z > cyl.centreZ && v.x >= lo.x && v.x <= hi.x && v.y >= lo.y && v.y <= hi.y) out.push_back(v);
  return out;
}

/// An orientation wins on the face's fit alone when its inner-face median is below this share of
/// the other's.
constexpr double kClearlyBetter = 0.7;

struct Alignment {
  Similarity s;
  double median = 1e300;
  double fraction = 0;
  double score = 1e300;
};

/// ICP of the face template to the scan from a start, trimmed at 2.5 x the median: rigid (a
/// scaled ICP of a face larger than the scan shrinks it), with scale when withScale.
Alignment align(const std::vector<glm::dvec3>& face, const std::vector<glm::vec3>& scan,
                const detail::NearestPoints& index, Similarity s, int iterations, bool withScale,
                const glm::dvec3* fixedX = nullptr) {
  Alignment a;
  std::vector<glm::dvec3> from, to;
  std::vector<double> d(face.size());
  std::vector<int> q(face.size());
  for (int it = 0; it < iterations; ++it) {
    for (size_t i = 0; i < face.size(); ++i) {
      float d2 = 0;
      q[i] = index.nearest(glm::vec3(s.apply(face[i])), &d2);
      d[i] = std::sqrt(double(d2));
    }
    std::vector<double> sorted = d;
    std::nth_element(sorted.begin(), sorted.begin() + long(sorted.size() / 2), sorted.end());
    const double median = sorted[sorted.size() / 2];
    const double cut = std::max(2.5 * median, 2.0);
    from.clear(), to.clear();
    for (size_t i = 0; i < face.size(); ++i)
      if (d[i] <= cut)
        from.push_back(withScale ? face[i] : s.scale * face[i]), to.push_back(glm::dvec3(scan[size_t(q[i])]));
    a.median = median;
    a.fraction = double(from.size()) / double(face.size());
    if (from.size() < 8) break;
    Similarity next;
    try {
      next = similarityFromPairs(from, to, withScale);
      if (!withScale) next.scale = s.scale;  // the rigid fit was of the scaled face
    } catch (const core::DataError&) {
      break;
    }
    if (!(next.scale > 0.6 && next.scale < 1.6)) break;  // not a head any more
    if (fixedX) {
      // Only turned about the symmetry plane's normal: the nearest such rotation, then the
      // translation that best places the matched points under it.
      glm::dvec3 y = next.rotation[1] - glm::dot(next.rotation[1], *fixedX) * *fixedX;
      if (glm::length(y) < 1e-6) break;
      y = glm::normalize(y);
      next.rotation = glm::dmat3(*fixedX, y, glm::cross(*fixedX, y));
      glm::dvec3 mf(0.0), mt(0.0);
      for (size_t i = 0; i < from.size(); ++i) mf += from[i], mt += to[i];
      mf /= double(from.size()), mt /= double(from.size());
      next.translation = mt - (withScale ? next.scale : 1.0) * (next.rotation * mf);
    }
    s = next;
  }
  a.s = s;
  // Matched within 5 mm, of all the face: a wrong orientation matches little, or far.
  size_t close = size_t(std::count_if(d.begin(), d.end(), [](double x) { return x < 5.0; }));
  a.fraction = double(close) / double(face.size());
  a.score = a.median / std::max(1e-3, a.fraction * a.fraction);
  return a;
}

/// The face on a scan: its nose tip, its direction (z, out of the face), its symmetry plane's
/// normal (x, the talent's left) and up (y).
struct FaceFrame {
  glm::dvec3 noseTip{0.0}, x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};
  enum class Up { Given, Bridge, FileY } up = Up::FileY;  ///< what told up from down

  FaceFrame flipped() const {
    FaceFrame f = *this;
    f.y = -y, f.x = -x;  // right-handed still: x = y x z
    return f;
  }
};

glm::dvec3 planeNormal(const std::vector<glm::dvec3>& pts, glm::dvec3* mean) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (const auto& p : pts) m += Eigen::Vector3d(p.x, p.y, p.z);
  m /= double(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) {
    Eigen::Vector3d e = Eigen::Vector3d(p.x, p.y, p.z) - m;
    cov += e * e.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  if (mean) *mean = {m.x(), m.y(), m.z()};
  return {eig.eigenvectors()(0, 0), eig.eigenvectors()(1, 0), eig.eigenvectors()(2, 0)};
}

/// Up for a frame: given; else the side of the nasal bridge (the profile 15-35 mm from the tip
/// stays nearer the tip's height there than under the nose) where the sides differ by 3 mm or
/// more; else the file's +y.
FaceFrame decideUp(FaceFrame f, const std::vector<glm::vec3>& pts, const glm::dvec3& upGiven) {
  auto height = [&](const glm::dvec3& up) {
    double sum = 0;
    int count = 0;
    for (const auto& p32 : pts) {
      glm::dvec3 d = glm::dvec3(p32) - f.noseTip;
      double along = glm::dot(d, up);
      if (std::abs(glm::dot(d, f.x)) < 5.0 && along > 15.0 && along < 35.0) sum += glm::dot(d, f.z), ++count;
    }
    return count ? sum / count : -1e300;
  };
  const double hUp = height(f.y), hDown = height(-f.y);
  bool flip = false;
  if (glm::length(upGiven) > 0) {
    flip = glm::dot(f.y, upGiven) < 0, f.up = FaceFrame::Up::Given;
  } else if (std::abs(hUp - hDown) >= 3.0 && hUp > -1e299 && hDown > -1e299) {
    flip = hDown > hUp, f.up = FaceFrame::Up::Bridge;
  } else {
    flip = f.y.y < 0, f.up = FaceFrame::Up::FileY;
  }
  return flip ? f.flipped() : f;
}

/// The face's frame from the geometry a face has whatever its shape: the nose tip is the point
/// standing out most from the plane of its surroundings (40 mm, not at the scan's border); the
/// face looks along the normal of the plane of the 60 mm around it; the symmetry plane through the
/// tip is the one the scan reflected in lies closest to itself; up is the side of the nasal
/// bridge (the profile 15-35 mm from the tip stays nearer the tip's height there than under the
/// nose), or the file's +y when the two sides differ by less than 3 mm, or the up given.
std::vector<FaceFrame> findFaceFrames(const std::vector<glm::vec3>& scan, const detail::NearestPoints& index,
                                      const glm::dvec3& upGiven) {
  std::vector<glm::vec3> thinF;
  const size_t step = std::max<size_t>(1, scan.size() / 6000);
  for (size_t i = 0; i < scan.size(); i += step) thinF.push_back(scan[i]);
  detail::NearestPoints thinIndex(thinF);
  glm::dvec3 centroid(0.0);
  for (const auto& p : thinF) centroid += glm::dvec3(p);
  centroid /= double(thinF.size());
  std::vector<int> nb;
  std::vector<float> d2;
  std::vector<glm::dvec3> local;
  double bestProtrusion = -1e300;
  FaceFrame f;
  glm::dvec3 tipNormal(0, 0, 1);
  for (const auto& t32 : thinF) {
    const glm::dvec3 t(t32);
    thinIndex.withinRadius(t32, 40.0f, nb, d2);
    if (nb.size() < 20) continue;
    local.clear();
    for (int k : nb) local.push_back(glm::dvec3(thinF[size_t(k)]));
    glm::dvec3 m;
    glm::dvec3 n = planeNormal(local, &m);
    if (glm::dot(n, t - centroid) < 0) n = -n;
    const glm::dvec3 off = m - t;
    if (glm::length(off - glm::dot(off, n) * n) > 8.0) continue;  // a lopsided neighbourhood: the border
    const double protrusion = glm::dot(t - m, n);
    if (protrusion > bestProtrusion) bestProtrusion = protrusion, f.noseTip = t, tipNormal = n;
  }
  if (bestProtrusion < 3.0)
    throw core::DataError(
        "no nose was found on the scan (nothing stands out of its surroundings); pick the landmarks by hand");
  // The tip on the full scan: the most forward point near the thinned one.
  index.withinRadius(glm::vec3(f.noseTip), 6.0f, nb, d2);
  for (int k : nb)
    if (glm::dot(glm::dvec3(scan[size_t(k)]) - f.noseTip, tipNormal) > 0) f.noseTip = glm::dvec3(scan[size_t(k)]);
  thinIndex.withinRadius(glm::vec3(f.noseTip), 60.0f, nb, d2);
  local.clear();
  for (int k : nb) local.push_back(glm::dvec3(thinF[size_t(k)]));
  glm::dvec3 zf = planeNormal(local, nullptr);
  if (glm::dot(zf, tipNormal) < 0) zf = -zf;
  // The symmetry plane: its normal turned about the face's direction (and tilted a little).
  std::vector<glm::dvec3> sample;
  thinIndex.withinRadius(glm::vec3(f.noseTip), 70.0f, nb, d2);
  for (size_t i = 0; i < nb.size(); i += std::max<size_t>(1, nb.size() / 600))
    sample.push_back(glm::dvec3(thinF[size_t(nb[i])]));
  glm::dvec3 a = std::abs(zf.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  a = glm::normalize(a - glm::dot(a, zf) * zf);
  const glm::dvec3 b = glm::cross(zf, a);
  std::vector<double> dist;
  auto cost = [&](double thetaDeg, double tiltDeg, double offset, glm::dvec3& n) {
    const double t = thetaDeg * M_PI / 180, u = tiltDeg * M_PI / 180;
    n = glm::normalize(std::cos(u) * (std::cos(t) * a + std::sin(t) * b) + std::sin(u) * zf);
    const glm::dvec3 c = f.noseTip + offset * n;
    dist.clear();
    for (const auto& p : sample) {
      glm::dvec3 r = p - 2.0 * glm::dot(p - c, n) * n;
      float e = 0;
      index.nearest(glm::vec3(r), &e);
      dist.push_back(std::sqrt(double(e)));
    }
    const size_t keep = dist.size() * 6 / 10;  // the closest 60%: a cut scan reaches further on one side
    std::nth_element(dist.begin(), dist.begin() + long(keep), dist.end());
    double sum = 0;
    for (size_t i = 0; i < keep; ++i) sum += dist[i];
    return sum;
  };
  // Coarse: the best tilt and offset at each turn theta (0..180: a plane's normal either way),
  // then the two deepest distinct minima refined (a face is also nearly symmetric top to bottom).
  struct Plane {
    double cost = 1e300, theta = 0, tilt = 0, offset = 0;
  };
  std::vector<Plane> coarse;
  glm::dvec3 n;
  for (int ti = 0; ti < 36; ++ti) {
    Plane p;
    p.theta = ti * 5.0;
    for (int j = -2; j <= 2; ++j)
      for (int k = -1; k <= 1; ++k) {
        double c = cost(p.theta, j * 5.0, k * 4.0, n);
        if (c < p.cost) p.cost = c, p.tilt = j * 5.0, p.offset = k * 4.0;
      }
    coarse.push_back(p);
  }
  std::vector<Plane> minima;
  for (size_t i = 0; i < coarse.size(); ++i) {
    const Plane &prev = coarse[(i + coarse.size() - 1) % coarse.size()], &next = coarse[(i + 1) % coarse.size()];
    if (coarse[i].cost <= prev.cost && coarse[i].cost <= next.cost) minima.push_back(coarse[i]);
  }
  std::sort(minima.begin(), minima.end(), [](const Plane& a, const Plane& b) { return a.cost < b.cost; });
  std::vector<FaceFrame> frames;
  std::vector<double> taken;
  for (const auto& m : minima) {
    bool distinct = true;
    for (double t : taken) distinct = distinct && std::abs(std::remainder(m.theta - t, 180.0)) >= 30.0;
    if (!distinct || frames.size() >= 2) continue;
    taken.push_back(m.theta);
    Plane best = m;
    const Plane start = m;
    for (int i = -4; i <= 4; ++i)
      for (int j = -3; j <= 3; ++j)
        for (int k = -3; k <= 3; ++k) {
          double c = cost(start.theta + i, start.tilt + j, start.offset + k, n);
          if (c < best.cost) best = {c, start.theta + i, start.tilt + j, start.offset + k};
        }
    FaceFrame g = f;
    cost(best.theta, best.tilt, best.offset, n);
    g.x = n;
    g.noseTip = f.noseTip + best.offset * n;  // onto the plane
    g.z = glm::normalize(zf - glm::dot(zf, g.x) * g.x);
    g.y = glm::cross(g.z, g.x);
    frames.push_back(decideUp(g, thinF, upGiven));
  }
  return frames;
}

}  // namespace

LandmarkProposals proposeLandmarks(const Scan& scan, const core::HeadModel& model, const LandmarkProposalOptions& o,
                                   core::ProgressSink* progress) {
  THEAD_ASSERT(o.isValid(), "invalid LandmarkProposalOptions");
  if (scan.points.size() < 100) throw core::DataError("a scan of fewer than 100 points has no face to find");
  const std::vector<glm::dvec3> face = faceTemplate(model, 20.0), inner = faceTemplate(model, 0.0);
  const glm::dvec3 noseTip = model.part(core::parts::kBase)->vertices[size_t(detail::noseTipVertex(model))];
  detail::NearestPoints index(scan.points);
  if (progress) progress->report(0.05, "finding the nose");
  const std::vector<FaceFrame> frames = findFaceFrames(scan.points, index, o.up);
  const FaceFrame& found = frames.front();
  if (progress) progress->report(0.3, "aligning the generic face");
  auto alignFrom = [&](const FaceFrame& frame) {
    Similarity start;
    start.rotation = glm::dmat3(frame.x, frame.y, frame.z);  // columns: the model's axes in the scan
    start.translation = frame.noseTip - start.rotation * noseTip;
    Alignment a = align(face, scan.points, index, start, 10, false, &frame.x);
    a = align(inner, scan.points, index, a.s, 15, true, &frame.x);
    a = align(face, scan.points, index, a.s, 5, false, &frame.x);
    Alignment judged = align(inner, scan.points, index, a.s, 1, false, &frame.x);  // on the inner face
    a.score = judged.median;
    return a;
  };
  // Both ways up: the face's own fit decides where it is clearly better (a face like the model's),
  // else the nasal bridge, else the file's +y.
  // The best symmetry plane, up as decideUp says, unless another plane or the other way up fits
  // the face clearly better.
  Alignment best = alignFrom(found);
  const char* upBy = found.up == FaceFrame::Up::Given    ? "as given"
                     : found.up == FaceFrame::Up::Bridge ? "by the nasal bridge"
                                                         : "the file's +y";
  const double defaultScore = best.score;
  for (size_t k = 0; k < frames.size(); ++k)
    for (bool flip : {false, true}) {
      if ((k == 0 && !flip) || (flip && frames[k].up == FaceFrame::Up::Given)) continue;
      Alignment other = alignFrom(flip ? frames[k].flipped() : frames[k]);
      if (other.score < kClearlyBetter * defaultScore && other.score < best.score)
        best = other, upBy = "by the face's fit";
    }
  if (best.fraction < 0.2)
    throw core::DataError("no face was found on the scan (at best " + std::to_string(int(best.fraction * 100)) +
                          "% of the model's face near it); pick the landmarks by hand");
  LandmarkProposals out;
  out.alignment = best.s;
  out.alignmentResidualMm = best.median;
  out.matchedFraction = best.fraction;
  for (const auto& n : scanLandmarkNames()) out.pairs.push_back({n, best.s.apply(fitPointPosition(model, n))});
  std::ostringstream how;
  how.precision(3);
  how << "the generic face aligned to the scan (" << int(best.fraction * 100) << "% of it within 5 mm, median "
      << best.median << " mm, scale " << best.s.scale << ", up (" << best.s.rotation[1].x << ", "
      << best.s.rotation[1].y << ", " << best.s.rotation[1].z << ") in the file, told " << upBy << ")";
  if (o.refine) {
    ScanFitOptions fo;
    fo.landmarkWeight = 0.0;  // the surface alone places them
    ScanFitReport r = fitHeadToScan(model, scan, out.pairs, fo, nullptr);
    if (!r.cancelled) {
      for (auto& p : out.pairs) {
        glm::dvec3 inHead = fitPointPosition(r.head, p.name);
        p.scan = r.similarity.rotation * inHead + r.similarity.translation;
        if (p.name == kNoseTip) p.scan = found.noseTip;  // found on the scan itself
      }
      how << ", then fitted to its surface (median " << r.distance.median << " mm)";
    }
  }
  if (progress) progress->report(1.0, "landmarks proposed");
  out.how = how.str();
  return out;
}

}  // namespace thead::mesh
