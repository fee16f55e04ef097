#include "thead/talent/Coarticulation.h"

#include <algorithm>
#include <cmath>

namespace thead::core {

bool CoarticulationOptions::isValid(std::string* why) const {
  if (!(exponent > 0 && exponent <= 3)) {
    if (why) *why = "the dominance exponent must be in (0, 3]";
    return false;
  }
  if (!(std::abs(anticipation) <= 0.2)) {
    if (why) *why = "anticipation must be within 0.2 s";
    return false;
  }
  return true;
}

CoarticulationModel::CoarticulationModel() : targets_(kPhonemeCount) {
  using P = Phoneme;
  // width, upper lip, lower lip, protrusion, jaw (mm); alpha; theta (1/s).
  auto set = [&](std::initializer_list<P> ps, MouthShape s, double alpha, double theta) {
    for (P p : ps) targets_[index(p)] = {s, alpha, theta};
  };
  set({P::Sil}, {50, 0.2, 0.3, 0, 0}, 0.4, 6);
  set({P::Aa}, {52, 4.5, 10, 0, 10}, 1, 10);
  set({P::Ae}, {56, 4, 9, 0, 8}, 1, 10);
  set({P::Ah}, {52, 3, 7, 0, 6}, 1, 10);
  set({P::Ao}, {44, 4, 9, 4, 9}, 1, 10);
  set({P::Ax}, {50, 2, 4, 0, 3}, 0.7, 10);
  set({P::Eh}, {55, 3, 6, 0, 5}, 1, 10);
  set({P::Ih}, {55, 2, 4, 0, 3}, 1, 10);
  set({P::Iy}, {58, 1.5, 3, 0, 2}, 1, 10);
  set({P::Ow}, {40, 3, 5, 6, 5}, 1.2, 10);
  set({P::Uh}, {42, 2, 4, 5, 3}, 1.1, 10);
  set({P::Uw}, {36, 1.5, 2.5, 8, 2}, 1.4, 10);
  set({P::B, P::P, P::M}, {49, -3, -3, 0.5, 1.5}, 4, 18);
  set({P::F, P::V}, {52, 0.8, 0.2, 0, 2}, 2, 15);
  set({P::Th, P::Dh}, {52, 1.5, 2.5, 0, 2.5}, 0.8, 12);
  set({P::D, P::T, P::N, P::L, P::S, P::Z}, {53, 1, 2, 0, 1.5}, 0.6, 12);
  set({P::K, P::G, P::Ng, P::Hh, P::Q}, {51, 2, 4, 0, 4}, 0.4, 12);
  set({P::Ch, P::Jh, P::Sh, P::Zh}, {44, 1.5, 2.5, 5, 2}, 1.5, 14);
  set({P::R}, {46, 2, 3, 3, 2}, 1, 12);
  set({P::W}, {34, 1, 1.5, 8, 1}, 2, 14);
  set({P::Y}, {54, 1.5, 2.5, 0, 2}, 0.8, 12);
}

std::vector<MouthShape> CoarticulationModel::trajectory(const Tier& phones, const std::vector<Seconds>& times,
                                                        const CoarticulationOptions& options) const {
  struct Seg {
    double centre;
    const ArticulationTarget* t;
  };
  std::vector<Seg> segs;
  for (const auto& iv : phones.intervals) {
    auto p = phonemeFromName(iv.text);
    const ArticulationTarget& t = targets_[index(p ? *p : Phoneme::Sil)];
    segs.push_back({0.5 * (iv.range.begin.count() + iv.range.end.count()) - options.anticipation, &t});
  }
  std::vector<MouthShape> out;
  out.reserve(times.size());
  for (Seconds ts : times) {
    const double t = ts.count();
    double sw = 0;
    MouthShape acc{0, 0, 0, 0, 0};
    for (const auto& s : segs) {
      double d = s.t->alpha * std::exp(-s.t->theta * std::pow(std::abs(t - s.centre), options.exponent));
      if (d < 1e-9) continue;
      sw += d;
      acc.widthMm += d * s.t->shape.widthMm;
      acc.upperLipMm += d * s.t->shape.upperLipMm;
      acc.lowerLipMm += d * s.t->shape.lowerLipMm;
      acc.protrusionMm += d * s.t->shape.protrusionMm;
      acc.jawMm += d * s.t->shape.jawMm;
    }
    MouthShape m = targets_[index(Phoneme::Sil)].shape;
    if (sw > 0) {
      m = {acc.widthMm / sw, acc.upperLipMm / sw, acc.lowerLipMm / sw, acc.protrusionMm / sw, acc.jawMm / sw};
    }
    m.upperLipMm = std::max(0.0, m.upperLipMm);
    m.lowerLipMm = std::max(0.0, m.lowerLipMm);
    m.jawMm = std::max(0.0, m.jawMm);
    out.push_back(m);
  }
  return out;
}

}  // namespace thead::core
