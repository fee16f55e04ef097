#pragma once
// The best path of a unit selection as a table (thesis Fig. 3.7): per output frame the target
// triphone, the chosen sample's triphone in its own recording, the accumulated, target and
// concatenation costs, where the sample was recorded, and its inner lip opening.

#include <string>

#include "thead/synthesis/UnitSelection.h"

namespace thead::core {

/// TSV with a header line: frame, target, chosen, accumulated, target_cost, concat_cost,
/// sentence, sample_frame, opening_mm (empty where not measured).
std::string bestPathTsv(const SelectionDatabase& db, const SelectionResult& selection);

}  // namespace thead::core
