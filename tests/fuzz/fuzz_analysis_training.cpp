// Fuzz target: the analysis training file. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/analysis/FaceAnalysis.h"

using namespace thead;

THEAD_FUZZ_TARGET(analysis_training) {
  const auto path = fuzz::writeScratch("training.json", fuzz::asText(data, size));
  fuzz::expectClean([&] { (void)core::AnalysisTraining::read(path); });
  return 0;
}
