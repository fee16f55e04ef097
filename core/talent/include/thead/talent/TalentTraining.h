#pragma once
// The analysis training file of a virtual-talent session, written from its ground truth: the
// feature points of a few frames as a technician would mark them, and colour samples of skin,
// lips and hair taken where the truth says they are.

#include "thead/analysis/FaceAnalysis.h"
#include "thead/session/Session.h"

namespace thead::core {

/// Marks `frames` frames spread over the first sentences of a talent session. Throws
/// DataError when the session has no truth (not a virtual-talent session).
AnalysisTraining trainingFromTruth(const Session& session, int frames = 4);

/// Puts a talent session's ground truth (truth/ID.csv) where the analysis writes its result
/// (analysis/ID.csv), replacing it: a perfect analysis, to test what comes after it. Returns
/// the sentences copied; throws DataError when the session has no truth, IoError on failure.
int truthAsAnalysis(const Session& session);

}  // namespace thead::core
