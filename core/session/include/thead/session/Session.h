#pragma once
// A recording session: a folder holding a talent's sentences (video, audio, transcript,
// labels, camera calibration) and a versioned JSON manifest, session.json, that lists them
// with the status of each processing step. Paths in the manifest are relative to the session
// folder and can never point outside it. Every change is saved atomically (a temporary file
// renamed over the manifest), so a crash leaves the last saved state.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "thead/base/Time.h"

namespace thead::core {

enum class StepStatus { Pending, Done, Failed };

std::string_view stepStatusName(StepStatus s);

/// Where one sentence stands in one processing step.
struct StepState {
  StepStatus status = StepStatus::Pending;
  std::string message;  ///< why it failed, or a note
  std::string time;     ///< when it last changed (UTC, ISO 8601)
};

/// One recorded sentence. Paths are relative to the session folder.
struct Sentence {
  std::string id;                          ///< unique in the session, used in file names
  std::filesystem::path video;             ///< the recording
  std::filesystem::path audio;             ///< a WAV beside the video; empty: the video's sound track
  std::string transcript;                  ///< what the talent said (UTF-8)
  std::filesystem::path labels;            ///< phoneme/word labels (any label format); empty if none yet
  std::filesystem::path calibration;       ///< camera calibration; empty: the session's
  int64_t frames = 0;                      ///< video frames
  std::string frameRate;                   ///< "25" or "30000/1001"
  double duration = 0;                     ///< seconds
  std::map<std::string, StepState> steps;  ///< by step name ("import", "label", "analyze", ...)
  /// How late the video is against the audio (thesis §2.5: the first frame of parting lips
  /// against the burst of b/p), set in the examiner; nullopt: the session's. A label at audio
  /// time t shows in the video at t + offset.
  std::optional<Seconds> avOffset;

  const StepState* step(const std::string& name) const;
  /// frameRate in frames per second; 0 if unknown or malformed.
  double fps() const;
};

/// The file layout of a session folder: every tool finds a sentence's files through this.
struct SessionLayout {
  std::filesystem::path root;  ///< the session folder

  /// analysis/: what `thead analyze` writes.
  std::filesystem::path analysisDir() const { return root / "analysis"; }
  /// analysis/ID.csv: the face track of a sentence (FaceTrack.h).
  std::filesystem::path analysisCsv(const std::string& id) const { return analysisDir() / (id + ".csv"); }
  /// truth/: the virtual talent's ground truth (truth/ID.csv, truth/ID.phn).
  std::filesystem::path truthDir() const { return root / "truth"; }
  std::filesystem::path truthCsv(const std::string& id) const { return truthDir() / (id + ".csv"); }
  /// truth/ID.phn relative to the session (what Sentence::labels holds for the virtual talent).
  static std::filesystem::path truthLabelsFile(const std::string& id) {
    return std::filesystem::path("truth") / (id + ".phn");
  }
  /// analysis-training.json: the marked frames and colour samples the analysis learns from.
  std::filesystem::path trainingFile() const { return root / "analysis-training.json"; }
  /// labels/ID.EXT relative to the session (what Sentence::labels holds): the aligner's labels.
  static std::filesystem::path labelsFile(const std::string& id, const std::string& extension) {
    return std::filesystem::path("labels") / (id + extension);
  }
};

class Session {
 public:
  static constexpr int kVersion = 1;
  static constexpr const char* kManifestName = "session.json";

  /// Creates an empty session in a folder (made if needed). Throws DataError if the folder
  /// already holds a session, IoError if it can't be written.
  static Session create(const std::filesystem::path& dir, const std::string& name);
  /// Opens a session folder. Throws IoError if there is no manifest, DataError (naming the
  /// manifest) if it is malformed, of a newer version, or has a path outside the session.
  static Session open(const std::filesystem::path& dir);
  /// Opens the session in dir, or creates it when there is none.
  static Session openOrCreate(const std::filesystem::path& dir, const std::string& name);

  const std::filesystem::path& root() const { return root_; }
  std::filesystem::path manifestPath() const { return root_ / kManifestName; }
  const std::string& name() const { return name_; }
  std::filesystem::path& calibration() { return calibration_; }
  const std::filesystem::path& calibration() const { return calibration_; }
  /// The A/V offset of sentences without their own (see Sentence::avOffset); 0 by default.
  Seconds avOffset() const { return avOffset_; }
  void setAvOffset(Seconds offset) { avOffset_ = offset; }
  /// Whether the talent's speech is synthetic (our TTS voices: the virtual talent) rather than
  /// a person's recording; the aligner picks its boundary model by it. Manifest key "speech":
  /// "synthetic" or "recorded" (the default, also where the key is missing).
  bool syntheticSpeech() const { return syntheticSpeech_; }
  void setSyntheticSpeech(bool synthetic) { syntheticSpeech_ = synthetic; }
  /// A sentence's offset: its own, else the session's.
  Seconds avOffsetOf(const Sentence& sentence) const { return sentence.avOffset.value_or(avOffset_); }

  const std::vector<Sentence>& sentences() const { return sentences_; }
  const Sentence* find(const std::string& id) const;
  Sentence* find(const std::string& id);
  /// Adds a sentence (its paths checked). Throws DataError for a duplicate id or a bad path.
  void add(Sentence sentence);
  /// Removes a sentence from the manifest (its files stay).
  bool remove(const std::string& id);
  /// Records a step's outcome for a sentence (the time is set now).
  void setStep(const std::string& id, const std::string& step, StepStatus status, std::string message = {});

  /// The absolute path of a session-relative path. Throws DataError if it is absolute, or
  /// leaves the session through "..".
  std::filesystem::path resolve(const std::filesystem::path& relative) const;
  /// Checks that a path is relative and stays inside the session.
  static bool isInside(const std::filesystem::path& relative);

  /// Writes the manifest atomically. Throws IoError.
  void save() const;

  /// Where the session's files are (a copy: batch work may use it from any thread).
  SessionLayout layout() const { return SessionLayout{root_}; }
  std::filesystem::path analysisDir() const { return layout().analysisDir(); }
  std::filesystem::path analysisCsv(const std::string& id) const { return layout().analysisCsv(id); }
  std::filesystem::path truthDir() const { return layout().truthDir(); }
  std::filesystem::path truthCsv(const std::string& id) const { return layout().truthCsv(id); }
  std::filesystem::path trainingFile() const { return layout().trainingFile(); }
  static std::filesystem::path labelsFile(const std::string& id, const std::string& extension) {
    return SessionLayout::labelsFile(id, extension);
  }

 private:
  std::filesystem::path root_;
  std::string name_;
  std::string created_;
  std::filesystem::path calibration_;
  Seconds avOffset_{0.0};
  bool syntheticSpeech_ = false;
  std::vector<Sentence> sentences_;
};

/// Current UTC time as ISO 8601 ("2026-12-14T06:00:00Z").
std::string utcNow();

}  // namespace thead::core
