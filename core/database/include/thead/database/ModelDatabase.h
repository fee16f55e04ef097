#pragma once
// A talent model folder (thesis §2.6.4-2.6.5, §3.3.4-3.3.6, §3.5.2): the sample database that
// synthesis draws from, and the scrubbing a technician does on it (§4.1.1).
//
//   MODEL/model.json        self-describing manifest (format thead-model, version, parts, counts)
//   MODEL/catalog.sqlite    sentences, frames (pose, features, labels, discards), each sentence's
//                           samples of a part as one block (archive index, PCA features, PSNR)
//                           and its frames' cepstra as another, phoneme labels, PCA bases, feature
//                           weights, the viseme distance matrix, and the history of edits with
//                           undo/redo (the viseme lookup of §3.3.5 is computed from the frames)
//   MODEL/parts/P.samples   the compressed samples of part P, one file the player memory-maps
//   MODEL/masks/P.png       alpha mask of P (Eq. 2-2) and masks.json, its contours
//   MODEL/eigen-P.png       the first eigen-images of P (Fig. 2.28)
//   MODEL/backdrop.png      a whole recorded frame (median of a few), the 2.5D renderer's
//                           backdrop around the base-face crops
//
// Every edit is one SQLite transaction (WAL, full sync) that also writes its history entry and
// recomputes what depends on it, so a crash at any point leaves the last committed edit.

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "thead/base/Time.h"
#include "thead/database/VisualStats.h"
#include "thead/geometry/Camera.h"
#include "thead/geometry/Pose.h"
#include "thead/media/SampleCodec.h"
#include "thead/model/MaskContours.h"
#include "thead/phonetics/Phoneme.h"
#include "thead/samples/PartNormalizer.h"

namespace thead::core {

/// An inclusive range of frame numbers of one sentence.
struct FrameRange {
  int64_t first = 0, last = 0;
  bool contains(int64_t f) const { return f >= first && f <= last; }
  /// Parses "A-B" or "A". Throws DataError.
  static FrameRange parse(const std::string& text);
};

/// One part's samples in the model.
struct ModelPart {
  std::string name;
  bool normalized = true;  ///< false for the base face (recorded crops for the 2.5D renderer)
  PartView view;           ///< for normalized parts; width/height also for the base crops
  int64_t samples = 0;
  int64_t archiveBytes = 0;
  int pcaComponents = 0;
  double pcaVariance = 0;  ///< share of the variance the components keep
  double meanPsnr = 0, minPsnr = 0;
  bool chroma444 = false;
  SampleCodecKind codec = SampleCodecKind::Hevc;
};

/// One frame of the model: where it came from and what synthesis knows of it.
struct ModelFrame {
  int64_t id = 0;
  std::string sentence;
  int64_t frame = 0;
  double time = 0;  ///< seconds
  Pose pose;
  /// Geometric features in the normalized frame (§2.6.5), head-frame mm; NaN if not measured:
  /// the corner distance, the y of the outer upper and lower lip midpoints, the inner opening,
  /// the lid gap.
  double mouthWidthMm = 0, upperLipMm = 0, lowerLipMm = 0, openingMm = 0, eyeHeightMm = 0;
  Phoneme phoneme = Phoneme::Sil;
  Phoneme previous = Phoneme::Sil, next = Phoneme::Sil;  ///< neighbouring segments
  double segmentPosition = 0;                            ///< 0 at the segment's start, 1 at its end
  bool atCentre = false;                                 ///< the frame nearest its segment's centre
  bool discarded = false;
  std::string reason;
};

/// One recorded sentence of the model.
struct ModelSentence {
  std::string id;
  std::string transcript;
  int64_t frames = 0;
  double fps = 0;
};

/// A sentence recorded as an expression (§3.4.6): the talent starting neutral, the expression,
/// back to neutral. Its frames are kept out of the speech tables (discarded, with the reason).
struct ExpressionSegment {
  std::string part;  ///< "mouth", "eyes", "eyebrows", ...
  std::string name;  ///< "smile_1"
  std::string sentence;
  double durationSeconds = 0;  ///< as marked in its transcript
};

struct HistoryEntry {
  int64_t id = 0;
  std::string time;  ///< UTC ISO 8601
  std::string operation;
  std::string description;
  bool undone = false;
};

struct ModelStatistics {
  int sentences = 0;
  int64_t frames = 0, discarded = 0;
  std::vector<ModelPart> parts;
  int64_t totalBytes = 0;  ///< archives + catalog
  int visemeLevel = 0;
  std::map<std::string, int64_t> lookupSizes;  ///< candidates per viseme class
  std::string text() const;
};

/// A part's alpha mask as the model holds it (the catalog's masks table, images under MODEL/masks).
struct ModelMask {
  std::string part;
  /// Generic head frame, mm (the part view's offsetMm is added when drawn, as the build did);
  /// empty when the mask was painted in another tool.
  PartContours contours;
  bool painted = false;       ///< imported from an image: no contours
  std::filesystem::path png;  ///< its 8-bit alpha image (absolute)
};

/// One boundary to move: between segments index and index + 1 of a sentence, to a time.
struct BoundaryMove {
  std::string sentence;
  int index = 0;
  Seconds time{0.0};
};

/// What an edit did.
struct EditResult {
  int64_t historyId = 0;
  int64_t framesChanged = 0;
  std::string description;
};

class ModelDatabase {
 public:
  /// 3: frames, samples and cepstra as compact blocks per sentence (2: a row per frame; 1: a row
  /// per sample and per frame's cepstra too; `thead db upgrade`).
  static constexpr int kVersion = 3;
  static constexpr const char* kManifestName = "model.json";
  static constexpr const char* kCatalogName = "catalog.sqlite";

