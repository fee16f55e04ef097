#include "thead/speech/FrameAcoustics.h"

#include <algorithm>

#include "thead/speech/BoundaryModel.h"

namespace thead::core {

FrameAcoustics frameAcoustics(const AudioBuffer& audio, const std::vector<double>& frameTimes) {
  const bool ready = audio.sampleRate == 16000 && audio.channels == 1;
  const BoundaryCepstra cep = boundaryCepstra(ready ? audio : resample(audio, 16000, 1));
  FrameAcoustics out;
  out.frames.assign(frameTimes.size(), FrameAcoustics::Vector{});
  const int count = static_cast<int>(cep.frames.size());
  for (size_t i = 0; i < frameTimes.size(); ++i) {
    const double c = frameTimes[i] + FrameAcoustics::kCentreSeconds;
    const int a = cep.edgeAt(c - FrameAcoustics::kHalfSpanSeconds),
              b = std::min(count, cep.edgeAt(c + FrameAcoustics::kHalfSpanSeconds));
    if (b <= a) continue;
    FrameAcoustics::Vector& v = out.frames[i];
    for (int e = a; e < b; ++e)
      for (int k = 0; k < FrameAcoustics::kCoefficients; ++k) v[k] += cep.frames[e][k];
    for (float& x : v) x /= static_cast<float>(b - a);
  }
  return out;
}

}  // namespace thead::core
