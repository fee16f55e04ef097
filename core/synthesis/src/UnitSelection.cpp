#include "thead/synthesis/UnitSelection.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <string_view>

#include "SelectionKernels.h"
#include "Smoothing.h"
#include "thead/base/Error.h"
#include "thead/phonetics/VisemeHierarchy.h"

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#endif

namespace thead::core {

using detail::kInf;
using detail::kRow;

bool SelectionOptions::isValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (nl < 0 || nr < 0 || nl > 100 || nr > 100) return bad("the context extents nl, nr must be 0..100 frames");
  if (!(alpha >= 0)) return bad("alpha must not be negative");
  if (minLen < 1 || maxLen < minLen) return bad("the beam needs 1 <= minlen <= maxlen");
  if (!(minCost >= 0 && maxCost > minCost)) return bad("the beam needs 0 <= mincost < maxcost");
  if (skipFrames < 1) return bad("the skip cost needs p >= 1");
  if (!(skipBase > 0 && skipGrowth > 1))
    return bad("the skip costs must start positive and grow (base > 0, growth > 1)");
  if (!(targetWeight >= 0 && concatWeight >= 0 && visualWeight >= 0))
    return bad("the cost weights must not be negative");
  if (!(trajectoryWeight >= 0 && acousticTrajectoryWeight >= 0))
    return bad("the trajectory weights must not be negative");
  if (acousticNeighbours < 0 || acousticNeighbours > 1000) return bad("the acoustic neighbours must be 0..1000");
  if (!(acousticShare >= 0 && acousticShare <= 1)) return bad("the acoustic share must be within 0..1");
  if (continuations < 0 || continuations > 1000) return bad("the continuations must be 0..1000");
  if (!(closurePenalty >= 0) || !(closedMm >= 0) || closedCandidates < 0)
    return bad(
        "the closure constraint needs a penalty, a closed opening (mm) and a candidate count that are not negative");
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

double SelectionResult::averageSegmentLength() const {
  return path.empty() ? 0 : static_cast<double>(path.size()) / segments();
}

double SelectionResult::averageTargetCost() const {
  if (path.empty()) return 0;
  double s = 0;
  for (const auto& f : path) s += f.targetCost;
  return s / path.size();
}

std::vector<Phoneme> targetPhonemes(const LabelTimeline& timeline, double fps) {
  const Tier* phones = timeline.phones();
  if (!phones) throw DataError("the target has no phoneme tier");
  if (!(fps > 0)) throw DataError("the target frame rate must be positive");
  const double end = timeline.extent.end.count();
  const int n = std::max(1, static_cast<int>(std::ceil(end * fps)));
  std::vector<Phoneme> out(n, Phoneme::Sil);
  for (int t = 0; t < n; ++t) {
    const LabelInterval* iv = phones->intervalAt(Seconds(t / fps));
    if (!iv || isSilenceLabel(iv->text)) continue;
    if (auto p = phonemeFromName(iv->text))
      out[t] = *p;
    else if (auto d = splitDiphthong(iv->text))
      out[t] = (t / fps < iv->range.center().count()) ? (*d)[0] : (*d)[1];
    else
      throw DataError("\"" + iv->text + "\" is not a phoneme of the thesis alphabet");
  }
  return out;
}

namespace {

using detail::exactCost;
using detail::Simd;

/// The beam of Eq. 3-3 (Fig. 3.4) over a candidate list's costs: the best (cost, entry) pairs,
/// the longest list whose worst cost allows its length. Only the costs under a threshold drawn
/// from a sample of them are sorted (exact: the threshold is dropped when too few pass).
struct Beam {
  struct Node {
    int32_t entry;
    float tc;
  };
  std::vector<Node> pool;
  std::vector<float> sample;
  std::vector<uint32_t> passing;