  /// Opens a model folder. Throws IoError if it is missing, DataError naming the file if it is
  /// not a model or of another version ("model of version 2; this program reads version 1").
  static ModelDatabase open(const std::filesystem::path& dir);
  ModelDatabase(ModelDatabase&&) noexcept;
  ~ModelDatabase();

  const std::filesystem::path& dir() const;

  /// One read transaction held while it lives: every read through this database meanwhile sees
  /// the same committed state, whatever another program (the closure corrector) commits in the
  /// meantime (SQLite's WAL snapshot); edits through this database are not allowed while one is
  /// held. Readers are never blocked by a writer, nor writers by it.
  class ReadSnapshot {
   public:
    ReadSnapshot(ReadSnapshot&& other) noexcept : db_(other.db_) { other.db_ = nullptr; }
    ReadSnapshot& operator=(ReadSnapshot&&) = delete;
    ~ReadSnapshot();

   private:
    friend class ModelDatabase;
    explicit ReadSnapshot(const ModelDatabase* db) : db_(db) {}
    const ModelDatabase* db_;
  };
  /// Starts a snapshot (see ReadSnapshot). Throws IoError.
  ReadSnapshot readSnapshot() const;

  /// True when another program (another connection to the catalog) has committed an edit since
  /// this was last asked, or since the model was opened: the apps poll it and reload what they
  /// show. Its own edits do not count. Cheap (a pragma, no table read). Throws IoError.
  bool changedElsewhere() const;

  /// A random number the catalog draws anew at every row any program writes to it (triggers on
  /// every table, set up at the build and at the first edit): equal tokens mean equal contents,
  /// so a cache of what is read from the catalog is keyed by it. Empty for a catalog without
  /// them (a model built before them and not edited since). Throws IoError.
  std::optional<int64_t> changeToken() const;

  /// SQLite's integrity and foreign-key checks of the catalog: empty when sound, else one line
  /// per problem. Throws IoError if the catalog cannot be read at all.
  std::vector<std::string> checkIntegrity() const;
  /// The same checks of a model folder's catalog opened on its own (a catalog too damaged for
  /// open() is described, not refused): empty when sound. Throws IoError if there is no catalog.
  static std::vector<std::string> checkCatalog(const std::filesystem::path& dir);

  ModelStatistics statistics() const;
  const std::vector<ModelPart>& parts() const;
  const ModelPart& part(const std::string& name) const;

  /// The expression segments (none in models built before they were kept).
  std::vector<ExpressionSegment> expressions() const;
  /// The sentences in recording order.
  std::vector<ModelSentence> sentences() const;
  /// Frames in sentence order (optionally one sentence's).
  std::vector<ModelFrame> frames(const std::string& sentence = {}) const;
  /// The visual features of every kept frame with its labels (for the statistics).
  LabelledFeatures labelledFeatures(const std::string& part = "mouth") const;
  std::vector<FeatureDiscrimination> featureWeights() const;
  VisemeDistanceMatrix visemeDistanceMatrix() const;
  /// The frame ids of the kept frames of a viseme class at the model's lookup level.
  std::vector<int64_t> candidates(Phoneme viseme) const;
  /// Phoneme segments of a sentence (as labelled, after any boundary moves).
  std::vector<std::pair<std::string, TimeRange>> segments(const std::string& sentence) const;

