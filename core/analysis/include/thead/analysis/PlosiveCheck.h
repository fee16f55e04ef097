#pragma once
// The audio/video alignment check of thesis §2.5: at each plosive b and p the lips part and
// the pent-up air bursts out, so the first video frame of parting lips and the start of the
// burst in the audio mark the same instant. Their difference is how late the video is
// against the audio; the examiner shows it per plosive and the technician sets the sentence's
// or session's offset from it (Session::avOffset).

#include <optional>
#include <string>
#include <vector>

#include "thead/analysis/FaceTrack.h"
#include "thead/base/Progress.h"
#include "thead/base/Time.h"
#include "thead/labels/LabelTimeline.h"
#include "thead/media/Audio.h"
#include "thead/session/BatchRunner.h"
#include "thead/session/Session.h"

namespace thead::core {

struct PlosiveCheckOptions {
  Seconds burstSearch{0.06};  ///< the burst is looked for this far either side of the labelled end of b/p
  double minBurstDb = 9;      ///< a burst raises the high-band energy by at least this within 5 ms
  Seconds lipSearch{0.12};    ///< the parting lips are looked for this far either side of the burst
  double partingMm = 1.0;     ///< lips part when the inner opening rises this far above its closed minimum
  double closedMm = 2.5;      ///< ... which must be at most this (else the lips never closed)
  bool isValid(std::string* why = nullptr) const;
};

/// One plosive of the phone tier and what the check measured at it.
struct PlosiveMeasure {
  size_t index = 0;                 ///< in the phone tier
  std::string phone;                ///< "b" or "p"
  TimeRange labelled;               ///< audio time
  std::optional<Seconds> burst;     ///< start of the release burst (audio time)
  std::optional<Seconds> lipsPart;  ///< first parting of the lips (video time, between frames)
  /// lipsPart - burst: positive when the video is late.
  std::optional<Seconds> offset() const {
    if (!burst || !lipsPart) return std::nullopt;
    return *lipsPart - *burst;
  }
  std::string problem;  ///< why a measure is missing
};

struct PlosiveCheck {
  std::vector<PlosiveMeasure> plosives;
  std::optional<Seconds> medianOffset;  ///< over the plosives measured
  int measured = 0;
};

/// Measures every b and p of the labels' phone tier: the burst in the audio (mono; any rate),
/// the lips parting in the analysis track (frame times in video time, inner lip opening in mm).
/// Throws DataError for invalid options.
PlosiveCheck checkPlosives(const AudioBuffer& audio, const LabelTimeline& labels, const FaceTrack& track,
                           const PlosiveCheckOptions& options = {});

/// The check on a sentence of a session: its audio (16 kHz mono), labels and analysis CSV
/// (analysis/ID.csv). Throws DataError naming what to do first when the sentence has no labels
/// or no analysis, IoError when a file cannot be read.
PlosiveCheck checkSentencePlosives(const Session& session, const Sentence& sentence,
                                   const PlosiveCheckOptions& options = {});

/// One sentence's plosives in a session-wide check.
struct SentencePlosives {
  std::string id;
  size_t plosives = 0;                  ///< b and p in its labels
  int measured = 0;                     ///< of those, measured (burst and parting lips found)
  std::optional<Seconds> medianOffset;  ///< its own median offset
};

/// The A/V offset over a whole session (what `thead session plosives` prints and the
/// examiner's "session offset" sets).
struct SessionPlosiveReport {
  std::vector<SentencePlosives> sentences;  ///< those checked, in session order
  std::vector<BatchFailure> failures;       ///< sentences that could not be checked (no labels, no analysis, ...)
  size_t plosives = 0;                      ///< b and p over the sentences checked
  std::vector<double> offsets;              ///< every measured offset (seconds), ascending
  bool cancelled = false;

  /// The offset at quantile q in [0, 1] of the measured ones (the element at floor(q n),
  /// the last for q = 1); nullopt when none was measured.
  std::optional<Seconds> quantile(double q) const;
  std::optional<Seconds> median() const { return quantile(0.5); }
};

/// Checks every sentence of the session (only: these ids; empty: all). A sentence that can't
/// be checked is reported in failures and the rest go on. Cancellable between sentences.
SessionPlosiveReport checkSessionPlosives(const Session& session, const std::vector<std::string>& only,
                                          ProgressSink& progress, const PlosiveCheckOptions& options = {});

}  // namespace thead::core
