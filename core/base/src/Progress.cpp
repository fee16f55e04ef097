#include "thead/base/Progress.h"

#include <algorithm>

namespace thead::core {

void SubProgress::report(double fraction, std::string_view stage) {
  parent_.report(begin_ + (end_ - begin_) * std::clamp(fraction, 0.0, 1.0), stage);
}

}  // namespace thead::core