  /// The sound of each frame (frame id -> FrameAcoustics of speech/FrameAcoustics.h: 13 mel
  /// cepstra), for the acoustic target of unit selection; empty for models built before it was
  /// stored (BuildModel.h's addModelAcoustics adds it).
  std::map<int64_t, std::vector<float>> acoustics() const;
  /// Replaces the sound of the frames (one transaction; frame ids not in the model are an error:
  /// DataError, nothing changed).
  void setAcoustics(const std::map<int64_t, std::vector<float>>& acoustics);

  /// A part's sample of a frame, decoded (8-bit BGR); nullopt if the frame has none. Decoding
  /// starts at the key sample before it (reused when the last call left off just before).
  std::optional<cv::Mat> sample(const std::string& part, int64_t frameId) const;
  /// Where a recorded (not normalized) part's crop lies in its frame: the top-left pixel;
  /// nullopt for normalized parts or a frame without the sample.
  std::optional<cv::Point> sampleOrigin(const std::string& part, int64_t frameId) const;
  /// The camera the model's session was recorded (and analysed) with. Throws DataError when the
  /// catalog has none.
  CameraIntrinsics camera() const;
  /// How the normalized samples were resampled from the frames (BuildModelOptions::resampling);
  /// Linear for models built before it was recorded.
  Resampling sampleResampling() const;
  /// The light of each sentence's recording as its base face shows it: the mean colour (B, G, R,
  /// 0..255) of the inner half of the sentence's first base-face crop, measured by the build
  /// (writeBaseLight). Empty for a model without base-face crops or built before it was measured.
  std::map<std::string, cv::Vec3f> baseLight() const;
  /// The sentences that have samples of a part (for the base face: the sentences within the
  /// build's base-face minutes, BuildModelOptions::baseMinutes).
  std::set<std::string> sentencesWithSamples(const std::string& part) const;
  /// The session folder the model was built from, as the build recorded it (absolute); empty
  /// when the catalog names none. It may since have moved: check before reading it.
  std::filesystem::path sessionDir() const;
  /// The uncompressed sample's PSNR against the stored one (dB), measured at build time.
  double samplePsnr(const std::string& part, int64_t frameId) const;

  /// The masks of the normalized parts, in the catalog's order.
  std::vector<ModelMask> masks() const;
  std::optional<ModelMask> mask(const std::string& part) const;
  /// A part's alpha (CV_32F, 0..1, its view's size) from its mask image (the catalog's, else the
  /// build's MODEL/masks/PART.png); all 1 for a part without one. Throws DataError (naming the file) for an image that
  /// is missing or of another size.
  cv::Mat maskAlpha(const std::string& part) const;
  /// Saves contours as a part's mask: its alpha (Eq. 2-2) written as a new image under
  /// MODEL/masks and the catalog's row replaced in one transaction with a history entry; undo
  /// brings the old mask back (its image stays). Synthesis uses it from the next TalkingHead::open.
  /// Throws DataError (nothing changed) for a part without a normalized view or bad contours.
  EditResult setMask(const std::string& part, const PartContours& contours, const std::string& description = {});
  /// A mask painted in another tool as the part's alpha: 8- or 16-bit grey (or the first channel)
  /// of exactly the part's view size, else DataError naming both sizes (nothing changed).
  EditResult importMask(const std::string& part, const cv::Mat& alpha, const std::string& source);

  // Scrubbing: each a transaction with a history entry; derived data recomputed.
  EditResult discard(const std::string& sentence, FrameRange frames, const std::string& reason);
  EditResult restore(const std::string& sentence, FrameRange frames);
  /// Moves the boundary between phoneme segments index and index + 1 of a sentence (closure
  /// correction) to a new time, which must stay inside the two segments.
  EditResult moveBoundary(const std::string& sentence, int index, Seconds time);
  /// Moves many boundaries in one transaction with one history entry (undone as one): a batch
  /// of closure corrections. Throws DataError (nothing changed) if any move is out of range.
  EditResult moveBoundaries(const std::vector<BoundaryMove>& moves, const std::string& description);
  /// Undoes the last edit not undone; nullopt when there is none. With two programs on one model,
  /// a database that made edits undoes its own last one (the closure corrector's Ctrl+Z does not
  /// take back a mask the mask editor saved meanwhile); one that made none (`thead db undo`) the
  /// model's last. Edits of the same frames: the later state wins. Throws DataError (nothing
  /// changed) when that entry is of an edit this version does not know.
  std::optional<EditResult> undo();
  /// Redoes the last undone edit (if no edit came after it); its own first, as undo().
  std::optional<EditResult> redo();
  std::vector<HistoryEntry> history() const;

 private:
  struct Impl;
  explicit ModelDatabase(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  friend class ModelWriter;
};

}  // namespace thead::core
