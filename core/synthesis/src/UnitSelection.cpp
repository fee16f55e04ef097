#include "thead/synthesis/UnitSelection.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "thead/base/Error.h"
#include "thead/database/ModelDatabase.h"
#include "thead/phonetics/VisemeHierarchy.h"

namespace thead::core {

void SelectionDatabase::buildLookup(int level) {
  const VisemeHierarchy& vh = VisemeHierarchy::builtin();
  visemeLevel = std::clamp(level, 0, vh.levelCount() - 1);
  candidatesByPhoneme.assign(kPhonemeCount, {});
  for (int p = 0; p < kPhonemeCount; ++p) {
    const int cls = vh.classOf(visemeLevel, static_cast<Phoneme>(p));
    for (size_t e = 0; e < phoneme.size(); ++e)
      if (vh.classOf(visemeLevel, static_cast<Phoneme>(phoneme[e])) == cls) candidatesByPhoneme[p].push_back(static_cast<int32_t>(e));
  }
  contexts = contextsFor(10, 10);
  contextNl = contextNr = 10;
}

std::vector<uint8_t> SelectionDatabase::contextsFor(int nl, int nr) const {
  const int m = static_cast<int>(size()), span = nl + nr + 1;
  std::vector<int32_t> first(m), last(m);
  for (int e = 0; e < m; ++e) first[e] = (e > 0 && sequence[e - 1] == sequence[e]) ? first[e - 1] : e;
  for (int e = m - 1; e >= 0; --e) last[e] = (e + 1 < m && sequence[e + 1] == sequence[e]) ? last[e + 1] : e;
  std::vector<uint8_t> out(static_cast<size_t>(m) * span);
  for (int e = 0; e < m; ++e)
    for (int i = 0; i < span; ++i) out[static_cast<size_t>(e) * span + i] = phoneme[std::clamp(e + i - nl, first[e], last[e])];
  return out;
}

float SelectionDatabase::visualDistance(int32_t a, int32_t b) const {
  const float* x = features.data() + static_cast<size_t>(a) * featureCount;
  const float* y = features.data() + static_cast<size_t>(b) * featureCount;
  float s = 0;
  for (int i = 0; i < featureCount; ++i) s += (x[i] - y[i]) * (x[i] - y[i]);
  return featureCount ? std::sqrt(s / featureCount) : 0.f;
}

SelectionDatabase SelectionDatabase::fromModel(const ModelDatabase& model) {
  SelectionDatabase db;
  LabelledFeatures lf = model.labelledFeatures();
  std::vector<FeatureDiscrimination> w = model.featureWeights();
  std::map<int64_t, std::pair<int32_t, int32_t>> where;  // frame id -> (sequence, frame)
  std::map<int64_t, float> openingOf;
  std::map<std::string, int32_t> sequences;
  for (const auto& f : model.frames()) {
    auto [it, added] = sequences.emplace(f.sentence, static_cast<int32_t>(sequences.size()));
    if (added) db.sequenceNames.push_back(f.sentence);
    where[f.id] = {it->second, static_cast<int32_t>(f.frame)};
    openingOf[f.id] = static_cast<float>(f.openingMm);
  }
  db.featureCount = static_cast<int>(w.size());
  for (size_t i = 0; i < lf.rows.size(); ++i) {
    auto [seq, fr] = where.at(lf.frameIds[i]);
    db.frameId.push_back(lf.frameIds[i]);
    db.sequence.push_back(seq);
    db.frame.push_back(fr);
    db.phoneme.push_back(static_cast<uint8_t>(index(lf.phonemes[i])));
    db.opening.push_back(openingOf.at(lf.frameIds[i]));
    std::vector<float> v = weightedFeatures(lf.rows[i], w);
    db.features.insert(db.features.end(), v.begin(), v.end());
  }
  db.distances = model.visemeDistanceMatrix();
  db.buildLookup(model.statistics().visemeLevel);
  return db;
}

SelectionDatabase SelectionDatabase::without(int32_t seq) const {
  SelectionDatabase out;
  out.featureCount = featureCount;
  out.distances = distances;
  out.sequenceNames = sequenceNames;
  for (size_t e = 0; e < size(); ++e) {
    if (sequence[e] == seq) continue;
    out.frameId.push_back(frameId[e]);
    out.sequence.push_back(sequence[e]);
    out.frame.push_back(frame[e]);
    out.phoneme.push_back(phoneme[e]);
    if (!opening.empty()) out.opening.push_back(opening[e]);
    out.features.insert(out.features.end(), features.begin() + static_cast<std::ptrdiff_t>(e * featureCount),
                        features.begin() + static_cast<std::ptrdiff_t>((e + 1) * featureCount));
  }
  out.buildLookup(visemeLevel);
  return out;
}

int32_t SelectionDatabase::sequenceOf(const std::string& sentence) const {
  for (size_t i = 0; i < sequenceNames.size(); ++i)
    if (sequenceNames[i] == sentence) return static_cast<int32_t>(i);
  return -1;
}

bool SelectionOptions::isValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(fps > 0 && fps <= 240)) return bad("the frame rate must be in (0, 240]");
  if (nl < 0 || nr < 0 || nl > 100 || nr > 100) return bad("the context extents nl, nr must be 0..100 frames");
  if (!(alpha >= 0)) return bad("alpha must not be negative");
  if (minLen < 1 || maxLen < minLen) return bad("the beam needs 1 <= minlen <= maxlen");
  if (!(minCost >= 0 && maxCost > minCost)) return bad("the beam needs 0 <= mincost < maxcost");
  if (skipFrames < 1) return bad("the skip cost needs p >= 1");
  if (!(skipBase > 0 && skipGrowth > 1)) return bad("the skip costs must start positive and grow (base > 0, growth > 1)");
  if (!(targetWeight >= 0 && concatWeight >= 0)) return bad("the cost weights must not be negative");
  return true;
}

