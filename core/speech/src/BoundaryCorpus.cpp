#include "thead/speech/BoundaryCorpus.h"

#include <algorithm>

#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/Audio.h"

namespace thead::core {

extern const std::string_view kBoundaryTrainingSentences;  // resources/corpus/boundary-training.txt

namespace {

namespace fs = std::filesystem;

struct Recording {
  fs::path audio, transcript, labels;
  std::string group;  // folder relative to the reference folder
};

std::vector<Recording> findRecordings(const fs::path& folder) {
  if (!fs::is_directory(folder)) throw IoError("not a folder of recordings", ErrorContext::inFile(folder));
  std::vector<Recording> out;
  for (const auto& e : fs::recursive_directory_iterator(folder)) {
    if (!e.is_regular_file()) continue;
    std::string ext = toLowerAscii(e.path().extension().string());
    if (ext != ".wav" && ext != ".flac" && ext != ".mp3") continue;
    Recording r{e.path(), e.path(), e.path(), e.path().parent_path().lexically_relative(folder).generic_string()};
    if (r.group.empty()) r.group = ".";
    r.transcript.replace_extension(".txt");
    for (const char* le : {".phn", ".PHN", ".TextGrid"}) {
      fs::path l = e.path();
      l.replace_extension(le);
      if (fs::exists(l)) {
        r.labels = l;
        break;
      }
    }
    if (r.labels == r.audio) r.labels.clear();
    out.push_back(r);
  }
  std::sort(out.begin(), out.end(), [](const Recording& a, const Recording& b) { return a.audio < b.audio; });
  return out;
}

}  // namespace

bool BoundaryCorpusOptions::isValid(std::string* why) const {
  if (!(referenceWeight > 0)) {
    if (why) *why = "the reference weight must be positive";
    return false;
  }
  for (double f : referenceWarps)
    if (!(f >= 0.8 && f <= 1.25)) {
      if (why) *why = "a warp factor must lie in [0.8, 1.25], got " + formatSeconds(f);
      return false;
    }
  return align.isValid(why);
}

std::vector<std::string> builtinBoundaryTrainingSentences() { return sentenceLines(kBoundaryTrainingSentences); }

BoundaryCorpus collectBoundaryCorpus(const BoundaryCorpusOptions& options, ProgressSink& progress) {
  std::string why;
  if (!options.isValid(&why)) throw DataError("boundary corpus: " + why);
  BoundaryCorpus corpus;
  AlignOptions ao = options.align;
  ao.refineLearned = false;
  ao.classShifts.clear();
  Aligner aligner(ao);
  const std::vector<std::string> sentences =
      options.ttsSentences.empty() ? builtinBoundaryTrainingSentences() : options.ttsSentences;
  std::vector<Recording> recordings;
  for (const auto& f : options.referenceFolders) {
    auto r = findRecordings(f);
    recordings.insert(recordings.end(), r.begin(), r.end());
  }
  const size_t total = sentences.size() * options.voices.size() + recordings.size();
  size_t done = 0;
  auto tick = [&](const std::string& stage) {
    progress.report(total ? static_cast<double>(done) / total : 1.0, stage);
    ++done;
    return progress.cancelRequested();
  };
  for (TtsVoice v : options.voices)
    for (const auto& text : sentences) {
      if (tick("speaking and aligning")) {
        corpus.cancelled = true;
        return corpus;
      }
      std::string name = std::string(ttsVoiceName(v)) + ": " + text;
      try {
        TtsOptions to;
        to.voice = v;
        TtsResult tts = synthesize(text, to);
        AlignResult r = aligner.align(tts.audio, text);
        corpus.sentences.push_back(
            {resample(tts.audio, 16000, 1), r.decoderPhones, *tts.timeline.phones(), PhoneSet::Thesis, 1.0});
        corpus.names.push_back(name);
        corpus.groups.emplace_back();
        corpus.warped.push_back(0);
        ++corpus.ttsSentences;
      } catch (const Error& e) {
        corpus.problems.push_back(name + ": " + e.what());
      }
    }
  for (const auto& rec : recordings) {
    if (tick("aligning recordings")) {
      corpus.cancelled = true;
      return corpus;
    }
    try {
      if (rec.labels.empty()) throw DataError("no .phn or .TextGrid labels beside it");
      if (!fs::exists(rec.transcript)) throw DataError("no .txt transcript beside it");
      LabelTimeline ref = readLabels(rec.labels);  // the format told by the content
      const Tier* phones = ref.phones();
      if (!phones) throw DataError("the labels have no phone tier", ErrorContext::inFile(rec.labels));
      AudioBuffer audio = resample(decodeAudio(rec.audio), 16000, 1);
      const std::string words = transcriptWords(readTextFile(rec.transcript).utf8);
      AlignResult r = aligner.align(audio, words);
      const PhoneSet set = guessPhoneSet(*phones);
      for (double f : options.referenceWarps) {
        const std::string name = rec.audio.string() + " (warped " + formatSeconds(f) + ")";
        try {
          AudioBuffer warped = audio;
          warped.sampleRate = static_cast<int>(std::lround(16000 * f));  // taken as recorded faster or slower
          warped = resample(warped, 16000, 1);
          Tier scaled = *phones;
          for (auto& iv : scaled.intervals) iv.range = {iv.range.begin / f, iv.range.end / f};
          scaled.intervals.back().range.end = std::min(scaled.intervals.back().range.end, warped.duration());
          AlignResult w = aligner.align(warped, words);
          corpus.sentences.push_back(
              {std::move(warped), w.decoderPhones, std::move(scaled), set, options.referenceWeight});
          corpus.names.push_back(name);
          corpus.groups.push_back(rec.group);
          corpus.warped.push_back(1);
          ++corpus.warpedSentences;
        } catch (const Error& e) {
          corpus.problems.push_back(name + ": " + e.what());  // the recording itself stays
        }
      }
      corpus.sentences.push_back({std::move(audio), r.decoderPhones, *phones, set, options.referenceWeight});
      corpus.names.push_back(rec.audio.string());
      corpus.groups.push_back(rec.group);
      corpus.warped.push_back(0);
      ++corpus.referenceSentences;
    } catch (const Error& e) {
      corpus.problems.push_back(rec.audio.string() + ": " + e.what());
    }
  }
  progress.report(1.0, "collected");
  return corpus;
}

BoundaryCrossValidation crossValidateBoundaryModel(const BoundaryCorpus& corpus, const BoundaryTrainOptions& options,
                                                   ProgressSink& progress) {
  THEAD_ASSERT(corpus.groups.size() == corpus.sentences.size() && corpus.warped.size() == corpus.sentences.size(),
               "a corpus from collectBoundaryCorpus");
  std::vector<std::string> groups;
  for (const auto& g : corpus.groups)
    if (!g.empty() && std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
  if (groups.size() < 2)
    throw DataError("cross-validation needs recordings in at least two folders (one per speaker), found " +
                    std::to_string(groups.size()));
  BoundaryCrossValidation cv;
  for (size_t gi = 0; gi < groups.size(); ++gi) {
    if (progress.cancelRequested()) {
      cv.cancelled = true;
      return cv;
    }
    progress.report(static_cast<double>(gi) / groups.size(), "leaving out " + groups[gi]);
    std::vector<BoundaryTrainingSentence> train;
    std::vector<size_t> test;
    for (size_t i = 0; i < corpus.sentences.size(); ++i) {
      if (corpus.groups[i] != groups[gi]) {
        train.push_back(corpus.sentences[i]);
      } else if (!corpus.warped[i]) {
        test.push_back(i);
      }
    }
    NullProgress quiet;
    BoundaryTrainReport r = trainBoundaryModel(train, options, quiet);
    BoundaryCrossValidation::Fold fold;
    fold.group = groups[gi];
    fold.sentences = static_cast<int>(test.size());
    for (size_t i : test) {
      const BoundaryTrainingSentence& s = corpus.sentences[i];
      Tier refined = s.decoded;
      r.model.refine(refined, boundaryCepstra(s.audio));
      fold.decoder.add(evaluateAlignment(s.reference, s.referenceSet, s.decoded, PhoneSet::Cmu));
      fold.refined.add(evaluateAlignment(s.reference, s.referenceSet, refined, PhoneSet::Cmu));
    }
    cv.decoder.add(fold.decoder);
    cv.refined.add(fold.refined);
    cv.folds.push_back(std::move(fold));
  }
  progress.report(1.0, "cross-validated");
  return cv;
}

}  // namespace thead::core