  void choose(const int32_t* entries, const float* tc, size_t count, const SelectionOptions& o,
              std::vector<Node>& out) {
    const size_t keep = std::min<size_t>(count, static_cast<size_t>(o.maxLen));
    float threshold = kInf;
    if (count > 4 * keep + 256) {
      const size_t stride = count / 256;
      sample.clear();
      for (size_t k = 0; k < count; k += stride) sample.push_back(tc[k]);
      // Three times the share of the sample that the beam needs, and a few more.
      const size_t q = std::min(sample.size() - 1, (3 * keep * sample.size()) / count + 4);
      std::nth_element(sample.begin(), sample.begin() + static_cast<std::ptrdiff_t>(q), sample.end());
      threshold = sample[q];
    }
    passing.resize(count);
    size_t n = 0;
    for (;;) {
      n = detail::atMost(detail::simdFor(o.kernels), tc, count, threshold, passing.data());
      if (n >= keep || threshold == kInf) break;
      threshold = kInf;
    }
    // (Costs that are not numbers pass no threshold: a damaged database can leave fewer than keep.)
    if (n == 0)
      throw DataError(
          "unit selection found no candidate: the model's features or distances are not numbers (damaged?)");
    const size_t kept = std::min(keep, n);
    pool.resize(n);
    for (size_t i = 0; i < n; ++i) pool[i] = {entries[passing[i]], tc[passing[i]]};
    auto better = [](const Node& a, const Node& b) { return a.tc < b.tc || (a.tc == b.tc && a.entry < b.entry); };
    if (kept < n) std::nth_element(pool.begin(), pool.begin() + static_cast<std::ptrdiff_t>(kept), pool.end(), better);
    std::sort(pool.begin(), pool.begin() + static_cast<std::ptrdiff_t>(kept), better);
    auto allowed = [&](double worst) {
      if (worst <= o.minCost) return static_cast<double>(o.minLen);
      if (worst <= o.maxCost) return (o.maxLen - o.minLen) * (worst - o.minCost) / (o.maxCost - o.minCost) + o.minLen;
      return static_cast<double>(o.maxLen);
    };
    int len = static_cast<int>(kept);
    while (len > std::min<int>(o.minLen, static_cast<int>(kept)) && len > allowed(pool[len - 1].tc)) --len;
    out.insert(out.end(), pool.begin(), pool.begin() + len);
  }
};

/// Buffers of the search, kept from call to call on each thread so that a search allocates
/// nothing once it has run on a sentence as long.
struct Workspace {
  Beam beam;
  std::vector<Beam::Node> nodes, closed;  // the graph's candidates, state after state
  std::vector<size_t> offset;
  std::vector<float> rows, tc, accS, accP, ccS, ccP, cols, cost, raw, yy;
  std::vector<int32_t> backS, backP, prevSeq, prevFrame, screenEntries;
  std::vector<int> window;
  std::vector<uint16_t> qrows, q, sampleQ;
  std::vector<uint32_t> passing;
  std::vector<float> screenTc, groupTc, trajectory, rawTrajectory;
  std::vector<std::pair<float, uint32_t>> best, keyed;
  std::vector<std::array<uint32_t, 3>> keys;
};

/// The entries of the groups `which` (all when null) with their group's cost: at most `keep`
/// of each group, its lowest entries -- the beam never needs more of one cost.
void expandGroups(const SelectionDatabase::CandidateList& list, const uint32_t* which, size_t count,
                  const float* groupCost, size_t keep, std::vector<int32_t>& entries, std::vector<float>& costs) {
  entries.clear(), costs.clear();
  for (size_t i = 0; i < count; ++i) {
    const uint32_t g = which ? which[i] : static_cast<uint32_t>(i);
    const uint32_t from = list.groupStart[g],
                   to = std::min<uint32_t>(list.groupStart[g + 1], from + static_cast<uint32_t>(keep));
    for (uint32_t k = from; k < to; ++k) entries.push_back(list.groupEntries[k]), costs.push_back(groupCost[i]);
  }
}

/// A cost as the beam orders it: not a number after every number.
float orderKey(float c) { return std::isnan(c) ? kInf : c; }

/// The keep-th lowest cost of the entries of the first n groups of ws.passing (costs in
/// ws.groupTc), each group counting min(its entries, keep); kInf when they hold fewer than keep.
float kthOfGroups(const SelectionDatabase::CandidateList& list, size_t n, size_t keep, Workspace& ws) {
  std::vector<std::pair<float, uint32_t>>& keyed = ws.keyed;  // (cost, place): compared directly
  keyed.resize(n);
  for (size_t i = 0; i < n; ++i) keyed[i] = {orderKey(ws.groupTc[i]), static_cast<uint32_t>(i)};
  const size_t head = std::min(n, keep);
  if (head < n) std::nth_element(keyed.begin(), keyed.begin() + static_cast<std::ptrdiff_t>(head), keyed.end());
  std::sort(keyed.begin(), keyed.begin() + static_cast<std::ptrdiff_t>(head));
  size_t total = 0;
  for (size_t i = 0; i < head; ++i) {
    const uint32_t g = ws.passing[keyed[i].second];
    total += std::min<size_t>(list.groupStart[g + 1] - list.groupStart[g], keep);
    if (total >= keep) return keyed[i].first;
  }
  return kInf;
}

#ifdef THEAD_HAVE_X86_KERNELS
/// The beam of one frame through a screen in 16-bit fixed point: the exact costs of only those
/// groups that can hold one of the best `keep` -- every group left out is provably worse than
/// the keep-th kept entry, so the beam is the one of the exact costs. Appends to nodes.
void screenedBeam(const SelectionDatabase::CandidateList& list, const std::vector<uint8_t>& contextOf, int span,
                  const std::vector<float>& rows, const SelectionOptions& o, Workspace& ws,
                  std::vector<Beam::Node>& nodes) {
  const size_t groups = list.groups();
  const size_t keep = std::min<size_t>(list.entries.size(), static_cast<size_t>(o.maxLen));
  float sumMax = 0.f;
  for (int i = 0; i < span; ++i)
    sumMax += *std::max_element(rows.begin() + i * kRow, rows.begin() + i * kRow + kPhonemeCount);
  const float scale = sumMax > 0 ? 65000.f / sumMax : 1.f;
  ws.qrows.assign(static_cast<size_t>(span) * kRow, 0);
  for (int i = 0; i < span; ++i)
    for (int q = 0; q < kPhonemeCount; ++q)
      ws.qrows[static_cast<size_t>(i) * kRow + q] =
          static_cast<uint16_t>(std::lrint(rows[static_cast<size_t>(i) * kRow + q] * scale));
  ws.q.resize(groups);
  detail::quantizedCostsAvx512(list.contexts.data(), groups, span, ws.qrows.data(), ws.q.data());
  const float slack = (0.5f * static_cast<float>(span) + 1.f) / scale;  // rounding, and float error
  // A first threshold from a sample: twice the share the beam needs, and a few more.
  ws.sampleQ.clear();
  for (size_t k = 0; k < groups; k += groups / 256) ws.sampleQ.push_back(ws.q[k]);
  const size_t at = std::min(ws.sampleQ.size() - 1, (2 * keep * ws.sampleQ.size()) / groups + 4);
  std::nth_element(ws.sampleQ.begin(), ws.sampleQ.begin() + static_cast<std::ptrdiff_t>(at), ws.sampleQ.end());
  unsigned threshold = ws.sampleQ[at];
  ws.passing.resize(groups);
  float kth = kInf;  // of the last screen
  for (;;) {
    const size_t n = detail::atMostU16Avx512(ws.q.data(), groups, static_cast<uint16_t>(threshold), ws.passing.data());
    // Exact costs of the passing groups, eight at a time (independent sums, each in position order).
    ws.groupTc.resize(n);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      const uint8_t* c[8];
      float acc[8] = {};
      for (int j = 0; j < 8; ++j)
        c[j] = contextOf.data() + static_cast<size_t>(list.groupEntries[list.groupStart[ws.passing[i + j]]]) * span;
      for (int pos = 0; pos < span; ++pos)
        for (int j = 0; j < 8; ++j) acc[j] += rows[static_cast<size_t>(pos) * kRow + c[j][pos]];
      std::copy_n(acc, 8, ws.groupTc.data() + i);
    }
    for (; i < n; ++i)
      ws.groupTc[i] =
          exactCost(contextOf.data() + static_cast<size_t>(list.groupEntries[list.groupStart[ws.passing[i]]]) * span,
                    span, rows.data());
    // The keep-th lowest cost of the passing groups' entries, each group counting its entries up
    // to keep: among the keep cheapest groups, as each counts one at least.
    kth = kthOfGroups(list, n, keep, ws);
    if (std::isinf(kth) && threshold < 65535) {  // fewer than keep entries pass
      threshold = 65535;
      continue;
    }
    // Groups left out cost at least (threshold + 1) / scale - slack: more than the kept kth?
    if (threshold >= 65535 || kth < (static_cast<float>(threshold) + 1.f) / scale - slack) break;
    threshold = static_cast<unsigned>(std::min(65535.f, std::ceil((kth + slack) * scale)));
  }
  // Only the groups that can hold one of the best keep join the beam's choice (ties included).
  size_t m = 0;
  for (size_t i = 0; i < ws.groupTc.size(); ++i)
    if (!(orderKey(ws.groupTc[i]) > kth)) ws.passing[m] = ws.passing[i], ws.groupTc[m] = ws.groupTc[i], ++m;
  expandGroups(list, ws.passing.data(), m, ws.groupTc.data(), keep, ws.screenEntries, ws.screenTc);
  ws.beam.choose(ws.screenEntries.data(), ws.screenTc.data(), ws.screenEntries.size(), o, nodes);
}
#endif

}  // namespace