double SelectionOptions::skipCost(int d, bool sameSequence) const {
  d = std::abs(d);
  if (sameSequence && d == 1) return 0;
  const int i = !sameSequence || d >= skipFrames ? skipFrames : (d == 0 ? 1 : d);  // w_1 for a repeat, w_d for a skip
  return skipBase * std::pow(skipGrowth, i - 1);
}

int SelectionResult::segments() const {
  if (path.empty()) return 0;
  int n = 1;
  for (size_t t = 1; t < path.size(); ++t)
    if (path[t].sequence != path[t - 1].sequence || path[t].frame != path[t - 1].frame + 1) ++n;
  return n;
}

double SelectionResult::averageSegmentLength() const { return path.empty() ? 0 : static_cast<double>(path.size()) / segments(); }

double SelectionResult::averageTargetCost() const {
  if (path.empty()) return 0;
  double s = 0;
  for (const auto& f : path) s += f.targetCost;
  return s / path.size();
}

std::vector<Phoneme> targetPhonemes(const LabelTimeline& timeline, double fps) {
  const Tier* phones = timeline.phones();
  if (!phones) throw DataError("the target has no phoneme tier");
  const double end = timeline.extent.end.count();
  const int n = std::max(1, static_cast<int>(std::ceil(end * fps)));
  std::vector<Phoneme> out(n, Phoneme::Sil);
  for (int t = 0; t < n; ++t) {
    const LabelInterval* iv = phones->intervalAt(Seconds(t / fps));
    if (!iv || isSilenceLabel(iv->text)) continue;
    if (auto p = phonemeFromName(iv->text)) out[t] = *p;
    else if (auto d = splitDiphthong(iv->text)) out[t] = (t / fps < iv->range.center().count()) ? (*d)[0] : (*d)[1];
    else throw DataError("\"" + iv->text + "\" is not a phoneme of the thesis alphabet");
  }
  return out;
}

