#pragma once
// Objective evaluation of unit selection (thesis §3.3.10, Fig. 3.15): leave-one-out -- a sentence
// taken out of the database is synthesized from its own labels with the rest, and the chosen
// samples' inner lip opening is compared with the recorded one.

#include <string>
#include <vector>

#include "thead/synthesis/UnitSelection.h"

namespace thead::core {

struct LeaveOneOutResult {
  std::string sentence;
  std::vector<Phoneme> target;       ///< per frame (the sentence's kept frames)
  std::vector<double> recorded;      ///< inner lip opening, mm, per frame
  std::vector<double> synthesized;   ///< of the chosen samples
  double correlation = 0;            ///< Pearson, over frames where both are measured
  double rmsMm = 0;
  int closures = 0;                  ///< m, b, p segments of the target
  int closuresHit = 0;               ///< ... where a chosen sample within +-1 frame is closed
  double averageSegmentLength = 0, averageTargetCost = 0;
  double averageJunctionDistance = 0;  ///< visual distance where segments meet
  int64_t graphNodes = 0;
};

/// Leave-one-out of one sentence of db (its sequence removed from the search). A frame is
/// closed when its opening is at most closedMm. Throws DataError for an unknown sentence.
LeaveOneOutResult leaveOneOut(const SelectionDatabase& db, const std::string& sentence, const SelectionOptions& options,
                              double closedMm = 1.0);

}  // namespace thead::core