namespace {

/// One run of selectUnits: its inputs, the candidate lists for its context extents, and the
/// graph of Eq. 3-7 built frame by frame in the thread's workspace. Each stage of the search
/// is a method; selectUnits calls them in order.
struct Search {
  using Node = Beam::Node;

  const SelectionDatabase& db;
  const std::vector<Phoneme>& target;
  const SelectionOptions& o;
  Workspace& ws;
  const int n;
  const int span;
  const Simd simd;
  const detail::TargetCostKernel targetCost;
  std::vector<float> w;  // the context weights of Eq. 3-1, normalized
  // The lists laid out for these extents (the database's own for the default ones).
  std::array<int16_t, kPhonemeCount> ownListOf{};
  std::vector<SelectionDatabase::CandidateList> ownLists;
  std::vector<uint8_t> ownContexts;
  const std::vector<SelectionDatabase::CandidateList>* lists = nullptr;
  const std::vector<uint8_t>* contextOf = nullptr;
  const std::array<int16_t, kPhonemeCount>* listOf = nullptr;
  bool closures = false;  // the closure constraint is on
  // Per list (when listed): its closed entries group by group, at most closedCandidates of a
  // group (its lowest: the rest can never be chosen), and where each group's run starts.
  std::vector<std::vector<int32_t>> closedOfList;
  std::vector<std::vector<uint32_t>> closedRunsOfList;
  std::vector<char> closedListed;
  // The Viterbi step's constants.
  int k = 0;  // features
  float norm = 0, penalty = 0, wtr = 0, wcc = 0, wv = 0, wtc = 0;
  std::vector<float> skipTable;
  bool followTrajectory = false, acrossClasses = false;

