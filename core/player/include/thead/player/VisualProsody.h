#pragma once
// Head movement for synthesis (thesis §3.4.2-3.4.5): a library of normalized head motions around
// pitch accents, drawn with the thesis's probabilities at each accent (P(nod | *) = 0.42,
// P(nod + overshoot | *) = 0.18, P(sideways | *) = 0.2, otherwise none), superimposed on a
// base motion of random sinusoids per angle and shoulder shift, plus small reactive nods where
// the jaw opens after a closure. The result is a HeadMotion per output frame (Pose.h), relative
// to the talent's rest pose and articulated as in Fig. 3.19.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "thead/base/Time.h"
#include "thead/geometry/Pose.h"
#include "thead/labels/LabelTimeline.h"

namespace thead::core {

enum class ProsodicMotion { Nod, NodOvershoot, Sideways };
std::string_view prosodicMotionName(ProsodicMotion kind);  ///< "nod", "nod+overshoot", "sideways"
std::optional<ProsodicMotion> prosodicMotionFromName(std::string_view name);

/// One normalized motion (§3.4.3): head angles per frame, entering and leaving at the frontal
/// pose (all angles zero), with the frame of the accent it belongs to.
struct MotionSegment {
  ProsodicMotion kind = ProsodicMotion::Nod;
  double fps = 30;
  int accentFrame = 0;                  ///< index into rotationDeg
  std::vector<glm::dvec3> rotationDeg;  ///< rx, ry, rz (Pose.h), first and last all zero
  std::string source;                   ///< "built-in", or "SENTENCE@SECONDS" where it was recorded
  Seconds duration() const { return Seconds(rotationDeg.size() / fps); }
};

struct MotionLibrary {
  std::vector<MotionSegment> motions;

  /// The built-in library: two simple nods, two nods with overshoot, sideways motions to
  /// either side, of the amplitudes and durations of the thesis's Fig. 3.17-3.18 (2-4 degrees,
  /// 0.4-0.8 s).
  static MotionLibrary builtIn();
  std::vector<const MotionSegment*> of(ProsodicMotion kind) const;
  /// JSON (format thead-motion-library, version 1). read throws DataError naming the file.
  void write(const std::filesystem::path& path) const;
  static MotionLibrary read(const std::filesystem::path& path);
};

/// Normalizes a recorded motion around an accent (§3.4.3): the angles (relative to the rest
/// pose) of a sentence, the accent's frame; left and right of it, within maxHalfFrames, the
/// frames whose pose is nearest the frontal one bound the segment, which is then extended at
/// each end by a cubic (3rd-degree, zero slope at both ends) over extendFrames so that it
/// starts and ends exactly at the frontal pose.
/// nullopt when the accent is too near the sentence's ends or the head hardly moves (peak
/// under minPeakDeg).
std::optional<MotionSegment> normalizeMotion(const std::vector<glm::dvec3>& anglesDeg, double fps, int accentFrame,
                                             int maxHalfFrames, double minPeakDeg = 0.6, int extendFrames = 4);
/// The kind of a motion from its shape: sideways when turn or tilt dominate the nod axis,
/// nod + overshoot when the nod axis swings past zero the other way by a third of its peak.
ProsodicMotion classifyMotion(const std::vector<glm::dvec3>& rotationDeg);

struct VisualProsodyOptions {
  double nodProbability = 0.42;                ///< P(simple nod | accent), §3.4.2
  double overshootProbability = 0.18;          ///< P(nod + overshoot | accent)
  double sidewaysProbability = 0.2;            ///< P(sideways | accent)
  double motionScale = 1.0;                    ///< times the library's amplitudes
  glm::dvec3 baseAmplitudeDeg{1.0, 1.6, 0.7};  ///< base motion: amplitude per angle (sum of three sinusoids)
  glm::dvec3 baseShiftMm{1.2, 0.8, 1.5};       ///< base motion: shoulder shift amplitude
  double basePeriodMinSeconds = 1.5, basePeriodMaxSeconds = 8;  ///< periods of the base sinusoids
  double reactiveNodDeg = 0.8;  ///< nod after a jaw opening that follows a closure (§3.4.5); 0: none
  double reactiveNodSeconds = 0.3;
  double maxAngleDeg = 10;  ///< no angle beyond this
  bool isValid(std::string* why = nullptr) const;
};

struct HeadMotionPlan {
  struct Event {
    Seconds time{0.0};
    std::string what;  ///< "nod", "nod+overshoot", "sideways", "none", "reactive nod"
    std::string source;
  };
  std::vector<HeadMotion> frames;  ///< one per output frame
  std::vector<Event> events;
};

/// The head motion of frames output frames at fps: accents (pitch accent times), jawOpenings
/// (times where a reactive nod starts), the library, a seed (same seed, same motion).
/// Throws DataError for invalid options or an empty library with non-zero probabilities.
HeadMotionPlan planHeadMotion(int frames, double fps, const std::vector<Seconds>& accents,
                              const std::vector<Seconds>& jawOpenings, const MotionLibrary& library, uint64_t seed,
                              const VisualProsodyOptions& options = {});

/// The pitch accents of a TTS timeline (its tones tier: H*, L+H*, ... but not boundary tones).
std::vector<Seconds> pitchAccents(const LabelTimeline& timeline);
/// Where the jaw opens after a closure: the start of each vowel that follows m, b or p.
std::vector<Seconds> jawOpenings(const LabelTimeline& timeline);

}  // namespace thead::core
