#include "Catalog.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "thead/base/Error.h"
#include "thead/phonetics/VisemeHierarchy.h"

namespace thead::core::catalog {

std::vector<FrameLabel> labelFrames(const std::vector<Segment>& segments, const std::vector<double>& times) {
  std::vector<FrameLabel> out(times.size());
  std::vector<int> segOf(times.size(), -1);
  size_t s = 0;
  for (size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    while (s < segments.size() && segments[s].range.end.count() <= t) ++s;
    FrameLabel& l = out[i];
    if (s < segments.size() && segments[s].range.begin.count() <= t) {
      const Segment& g = segments[s];
      segOf[i] = static_cast<int>(s);
      l.phoneme = g.phoneme;
      l.previous = s > 0 ? segments[s - 1].phoneme : Phoneme::Sil;
      l.next = s + 1 < segments.size() ? segments[s + 1].phoneme : Phoneme::Sil;
      const double d = g.range.duration().count();
      l.position = d > 0 ? (t - g.range.begin.count()) / d : 0;
    } else {
      l.phoneme = Phoneme::Sil;  // a gap between labelled segments is silence
      l.previous = s > 0 && s - 1 < segments.size() ? segments[s - 1].phoneme : Phoneme::Sil;
      l.next = s < segments.size() ? segments[s].phoneme : Phoneme::Sil;
    }
  }
  // The frame nearest each segment's centre.
  std::map<int, std::pair<double, size_t>> best;
  for (size_t i = 0; i < times.size(); ++i) {
    if (segOf[i] < 0) continue;
    double d = std::abs(times[i] - segments[segOf[i]].range.center().count());
    auto it = best.find(segOf[i]);
    if (it == best.end() || d < it->second.first) best[segOf[i]] = {d, i};
  }
  for (const auto& [seg, b] : best) out[b.second].atCentre = true;
  return out;
}

void relabelSentence(sql::Database& db, const std::string& sentence) {
  std::vector<Segment> segs;
  {
    auto q = db.prepare("SELECT phoneme, begin_s, end_s FROM segments WHERE sentence = ? ORDER BY idx");
    q.bind(1, sentence);
    while (q.step()) {
      auto p = phonemeFromName(q.text(0));
      segs.push_back({p.value_or(Phoneme::Sil), TimeRange{Seconds(q.real(1)), Seconds(q.real(2))}});
    }
  }
  std::vector<int64_t> ids;
  std::vector<double> times;
  {
    auto q = db.prepare("SELECT id, time_s FROM frames WHERE sentence = ? ORDER BY frame");
    q.bind(1, sentence);
    while (q.step()) ids.push_back(q.integer(0)), times.push_back(q.real(1));
  }
  auto labels = labelFrames(segs, times);
  auto u = db.prepare(
      "UPDATE frames SET phoneme = ?, prev_phoneme = ?, next_phoneme = ?, segment_pos = ?, at_centre = ? WHERE id = ?");
  for (size_t i = 0; i < ids.size(); ++i) {
    const FrameLabel& l = labels[i];
    u.bind(1, phonemeName(l.phoneme)).bind(2, phonemeName(l.previous)).bind(3, phonemeName(l.next));
    u.bind(4, l.position).bind(5, l.atCentre ? 1 : 0).bind(6, ids[i]).run();
  }
}

LabelledFeatures loadFeatures(sql::Database& db, const std::string& part) {
  LabelledFeatures f;
  f.names = {"mouth_width_mm", "upper_lip_mm", "lower_lip_mm", "opening_mm"};
  auto q = db.prepare(
      "SELECT f.mouth_width_mm, f.upper_lip_mm, f.lower_lip_mm, f.opening_mm, f.phoneme, f.at_centre, s.pca, f.id FROM "
      "frames f "
      "JOIN samples s ON s.frame_id = f.id AND s.part = ? WHERE f.discarded = 0 ORDER BY f.id");
  q.bind(1, part);
  size_t k = 0;
  while (q.step()) {
    std::vector<float> pca = q.floats(6);
    if (f.rows.empty()) {
      k = pca.size();
      for (size_t i = 0; i < k; ++i) f.names.push_back("pca_" + std::to_string(i + 1));
    }
    std::vector<float> row;
    for (int c = 0; c < 4; ++c) row.push_back(static_cast<float>(q.isNull(c) ? NAN : q.real(c)));
    pca.resize(k, 0.f);
    row.insert(row.end(), pca.begin(), pca.end());
    f.rows.push_back(std::move(row));
    f.phonemes.push_back(phonemeFromName(q.text(4)).value_or(Phoneme::Sil));
    f.atCentre.push_back(q.integer(5) ? 1 : 0);
    f.frameIds.push_back(q.integer(7));
  }
  return f;
}

int visemeLevel(sql::Database& db) {
  auto q = db.prepare("SELECT value FROM meta WHERE key = 'viseme_level'");
  return q.step() ? std::stoi(q.text(0)) : 3;
}

void recomputeDerived(sql::Database& db) {
  int level = visemeLevel(db);
  LabelledFeatures data = loadFeatures(db, "mouth");
  db.exec("DELETE FROM feature_weights; DELETE FROM viseme_distance; DELETE FROM viseme_lookup;");
  if (!data.rows.empty()) {
    std::vector<FeatureDiscrimination> w = featureDiscrimination(data);
    auto iw =
        db.prepare("INSERT INTO feature_weights(idx, name, overlap, weight, mean, stddev) VALUES (?, ?, ?, ?, ?, ?)");
    for (size_t i = 0; i < w.size(); ++i)
      iw.bind(1, static_cast<int64_t>(i))
          .bind(2, w[i].name)
          .bind(3, w[i].overlap)
          .bind(4, w[i].weight)
          .bind(5, w[i].mean)
          .bind(6, w[i].stddev)
          .run();
    VisemeDistanceMatrix m = visemeDistances(data, w);
    auto id = db.prepare("INSERT INTO viseme_distance(a, b, distance) VALUES (?, ?, ?)");
    for (int a = 0; a < kPhonemeCount; ++a)
      for (int b = 0; b < kPhonemeCount; ++b)
        id.bind(1, phonemeName(static_cast<Phoneme>(a)))
            .bind(2, phonemeName(static_cast<Phoneme>(b)))
            .bind(3, static_cast<double>(m.d[a][b]))
            .run();
  }
  const VisemeHierarchy& vh = VisemeHierarchy::builtin();
  level = std::clamp(level, 0, vh.levelCount() - 1);
  auto q = db.prepare("SELECT id, phoneme FROM frames WHERE discarded = 0");
  auto il = db.prepare("INSERT INTO viseme_lookup(viseme, frame_id) VALUES (?, ?)");
  while (q.step()) {
    Phoneme p = phonemeFromName(q.text(1)).value_or(Phoneme::Sil);
    il.bind(1, vh.className(level, p)).bind(2, q.integer(0)).run();
  }
}

}  // namespace thead::core::catalog