  Search(const SelectionDatabase& db_, const std::vector<Phoneme>& target_, const SelectionOptions& o_, Workspace& ws_,
         bool withOpeningTarget)
      : db(db_),
        target(target_),
        o(o_),
        ws(ws_),
        n(static_cast<int>(target_.size())),
        span(o_.nl + o_.nr + 1),
        simd(detail::simdFor(o_.kernels)),
        targetCost(detail::targetCostKernel(simd)) {
    w.resize(span);
    double wsum = 0;
    for (int i = -o.nl; i <= o.nr; ++i) wsum += (w[i + o.nl] = static_cast<float>(std::exp(-o.alpha * std::abs(i))));
    for (float& x : w) x = static_cast<float>(x / wsum);
    if (db.contextNl != o.nl || db.contextNr != o.nr)
      ownLists = detail::makeLists(db, db.visemeLevel, o.nl, o.nr, ownListOf, ownContexts);
    lists = ownLists.empty() ? &db.lists : &ownLists;
    contextOf = ownLists.empty() ? &db.contexts : &ownContexts;
    listOf = ownLists.empty() ? &db.listOf : &ownListOf;
    closures = o.closurePenalty > 0 &&
               std::any_of(db.opening.begin(), db.opening.end(), [](float x) { return std::isfinite(x); });
    // The graph: per frame the beam of candidates with their target costs (Eq. 3-2, 3-3).
    ws.nodes.clear();
    ws.offset.assign(n + 1, 0);
    ws.rows.assign(static_cast<size_t>(span) * kRow, 0.f);
    closedOfList.assign(closures ? lists->size() : 0, {});
    closedRunsOfList.assign(closures ? lists->size() : 0, {});
    closedListed.assign(lists->size(), 0);
    // Viterbi (Eq. 3-7): acc(t, j) = WTC TC(j) + min_i [acc(t-1, i) + WCC CC(j, i)], in two
    // layers inside closure windows: "closed seen" (S) and "still open" (P); a window left open
    // costs the penalty. Back pointers keep (previous node << 1 | its layer).
    k = db.featureCount;
    norm = k ? 1.f / static_cast<float>(k) : 0.f;
    skipTable.resize(o.skipFrames + 1);
    for (int d = 0; d <= o.skipFrames; ++d) skipTable[d] = static_cast<float>(o.skipCost(d, d < o.skipFrames));
    ws.accS.clear(), ws.accP.clear(), ws.ccS.clear(), ws.ccP.clear(), ws.backS.clear(), ws.backP.clear();
    penalty = static_cast<float>(o.closurePenalty);
    const double trajectoryWeight = withOpeningTarget ? o.acousticTrajectoryWeight : o.trajectoryWeight;
    followTrajectory = trajectoryWeight > 0 && !db.opening.empty();
    wtr = static_cast<float>(trajectoryWeight);
    // Continuations of another viseme class than the target's only where the search follows an
    // opening target (SelectionOptions::continuations).
    acrossClasses = followTrajectory && withOpeningTarget;
    wcc = static_cast<float>(o.concatWeight), wv = static_cast<float>(o.visualWeight),
    wtc = static_cast<float>(o.targetWeight);
  }

