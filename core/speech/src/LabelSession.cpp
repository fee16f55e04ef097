#include "thead/speech/LabelSession.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/Audio.h"
#include "thead/speech/Markup.h"

namespace thead::core {

namespace fs = std::filesystem;

bool LabelSessionOptions::isValid(std::string* why) const {
  if (jobs < 0 || jobs > 256) {
    if (why) *why = "jobs must be within 0..256";
    return false;
  }
  return align.isValid(why);
}

SpeechKind labelledSpeech(const Session& session, const LabelSessionOptions& options) {
  return options.speech.value_or(session.syntheticSpeech() ? SpeechKind::Synthetic : SpeechKind::Recorded);
}

LabelSessionReport labelSession(Session& session, const LabelSessionOptions& o, ProgressSink& progress,
                                const std::function<void(const BatchFailure&)>& onFailure) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("label: " + why);
  const fs::path root = session.root();
  LabelSessionReport rep;
  std::mutex statsMutex;
  AlignOptions alignOptions = o.align;
  alignOptions.speech = labelledSpeech(session, o);
  std::mutex alignersMutex;
  std::map<std::thread::id, std::unique_ptr<Aligner>> aligners;  // one per job's thread, for this call
  SentenceWork work = [&](Sentence& s) -> StepOutcome {
    Aligner* aligner = nullptr;
    {
      std::lock_guard<std::mutex> lock(alignersMutex);
      auto& a = aligners[std::this_thread::get_id()];
      if (!a) a = std::make_unique<Aligner>(alignOptions);
      aligner = a.get();
    }
    const AudioBuffer audio = decodeAudio(root / (s.audio.empty() ? s.video : s.audio));
    AlignResult r;
    if (expressionSentence(s.transcript)) {
      // A sentence recorded as an expression (§3.4.6) has no words: silence throughout, the
      // expression named in the events tier; build-db keeps it as an expression segment.
      r.timeline.extent = {Seconds(0.0), audio.duration()};
      Tier phones = Tier::intervalTier(std::string(tier_names::kPhones));
      phones.intervals.push_back({r.timeline.extent, "sil"});
      Tier events = Tier::pointTier("events");
      events.points.push_back({Seconds(0.0), std::string(trim(s.transcript))});
      r.timeline.tiers = {phones, Tier::intervalTier(std::string(tier_names::kWords)), events};
    } else {
      r = aligner->align(audio, s.transcript);
    }
    const fs::path phn = Session::labelsFile(s.id, ".phn"), tg = Session::labelsFile(s.id, ".TextGrid");
    fs::create_directories((root / phn).parent_path());
    LabelWriteOptions w;
    w.format = LabelFormat::Thesis;
    writeLabels(r.timeline, root / phn, w);
    w.format = LabelFormat::TextGridLong;
    writeLabels(r.timeline, root / tg, w);
    fs::path given = s.labels;
    if (given.empty() || given.extension() != ".align") given = Session::labelsFile(s.id, ".align");
    if (fs::exists(root / given)) {
      const LabelTimeline ref = readLabels(root / given);
      std::vector<LabelInterval> refWords;
      if (ref.words())
        for (const auto& iv : ref.words()->intervals)
          if (!isSilenceLabel(iv.text)) refWords.push_back(iv);
      static const std::vector<LabelInterval> none;
      const auto& hyp = r.timeline.words() ? r.timeline.words()->intervals : none;
      if (refWords.size() == hyp.size()) {
        std::lock_guard<std::mutex> lock(statsMutex);
        for (size_t i = 0; i < hyp.size(); ++i) {
          rep.wordBoundaryErrors.push_back(std::abs((hyp[i].range.begin - refWords[i].range.begin).count()));
          rep.wordBoundaryErrors.push_back(std::abs((hyp[i].range.end - refWords[i].range.end).count()));
        }
      }
    }
    s.labels = phn;
    return StepOutcome::success(std::to_string(r.timeline.phones()->intervals.size()) + " phones");
  };
  BatchOptions bo;
  bo.jobs = o.jobs;
  bo.redoDone = o.redo;
  rep.batch = runBatch(session, "label", work, bo, progress, onFailure);
  return rep;
}

}  // namespace thead::core