SelectionResult selectUnits(const SelectionDatabase& db, const std::vector<Phoneme>& target, const SelectionOptions& o) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("unit selection: " + why);
  if (db.size() == 0) throw DataError("unit selection: the database has no samples");
  if (db.candidatesByPhoneme.size() != static_cast<size_t>(kPhonemeCount)) throw DataError("unit selection: the lookup table is missing");
  SelectionResult result;
  const int n = static_cast<int>(target.size());
  if (n == 0) return result;
  const int span = o.nl + o.nr + 1;
  std::vector<float> w(span);
  double wsum = 0;
  for (int i = -o.nl; i <= o.nr; ++i) wsum += (w[i + o.nl] = static_cast<float>(std::exp(-o.alpha * std::abs(i))));
  for (float& x : w) x = static_cast<float>(x / wsum);
  // Each entry's context phonemes, laid out once (in the database for the default extents).
  const int m = static_cast<int>(db.size());
  std::vector<uint8_t> own;
  if (db.contextNl != o.nl || db.contextNr != o.nr || db.contexts.size() != static_cast<size_t>(m) * span) own = db.contextsFor(o.nl, o.nr);
  const std::vector<uint8_t>& context = own.empty() ? db.contexts : own;

  struct Node {
    int32_t entry;
    float tc;
  };
  std::vector<std::vector<Node>> states(n);
  std::vector<const float*> rows(span);
  std::vector<float> wrows(static_cast<size_t>(span) * kPhonemeCount);
  std::vector<Node> all;
  for (int t = 0; t < n; ++t) {
    // The rows of M for the target's context (Eq. 3-2): TC = sum_i w_i M(T(t+i), U(u+i)).
    for (int i = 0; i < span; ++i) {
      const int tt = std::clamp(t + i - o.nl, 0, n - 1);
      const Phoneme p = (t + i - o.nl < 0 || t + i - o.nl >= n) ? Phoneme::Sil : target[tt];
      rows[i] = db.distances.d[index(p)].data();
    }
    const auto& cands = db.candidatesByPhoneme[index(target[t])];
    const std::vector<int32_t>* list = &cands;
    std::vector<int32_t> everyone;
    if (cands.empty()) {  // nothing of this viseme in the database: everything is a candidate
      everyone.resize(m);
      std::iota(everyone.begin(), everyone.end(), 0);
      list = &everyone;
    }
    all.clear();
    all.reserve(list->size());
    // The weights folded into the rows: TC = sum_i wrow_i[U(u+i)].
    for (int i = 0; i < span; ++i)
      for (int p = 0; p < kPhonemeCount; ++p) wrows[static_cast<size_t>(i) * kPhonemeCount + p] = w[i] * rows[i][p];
    for (int32_t u : *list) {
      const uint8_t* c = context.data() + static_cast<size_t>(u) * span;
      float tc = 0;
      for (int i = 0; i < span; ++i) tc += wrows[static_cast<size_t>(i) * kPhonemeCount + c[i]];
      all.push_back({u, tc});
    }
    // The beam of Eq. 3-3 (Fig. 3.4): the longest list whose worst cost allows its length; only
    // the best maxlen need sorting.
    auto better = [](const Node& a, const Node& b) { return a.tc < b.tc || (a.tc == b.tc && a.entry < b.entry); };
    const size_t keep = std::min<size_t>(all.size(), static_cast<size_t>(o.maxLen));
    std::partial_sort(all.begin(), all.begin() + keep, all.end(), better);
    auto allowed = [&](double worst) {
      if (worst <= o.minCost) return static_cast<double>(o.minLen);
      if (worst <= o.maxCost) return (o.maxLen - o.minLen) * (worst - o.minCost) / (o.maxCost - o.minCost) + o.minLen;
      return static_cast<double>(o.maxLen);
    };
    int len = std::min<int>(static_cast<int>(all.size()), o.maxLen);
    while (len > std::min<int>(o.minLen, static_cast<int>(all.size())) && len > allowed(all[len - 1].tc)) --len;
    states[t].assign(all.begin(), all.begin() + len);
    result.graphNodes += len;
  }

  // Viterbi (Eq. 3-7): acc(t, j) = WTC TC(j) + min_i [acc(t-1, i) + WCC CC(j, i)]. The states'
  // feature vectors are gathered into padded rows so the distance loops vectorize; the buffers
  // are reused from state to state.
  const int k = db.featureCount;
  const int kp = (k + 7) / 8 * 8;
  const float norm = k ? 1.f / static_cast<float>(k) : 0.f;
  std::vector<float> skipTable(o.skipFrames + 1);
  for (int d = 0; d <= o.skipFrames; ++d) skipTable[d] = static_cast<float>(o.skipCost(d, d < o.skipFrames));
  std::vector<std::vector<double>> acc(n);
  std::vector<std::vector<int32_t>> back(n);
  std::vector<std::vector<float>> ccOf(n);
  acc[0].resize(states[0].size());
  back[0].assign(states[0].size(), -1);
  ccOf[0].assign(states[0].size(), 0.f);
  for (size_t j = 0; j < states[0].size(); ++j) acc[0][j] = o.targetWeight * states[0][j].tc;
  std::vector<float> prevF, curF, dist;
  auto gather = [&](const std::vector<Node>& nodes, std::vector<float>& out) {
    out.assign(nodes.size() * kp, 0.f);
    for (size_t i = 0; i < nodes.size(); ++i)
      std::copy_n(db.features.data() + static_cast<size_t>(nodes[i].entry) * k, k, out.data() + i * kp);
  };
  gather(states[0], curF);
  for (int t = 1; t < n; ++t) {
    const auto& cur = states[t];
    const auto& prev = states[t - 1];
    prevF.swap(curF);
    gather(cur, curF);
    acc[t].resize(cur.size());
    back[t].resize(cur.size());
    ccOf[t].resize(cur.size());
    dist.resize(prev.size());
    for (size_t j = 0; j < cur.size(); ++j) {
      const float* x = curF.data() + j * kp;
      // Visual distances from this candidate to every one of the previous state (Eq. 3-4/3-5).
      for (size_t i = 0; i < prev.size(); ++i) {
        const float* y = prevF.data() + i * kp;
        float sum = 0;
        if (o.distance == VisualDistance::Euclidean)
          for (int c = 0; c < kp; ++c) sum += (x[c] - y[c]) * (x[c] - y[c]);
        else
          for (int c = 0; c < kp; ++c) sum += std::abs(x[c] - y[c]);
        dist[i] = sum * norm;
      }
      if (o.distance == VisualDistance::Euclidean)
        for (size_t i = 0; i < prev.size(); ++i) dist[i] = std::sqrt(dist[i]);
      double best = std::numeric_limits<double>::infinity();
      int32_t arg = 0;
      float bestCc = 0;
      const int32_t u = cur[j].entry;
      for (size_t i = 0; i < prev.size(); ++i) {
        const int32_t v = prev[i].entry;
        const bool same = db.sequence[u] == db.sequence[v];
        // A recorded successor joins for free: the frames were recorded one after the other, so
        // they are smooth whatever the features say (the reason of the skip cost, §3.3.3).
        const int d = std::abs(db.frame[u] - db.frame[v]);
        const float cc = same && db.frame[u] == db.frame[v] + 1 ? 0.f : dist[i] + (same && d < o.skipFrames ? skipTable[d] : skipTable[o.skipFrames]);
        const double c = acc[t - 1][i] + o.concatWeight * cc;
        if (c < best) best = c, arg = static_cast<int32_t>(i), bestCc = cc;
      }
      acc[t][j] = best + o.targetWeight * cur[j].tc;
      back[t][j] = arg;
      ccOf[t][j] = bestCc;
    }
  }
  // Backtrack.
  result.path.resize(n);
  int32_t j = static_cast<int32_t>(std::min_element(acc[n - 1].begin(), acc[n - 1].end()) - acc[n - 1].begin());
  result.totalCost = acc[n - 1][j];
  for (int t = n - 1; t >= 0; --t) {
    SelectedFrame& f = result.path[t];
    f.entry = states[t][j].entry;
    f.sequence = db.sequence[f.entry];
    f.frame = db.frame[f.entry];
    f.target = target[t];
    f.targetCost = states[t][j].tc;
    f.concatCost = ccOf[t][j];
    f.accumulated = acc[t][j];
    j = back[t][j];
  }
  return result;
}

}  // namespace thead::core