  bool isClosed(int32_t e) const { return closures && db.opening[e] <= o.closedMm; }
  const Node* state(int t) const { return ws.nodes.data() + ws.offset[t]; }
  size_t stateSize(int t) const { return ws.offset[t + 1] - ws.offset[t]; }
  float offTrajectory(int t, int32_t e) const {
    if (!followTrajectory || !std::isfinite(ws.trajectory[t]) || !std::isfinite(db.opening[e])) return 0.f;
    return wtr * std::abs(db.opening[e] - ws.trajectory[t]);
  }

  /// Closure windows: each run of m, b, p with one frame either side, numbered in ws.window (-1
  /// outside); returns how many. Two runs one frame apart ("by p") each keep a window of their
  /// own, the frame between going to the first: one closed sample must not pass both.
  int markClosureWindows() {
    std::vector<int>& window = ws.window;
    window.assign(n, -1);
    if (!closures) return 0;
    int id = -1, lastEnd = -10;
    for (int t = 0; t < n;) {
      if (!isBilabial(target[t])) {
        ++t;
        continue;
      }
      int e = t;
      while (e + 1 < n && isBilabial(target[e + 1])) ++e;
      const int a = std::max({0, t - 1, lastEnd + 1}), b = std::min(n - 1, e + 1);
      ++id;
      for (int q = a; q <= b; ++q) window[q] = id;
      lastEnd = b;
      t = e + 1;
    }
    return id + 1;
  }

  /// The target trajectory of the opening (beyond the thesis), ws.trajectory: the opening
  /// target where given, else the database's context means smoothed 1-2-1; NaN where none.
  void planTrajectory(const std::vector<float>* openingTarget) {
    std::vector<float>& trajectory = ws.trajectory;
    trajectory.assign(n, NAN);
    if (followTrajectory && openingTarget) {
      if (openingTarget->size() != static_cast<size_t>(n))
        throw DataError("unit selection: the opening target has " + std::to_string(openingTarget->size()) +
                        " frames, the target " + std::to_string(n));
      trajectory = *openingTarget;
    } else if (followTrajectory) {
      std::vector<uint8_t> ph(n);
      for (int t = 0; t < n; ++t) ph[t] = static_cast<uint8_t>(index(target[t]));
      std::vector<std::array<uint32_t, 3>>& keys = ws.keys;
      keys.clear();
      contextKeys(ph.data(), ph.size(), keys);
      std::vector<float>& raw = ws.rawTrajectory;
      raw.resize(n);
      for (int t = 0; t < n; ++t) {
        int level = -1;
        const float m = db.meanOpening(keys[t], &level);
        raw[t] = level == 0 ? m : NAN;
      }
      // Smoothed (1-2-1 over the known neighbours): the means jump where the context key changes.
      detail::smooth121(raw, trajectory);
    }
  }

  /// The beam of Eq. 3-3 of frame t over its target's candidate list (the rows of M for its
  /// context, weighted: TC = sum_i rows_i[U(u+i)]); returns the list's index.
  int addBeam(int t) {
    std::vector<float>& rows = ws.rows;
    for (int i = 0; i < span; ++i) {
      const int tt = t + i - o.nl;
      const Phoneme p = (tt < 0 || tt >= n) ? Phoneme::Sil : target[tt];
      const auto& d = db.distances.d[index(p)];
      for (int q = 0; q < kPhonemeCount; ++q) rows[static_cast<size_t>(i) * kRow + q] = w[i] * d[q];
    }
    const int li = (*listOf)[index(target[t])];
    const auto& list = (*lists)[li];
    const size_t count = list.entries.size();
    const size_t keep = std::min<size_t>(count, static_cast<size_t>(o.maxLen));
#ifdef THEAD_HAVE_X86_KERNELS
    if (simd == Simd::Avx512Bw && list.groups() > 4 * keep + 256) {
      screenedBeam(list, *contextOf, span, rows, o, ws, ws.nodes);
    } else
#endif
    {
      std::vector<float>& tc = ws.tc;
      tc.resize(list.groups());
      targetCost(list.contexts.data(), list.groups(), span, rows.data(), tc.data());
      expandGroups(list, nullptr, list.groups(), tc.data(), keep, ws.screenEntries, ws.screenTc);
      ws.beam.choose(ws.screenEntries.data(), ws.screenTc.data(), ws.screenEntries.size(), o, ws.nodes);
    }
    return li;
  }

