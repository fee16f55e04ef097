#include "thead/synthesis/Evaluation.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "thead/base/Error.h"
#include "thead/base/Statistics.h"
#include "thead/synthesis/PathTable.h"

namespace thead::core {
namespace {

/// Whether any finite value of v within [a, b] is at most limit.
bool closedWithin(const std::vector<double>& v, int a, int b, double limit) {
  for (int k = std::max(0, a); k <= std::min(static_cast<int>(v.size()) - 1, b); ++k)
    if (std::isfinite(v[k]) && v[k] <= limit) return true;
  return false;
}

/// The context-mean reference of LeaveOneOutResult for the entries of `seq` in db: the
/// means of rest (which does not hold seq).
std::vector<double> contextMeans(const SelectionDatabase& db, int32_t seq, const SelectionDatabase& rest) {
  size_t begin = 0;
  while (begin < db.size() && db.sequence[begin] != seq) ++begin;
  size_t end = begin;
  while (end < db.size() && db.sequence[end] == seq) ++end;
  std::vector<std::array<uint32_t, 3>> keys;
  contextKeys(db.phoneme.data() + begin, end - begin, keys);
  std::vector<double> out;
  for (const auto& k : keys) out.push_back(rest.meanOpening(k));
  return out;
}

/// Leave-one-out of one sequence of db against the database `rest` (db without it, or smaller).
LeaveOneOutResult evaluate(const SelectionDatabase& db, int32_t seq, const SelectionDatabase& rest,
                           const SelectionOptions& o, bool withPath) {
  LeaveOneOutResult r;
  r.sentence = db.sequenceNames[seq];
  std::vector<float> sound;  // the sentence's own sound, for the acoustic target
  constexpr int D = SelectionDatabase::kAcousticDims;
  for (size_t e = 0; e < db.size(); ++e)
    if (db.sequence[e] == seq) {
      r.target.push_back(static_cast<Phoneme>(db.phoneme[e]));
      r.recorded.push_back(db.opening.empty() ? NAN : db.opening[e]);
      r.recordedIds.push_back(db.frameId[e]);
      if (db.hasAcoustics())
        sound.insert(sound.end(), db.acoustics.begin() + e * D, db.acoustics.begin() + (e + 1) * D);
    }
  std::vector<float> heard;
  r.acousticTarget =
      o.acousticNeighbours > 0 && o.acousticTrajectoryWeight > 0 && rest.hasAcoustics() && db.hasAcoustics();
  if (r.acousticTarget) heard = acousticOpeningTarget(rest, r.target, sound, o);
  SelectionResult s = selectUnits(rest, r.target, o, r.acousticTarget ? &heard : nullptr);
  r.graphNodes = s.graphNodes;
  r.averageSegmentLength = s.averageSegmentLength();
  r.averageTargetCost = s.averageTargetCost();
  if (withPath) r.pathTsv = bestPathTsv(rest, s);
  int junctions = 0;
  for (size_t t = 0; t < s.path.size(); ++t) {
    r.synthesized.push_back(rest.opening.empty() ? NAN : rest.opening[s.path[t].entry]);
    r.chosenIds.push_back(rest.frameId[s.path[t].entry]);
    if (t > 0 && (s.path[t].sequence != s.path[t - 1].sequence || s.path[t].frame != s.path[t - 1].frame + 1)) {
      r.averageJunctionDistance += rest.visualDistance(s.path[t].entry, s.path[t - 1].entry);
      ++junctions;
    }
  }
  if (junctions) r.averageJunctionDistance /= junctions;
  // Correlation and RMS over frames where both are measured; undefined (NaN) without two
  // measured frames or without variance: a sentence whose mouth the analysis lost says nothing
  // of the synthesis.
  double se = 0;
  int n = 0;
  for (size_t t = 0; t < r.recorded.size(); ++t) {
    const double x = r.recorded[t], y = r.synthesized[t];
    if (std::isfinite(x) && std::isfinite(y)) se += (x - y) * (x - y), ++n;
  }
  r.rmsMm = n > 0 ? std::sqrt(se / n) : NAN;
  r.correlation = pearson(r.recorded, r.synthesized);
  r.contextMeanCorrelation = pearson(r.recorded, contextMeans(db, seq, rest));
  // Closures: every m, b, p run of the target needs a closed chosen sample within +-1 frame.
  const int frames = static_cast<int>(r.target.size());
  for (int t = 0; t < frames;) {
    if (!isBilabial(r.target[t])) {
      ++t;
      continue;
    }
    int end = t;
    while (end + 1 < frames && isBilabial(r.target[end + 1])) ++end;
    const bool hit = closedWithin(r.synthesized, t - 1, end + 1, o.closedMm);
    ++r.closures;
    r.closuresHit += hit;
    if (!hit) r.missedClosures.push_back(t);
    if (closedWithin(r.recorded, t - 1, end + 1, o.closedMm)) {
      ++r.recordedClosures;
      r.recordedClosuresHit += hit;
    }
    t = end + 1;
  }
  return r;
}

int32_t sequenceOrThrow(const SelectionDatabase& db, const std::string& sentence) {
  const int32_t seq = db.sequenceOf(sentence);
  if (seq < 0) throw DataError("the model has no sentence \"" + sentence + "\" to leave out");
  return seq;
}

}  // namespace

LeaveOneOutResult leaveOneOut(const SelectionDatabase& db, const std::string& sentence, const SelectionOptions& o,
                              bool withPath) {
  const int32_t seq = sequenceOrThrow(db, sentence);
  return evaluate(db, seq, db.without(seq), o, withPath);
}

EvaluationReport summarize(const std::vector<LeaveOneOutResult>& results) {
  EvaluationReport s;
  int64_t frames = 0, nodes = 0;
  int rmsCount = 0, contextCount = 0;
  for (const auto& r : results) {
    ++s.sentences;
    if (std::isfinite(r.correlation)) s.correlation += r.correlation, ++s.correlated;
    if (std::isfinite(r.contextMeanCorrelation)) s.contextMeanCorrelation += r.contextMeanCorrelation, ++contextCount;
    if (std::isfinite(r.rmsMm)) s.rmsMm += r.rmsMm, ++rmsCount;
    s.segmentLength += r.averageSegmentLength;
    s.targetCost += r.averageTargetCost, s.junctionDistance += r.averageJunctionDistance;
    s.closures += r.closures, s.closuresHit += r.closuresHit;
    s.recordedClosures += r.recordedClosures, s.recordedClosuresHit += r.recordedClosuresHit;
    s.acousticTargets += r.acousticTarget ? 1 : 0;
    frames += static_cast<int64_t>(r.target.size()), nodes += r.graphNodes;
  }
  if (s.sentences) {
    const double n = s.sentences;
    s.correlation = s.correlated ? s.correlation / s.correlated : NAN;
    s.rmsMm = rmsCount ? s.rmsMm / rmsCount : NAN;
    s.contextMeanCorrelation = contextCount ? s.contextMeanCorrelation / contextCount : NAN;
    s.segmentLength /= n, s.targetCost /= n, s.junctionDistance /= n;
  }
  s.graphNodesPerFrame = frames ? static_cast<double>(nodes) / frames : 0;
  return s;
}

namespace {
struct ParameterName {
  SweepParameter p;
  std::string_view name;
};
constexpr ParameterName kParameters[] = {{SweepParameter::Skip, "skip"},
                                         {SweepParameter::Visual, "visual"},
                                         {SweepParameter::Concat, "concat"},
                                         {SweepParameter::Target, "target"},
                                         {SweepParameter::Alpha, "alpha"},
                                         {SweepParameter::Context, "context"},
                                         {SweepParameter::MinCost, "mincost"},
                                         {SweepParameter::MaxCost, "maxcost"},
                                         {SweepParameter::MinLen, "minlen"},
                                         {SweepParameter::MaxLen, "maxlen"},
                                         {SweepParameter::DatabaseSize, "dbsize"},
                                         {SweepParameter::ClosurePenalty, "closure"},
                                         {SweepParameter::ClosedMm, "closed"},
                                         {SweepParameter::Trajectory, "trajectory"},
                                         {SweepParameter::AcousticShare, "acoustic"},
                                         {SweepParameter::AcousticNeighbours, "neighbours"},
                                         {SweepParameter::AcousticTrajectory, "acoustic-trajectory"},
                                         {SweepParameter::Continuations, "continuations"}};
}  // namespace

SweepParameter sweepParameterFromName(std::string_view name) {
  for (const auto& p : kParameters)
    if (p.name == name) return p.p;
  std::string all;
  for (const auto& p : kParameters) all += (all.empty() ? "" : ", ") + std::string(p.name);
  throw DataError("no sweep parameter \"" + std::string(name) + "\"; the parameters are " + all);
}

std::string_view sweepParameterName(SweepParameter p) {
  for (const auto& x : kParameters)
    if (x.p == p) return x.name;
  return "?";
}

SelectionOptions withParameter(SelectionOptions o, SweepParameter p, double v) {
  switch (p) {
    case SweepParameter::Skip:
      o.skipBase = v;
      break;
    case SweepParameter::Visual:
      o.visualWeight = v;
      break;
    case SweepParameter::Concat:
      o.concatWeight = v;
      break;
    case SweepParameter::Target:
      o.targetWeight = v;
      break;
    case SweepParameter::Alpha:
      o.alpha = v;
      break;
    case SweepParameter::Context:
      o.nl = o.nr = static_cast<int>(std::lround(v));
      break;
    case SweepParameter::MinCost:
      o.minCost = v;
      break;
    case SweepParameter::MaxCost:
      o.maxCost = v;
      break;
    case SweepParameter::MinLen:
      o.minLen = static_cast<int>(std::lround(v));
      break;
    case SweepParameter::MaxLen:
      o.maxLen = static_cast<int>(std::lround(v));
      break;
    case SweepParameter::ClosurePenalty:
      o.closurePenalty = v;
      break;
    case SweepParameter::ClosedMm:
      o.closedMm = v;
      break;
    case SweepParameter::Trajectory:
      o.trajectoryWeight = v;
      break;
    case SweepParameter::AcousticShare:
      o.acousticShare = v;
      break;
    case SweepParameter::AcousticNeighbours:
      o.acousticNeighbours = static_cast<int>(std::lround(v));
      break;
    case SweepParameter::AcousticTrajectory:
      o.acousticTrajectoryWeight = v;
      break;
    case SweepParameter::Continuations:
      o.continuations = static_cast<int>(std::lround(v));
      break;
    case SweepParameter::DatabaseSize:
      break;
  }
  return o;
}

std::vector<SweepPoint> sweep(const SelectionDatabase& db, const std::vector<std::string>& sentences,
                              SweepParameter parameter, const std::vector<double>& values,
                              const SelectionOptions& options, ProgressSink& progress) {
  std::vector<int32_t> seqs;
  for (const auto& s : sentences) seqs.push_back(sequenceOrThrow(db, s));
  std::vector<SweepPoint> out;
  std::vector<SelectionDatabase> rests;
  for (size_t vi = 0; vi < values.size(); ++vi) {
    if (progress.cancelRequested()) break;
    const double v = values[vi];
    const SelectionOptions o = withParameter(options, parameter, v);
    std::string why;
    if (!o.isValid(&why))
      throw DataError("sweep of " + std::string(sweepParameterName(parameter)) + " at " + std::to_string(v) + ": " +
                      why);
    if (parameter == SweepParameter::DatabaseSize && !(v >= 1))
      throw DataError("sweep of dbsize: at least one sentence");
    std::vector<LeaveOneOutResult> results;
    for (size_t k = 0; k < seqs.size(); ++k) {
      if (parameter == SweepParameter::DatabaseSize) {
        results.push_back(
            evaluate(db, seqs[k], db.firstSequences(static_cast<int>(std::lround(v)), seqs[k]), o, false));
        continue;
      }
      if (rests.size() <= k) rests.push_back(db.without(seqs[k]));  // the same at every value
      results.push_back(evaluate(db, seqs[k], rests[k], o, false));
    }
    out.push_back({v, summarize(results)});
    progress.report(static_cast<double>(vi + 1) / values.size(),
                    std::string(sweepParameterName(parameter)) + " = " + std::to_string(v));
  }
  return out;
}

}  // namespace thead::core
