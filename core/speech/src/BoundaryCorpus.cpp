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
};

std::vector<Recording> findRecordings(const fs::path& folder) {
  if (!fs::is_directory(folder)) throw IoError("not a folder of recordings", ErrorContext::inFile(folder));
  std::vector<Recording> out;
  for (const auto& e : fs::recursive_directory_iterator(folder)) {
    if (!e.is_regular_file()) continue;
    std::string ext = toLowerAscii(e.path().extension().string());
    if (ext != ".wav" && ext != ".flac" && ext != ".mp3") continue;
    Recording r{e.path(), e.path(), e.path()};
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
        corpus.sentences.push_back({resample(tts.audio, 16000, 1), r.decoderPhones, *tts.timeline.phones(), PhoneSet::Thesis, 1.0});
        corpus.names.push_back(name);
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
      AlignResult r = aligner.align(audio, transcriptWords(readTextFile(rec.transcript).utf8));
      corpus.sentences.push_back({std::move(audio), r.decoderPhones, *phones, guessPhoneSet(*phones), options.referenceWeight});
      corpus.names.push_back(rec.audio.string());
      ++corpus.referenceSentences;
    } catch (const Error& e) {
      corpus.problems.push_back(rec.audio.string() + ": " + e.what());
    }
  }
  progress.report(1.0, "collected");
  return corpus;
}

}  // namespace thead::core