  /// At an m, b, p the best closed samples of list li join frame t's beam.
  void addClosedSamples(int t, int li) {
    if (!(closures && isBilabial(target[t]) && o.closedCandidates > 0)) return;
    const auto& list = (*lists)[li];
    std::vector<int32_t>& entries = closedOfList[li];
    std::vector<uint32_t>& runs = closedRunsOfList[li];
    const size_t cap = static_cast<size_t>(o.closedCandidates);
    if (!closedListed[li]) {
      for (size_t g = 0; g < list.groups(); ++g) {
        const size_t from = entries.size();
        for (uint32_t q = list.groupStart[g]; q < list.groupStart[g + 1] && entries.size() - from < cap; ++q)
          if (isClosed(list.groupEntries[q])) entries.push_back(list.groupEntries[q]);
        if (entries.size() > from) runs.push_back(static_cast<uint32_t>(from));
      }
      runs.push_back(static_cast<uint32_t>(entries.size()));
      closedListed[li] = 1;
    }
    std::vector<Node>& closed = ws.closed;
    std::vector<Node>& nodes = ws.nodes;
    closed.clear();
    // One cost per group: its entries share their context.
    for (size_t r = 0; r + 1 < runs.size(); ++r) {
      const float tc =
          exactCost(contextOf->data() + static_cast<size_t>(entries[runs[r]]) * span, span, ws.rows.data());
      for (uint32_t q = runs[r]; q < runs[r + 1]; ++q) closed.push_back({entries[q], tc});
    }
    const size_t c = std::min<size_t>(closed.size(), static_cast<size_t>(o.closedCandidates));
    std::partial_sort(closed.begin(), closed.begin() + static_cast<std::ptrdiff_t>(c), closed.end(),
                      [](const Node& a, const Node& b) { return a.tc < b.tc || (a.tc == b.tc && a.entry < b.entry); });
    for (size_t q = 0; q < c; ++q)
      if (std::none_of(nodes.begin() + static_cast<std::ptrdiff_t>(ws.offset[t]), nodes.end(),
                       [&](const Node& x) { return x.entry == closed[q].entry; }))
        nodes.push_back(closed[q]);
  }

  /// Beyond the thesis: the recorded successors of the best partial paths so far join frame
  /// t's beam, so that a segment that follows the target can go on past the frames where its
  /// sample left the beam of Eq. 3-3 (SelectionOptions::continuations).
  void addContinuations(int t, int li) {
    if (!(t > 0 && o.continuations > 0)) return;
    std::vector<Node>& nodes = ws.nodes;
    const size_t p0 = ws.offset[t - 1], np = ws.offset[t] - p0;
    std::vector<std::pair<float, uint32_t>>& best = ws.best;
    best.clear();
    for (size_t i = 0; i < np; ++i)
      if (const float a = std::min(ws.accS[p0 + i], ws.accP[p0 + i]); a < kInf)
        best.emplace_back(a, static_cast<uint32_t>(i));
    const size_t m = std::min(best.size(), static_cast<size_t>(o.continuations));
    std::partial_sort(best.begin(), best.begin() + static_cast<std::ptrdiff_t>(m), best.end());
    const size_t beamEnd = nodes.size();
    for (size_t i = 0; i < m; ++i) {
      const int32_t e = nodes[p0 + best[i].second].entry + 1;
      if (static_cast<size_t>(e) >= db.size() || db.sequence[e] != db.sequence[e - 1] ||
          db.frame[e] != db.frame[e - 1] + 1)
        continue;
      if (!acrossClasses && (*listOf)[db.phoneme[e]] != li) continue;
      if (std::any_of(nodes.begin() + static_cast<std::ptrdiff_t>(ws.offset[t]),
                      nodes.begin() + static_cast<std::ptrdiff_t>(beamEnd),
                      [&](const Node& x) { return x.entry == e; }))
        continue;
      nodes.push_back({e, exactCost(contextOf->data() + static_cast<size_t>(e) * span, span, ws.rows.data())});
    }
  }

  /// Frame t's candidates are all in: its state ends here and gets its cost and back pointers.
  void closeState(int t) {
    const size_t size = ws.nodes.size();
    ws.offset[t + 1] = size;
    ws.accS.resize(size, kInf), ws.accP.resize(size, kInf), ws.ccS.resize(size, 0.f), ws.ccP.resize(size, 0.f);
    ws.backS.resize(size, -1), ws.backP.resize(size, -1);
  }

  /// The first state: its own costs.
  void firstState() {
    for (size_t j = 0; j < stateSize(0); ++j) {
      const float c = wtc * state(0)[j].tc + offTrajectory(0, state(0)[j].entry);
      if (ws.window[0] >= 0 && !isClosed(state(0)[j].entry))
        ws.accP[j] = c;
      else
        ws.accS[j] = c;
    }
  }

  /// The Viterbi step into the state of frame t (t > 0).
  void viterbiStep(int t) {
    const std::vector<int>& window = ws.window;
    std::vector<float>&accS = ws.accS, &accP = ws.accP, &ccS = ws.ccS, &ccP = ws.ccP;
    std::vector<int32_t>&backS = ws.backS, &backP = ws.backP;
    std::vector<float>&cols = ws.cols, &cost = ws.cost, &raw = ws.raw, &yy = ws.yy;
    std::vector<int32_t>&prevSeq = ws.prevSeq, &prevFrame = ws.prevFrame;
    const Node* cur = state(t);
    const Node* prev = state(t - 1);
    const size_t nc = stateSize(t), np = stateSize(t - 1), stride = (np + 15) / 16 * 16;
    // The previous state's features, feature-major, and where its samples were recorded.
    cols.assign(static_cast<size_t>(k) * stride, 0.f);
    prevSeq.resize(np), prevFrame.resize(np);
    for (size_t i = 0; i < np; ++i) {
      const float* f = db.features.data() + static_cast<size_t>(prev[i].entry) * k;
      for (int c = 0; c < k; ++c) cols[static_cast<size_t>(c) * stride + i] = f[c];
      prevSeq[i] = db.sequence[prev[i].entry], prevFrame[i] = db.frame[prev[i].entry];
    }
    yy.assign(stride, 0.f);
    for (int c = 0; c < k; ++c)
      for (size_t i = 0; i < np; ++i)
        yy[i] += cols[static_cast<size_t>(c) * stride + i] * cols[static_cast<size_t>(c) * stride + i];
    cost.resize(stride), raw.resize(stride);
    const size_t p0 = ws.offset[t - 1], c0 = ws.offset[t];
    const bool prevPending =
        std::any_of(accP.begin() + static_cast<std::ptrdiff_t>(p0),
                    accP.begin() + static_cast<std::ptrdiff_t>(ws.offset[t]), [](float x) { return x < kInf; });
    const bool enter = window[t] >= 0 && window[t] != window[t - 1];
    const bool leave = window[t - 1] >= 0 && window[t] != window[t - 1];
    for (size_t j = 0; j < nc; ++j) {
      const int32_t u = cur[j].entry;
      // Visual distances from this candidate to every one of the previous state (Eq. 3-4/3-5),
      // as costs to another sequence; then the few of the same sequence get their skip cost.
      detail::joinCosts(db.features.data() + static_cast<size_t>(u) * k, cols.data(), yy.data(), stride, stride, k,
                        o.distance == VisualDistance::Block, norm, wv, skipTable[o.skipFrames],
                        raw.data());  // over the padded width: no remainder loop
      const int32_t su = db.sequence[u], fu = db.frame[u];
      for (size_t i = 0; i < np; ++i) {
        if (prevSeq[i] != su) continue;
        const int64_t d = std::abs(static_cast<int64_t>(fu) - prevFrame[i]);  // (any frame numbers: no overflow)
        // A recorded successor joins for free: the frames were recorded one after the other, so
        // they are smooth whatever the features say (the reason of the skip cost, §3.3.3).
        if (static_cast<int64_t>(fu) == static_cast<int64_t>(prevFrame[i]) + 1)
          raw[i] = 0.f;
        else if (d < o.skipFrames)
          raw[i] += skipTable[d] - skipTable[o.skipFrames];
      }
      // Best predecessor in each layer.
      float bestS = kInf, bestP = kInf;
      int32_t argS = -1, argP = -1;
      float ccBestS = 0, ccBestP = 0;
      if (const size_t i = detail::argminPlus(accS.data() + p0, raw.data(), wcc, np, cost.data(), bestS); i < np)
        argS = static_cast<int32_t>(i << 1), ccBestS = raw[i];
      if (prevPending)
        if (const size_t i = detail::argminPlus(accP.data() + p0, raw.data(), wcc, np, cost.data(), bestP); i < np)
          argP = static_cast<int32_t>(i << 1 | 1), ccBestP = raw[i];
      const float own = wtc * cur[j].tc + offTrajectory(t, u);
      const bool closedHere = isClosed(u);
      float s = kInf, pnd = kInf;
      int32_t bs = -1, bp = -1;
      float cs = 0, cp = 0;
      auto takeS = [&](float c, int32_t arg, float cc) {
        if (arg >= 0 && c < s) s = c, bs = arg, cs = cc;
      };
      auto takeP = [&](float c, int32_t arg, float cc) {
        if (arg >= 0 && c < pnd) pnd = c, bp = arg, cp = cc;
      };
      if (window[t] < 0 || enter) {
        // A fresh start: whatever came before is settled (an open window pays on leaving).
        const float fromP = leave ? bestP + penalty : kInf;
        const bool pWins = fromP < bestS;
        const float base = pWins ? fromP : bestS;
        const int32_t arg = pWins ? argP : argS;
        const float cc = pWins ? ccBestP : ccBestS;
        if (window[t] >= 0 && !closedHere)
          takeP(base, arg, cc);
        else
          takeS(base, arg, cc);
      } else {
        takeS(bestS, argS, ccBestS);
        if (closedHere)
          takeS(bestP, argP, ccBestP);
        else
          takeP(bestP, argP, ccBestP);
      }
      accS[c0 + j] = s < kInf ? s + own : kInf;
      accP[c0 + j] = pnd < kInf ? pnd + own : kInf;
      backS[c0 + j] = bs, backP[c0 + j] = bp;
      ccS[c0 + j] = cs, ccP[c0 + j] = cp;
    }
  }

  /// The best end (an open last window pays), then the path back from it into result.
  void backtrack(SelectionResult& result) const {
    const size_t e0 = ws.offset[n - 1];
    float best = kInf;
    int32_t arg = 0;
    for (size_t j = 0; j < stateSize(n - 1); ++j) {
      if (ws.accS[e0 + j] < best) best = ws.accS[e0 + j], arg = static_cast<int32_t>(j << 1);
      if (ws.accP[e0 + j] + penalty < best) best = ws.accP[e0 + j] + penalty, arg = static_cast<int32_t>(j << 1 | 1);
    }
    result.totalCost = best;
    result.path.resize(n);
    // Costs that are not numbers (a damaged database) leave no path to follow back.
    const auto noPath = [] {
      return DataError("unit selection found no path: the model's features or distances are not numbers (damaged?)");
    };
    for (int t = n - 1; t >= 0; --t) {
      if (arg < 0 || static_cast<size_t>(arg >> 1) >= stateSize(t)) throw noPath();
      const size_t j = static_cast<size_t>(arg >> 1);
      const bool pending = arg & 1;
      const size_t at = ws.offset[t] + j;
      SelectedFrame& f = result.path[t];
      f.entry = state(t)[j].entry;
      f.sequence = db.sequence[f.entry];
      f.frame = db.frame[f.entry];
      f.target = target[t];
      f.targetCost = state(t)[j].tc;
      f.concatCost = pending ? ws.ccP[at] : ws.ccS[at];
      f.accumulated = pending ? ws.accP[at] : ws.accS[at];
      arg = pending ? ws.backP[at] : ws.backS[at];
    }
  }

  /// Which closure windows the path passed open (their first frames).
  std::vector<int> missedClosures(const SelectionResult& result) const {
    std::vector<int> missed;
    const std::vector<int>& window = ws.window;
    for (int t = 0; t < n;) {
      if (window[t] < 0) {
        ++t;
        continue;
      }
      int e = t;
      bool hit = false;
      for (; e < n && window[e] == window[t]; ++e) hit = hit || isClosed(result.path[e].entry);
      if (!hit) missed.push_back(t);
      t = e;
    }
    return missed;
  }
};

}  // namespace

SelectionResult selectUnits(const SelectionDatabase& db, const std::vector<Phoneme>& target, const SelectionOptions& o,
                            const std::vector<float>* openingTarget) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("unit selection: " + why);
  if (db.size() == 0) throw DataError("unit selection: the database has no samples");
  if (db.lists.empty()) throw DataError("unit selection: the lookup table is missing (buildLookup)");
  SelectionResult result;
  if (target.empty()) return result;
  thread_local Workspace ws;
  Search search(db, target, o, ws, openingTarget != nullptr);
  result.closureWindows = search.markClosureWindows();
  search.planTrajectory(openingTarget);
  result.trajectory = ws.trajectory;
  // Frame by frame: the state's candidates (the beam, the closed samples at an m, b, p, the
  // continuations of the best paths so far), then its Viterbi step.
  for (int t = 0; t < search.n; ++t) {
    const int list = search.addBeam(t);
    search.addClosedSamples(t, list);
    search.addContinuations(t, list);
    search.closeState(t);
    if (t == 0)
      search.firstState();
    else
      search.viterbiStep(t);
  }
  result.graphNodes = static_cast<int64_t>(ws.nodes.size());
  search.backtrack(result);
  result.missedClosures = search.missedClosures(result);
  return result;
}

}  // namespace thead::core
