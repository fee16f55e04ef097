#pragma once
// A learned refiner of phone boundaries: moves each boundary the decoder found to the most
// likely position within a few tens of milliseconds, judged from the spectrum around it.
//
// Beyond the thesis (which took its labels from an HMM aligner as they came). Every candidate
// position t (a 2.5 ms grid within 50 ms of the decoder's boundary t0) is described by the
// signed change of the cepstrum across t at three scales (5, 10, 20 ms either side), the size
// of each change, the spectrum on either side, and the distance from t0; with the classes of
// the phones before and after (vowel, stop, nasal, fricative, affricate, liquid-glide,
// silence) a small neural network scores it. A softmax over the candidates gives each a
// probability; the refined boundary is the posterior mean. The network is learned by
// maximizing the likelihood of reference boundaries (TTS audio whose timeline is known,
// hand-labelled speech) around the decoder's boundaries on the same audio.

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/labels/LabelTimeline.h"
#include "thead/media/Audio.h"
#include "thead/phonetics/PhoneSet.h"

namespace thead::core {

/// Whose speech is aligned. People's recordings and our TTS voices need boundary models of
/// their own: hand labellers put a boundary where the sound changes to the ear, a voice's
/// timeline where its units were joined, and the two disagree by 10-30 ms at many vowel,
/// liquid and silence boundaries, so one model learned from both serves neither (docs/speech.md).
enum class SpeechKind {
  Recorded,   ///< a person's recording (the talent, GRID, TIMIT)
  Synthetic,  ///< our TTS voices (the virtual talent)
};

std::string_view speechKindName(SpeechKind kind);  ///< "recorded", "synthetic"
/// The kind of a name given by speechKindName; nullopt for another.
std::optional<SpeechKind> speechKindFromName(std::string_view name);

/// Short-time cepstra of 16 kHz mono audio for boundary scoring: 13 mel cepstra (c0..c12) of
/// 20 ms Hamming windows every 2.5 ms, the utterance mean removed.
struct BoundaryCepstra {
  static constexpr int kCoefficients = 13;
  static constexpr double kStepSeconds = 0.0025;
  static constexpr double kWindowSeconds = 0.020;
  std::vector<std::array<float, kCoefficients>> frames;
  /// The frame edge (index of the first frame whose centre lies at or after t).
  int edgeAt(double seconds) const;
  /// The time of frame edge e: halfway between the centres of frames e-1 and e.
  double timeOfEdge(int edge) const;
};

/// Computes the cepstra. `audio` must be 16 kHz mono (assertion).
BoundaryCepstra boundaryCepstra(const AudioBuffer& audio);

/// The learned scorer and the normalization of its features.
class BoundaryModel {
 public:
  static constexpr int kScales = 3;  ///< changes over 2, 4, 8 frames a side
  /// Per candidate: the signed cepstral change at each scale, its size at each scale, the mean
  /// cepstrum 0-10 ms and 10-20 ms before and after, and the distance from the decoder's boundary
  /// (scaled, and its square).
  static constexpr int kFeatures = BoundaryCepstra::kCoefficients * (kScales + 4) + kScales + 2;
  static constexpr int kClasses = 7;  ///< silence vowel stop nasal fricative affricate liquid-glide
  /// The scorer's inputs: the normalized features, then the class of the phone before and of
  /// the phone after, one-hot.
  static constexpr int kInputs = kFeatures + 2 * kClasses;

  double searchSeconds = 0.050;    ///< candidates within this of the decoder's boundary
  double priorSeconds = 0.025;     ///< scale of the distance feature
  double minPhoneSeconds = 0.010;  ///< no phone shorter than this after refinement
  /// Leave a boundary from silence into a stop where the decoder put it. The closure after a
  /// silence makes no sound: hand labellers place its start by convention (TIMIT shortly
  /// before the burst), and a model learned from them moves it later than the lips close
  /// (docs/speech.md). The recorded-speech model sets it; TTS timelines place those closures
  /// consistently.
  bool keepSilenceStop = false;
  std::array<float, kFeatures> mean{}, scale{};  ///< feature normalization: (x - mean) / scale
  /// The scorer: one hidden layer of tanh units, score = output . tanh(layer1 x + bias1).
  /// layer1 is hidden x kInputs, row by row. A model with no hidden units scores every
  /// candidate alike, and refine() then leaves the boundaries where the decoder put them.
  int hidden = 0;
  std::vector<float> layer1, bias1, output;

  /// The models shipped with the project, built in: for recorded speech
  /// resources/speech/boundary-model.txt (learned from the hand-labelled TIMIT sample),
  /// for synthetic speech resources/speech/boundary-model-synthetic.txt (learned from the
  /// four TTS voices' own timelines).
  static const BoundaryModel& builtin(SpeechKind kind = SpeechKind::Recorded);
  /// Reads the text form written by serialize(). Throws DataError naming `source` and the line.
  static BoundaryModel parse(std::string_view text, std::string_view source);
  std::string serialize() const;
  bool isValid(std::string* why = nullptr) const;

  /// Moves the boundaries of a phone tier (labels CMU/DARPAbet or thesis, "sil" for silence)
  /// in place, each to the posterior mean of its candidates within searchSeconds, never
  /// closer than minPhoneSeconds to its neighbours' other ends.
  void refine(Tier& phones, const BoundaryCepstra& cepstra) const;

  /// The class index (0..kClasses-1) of a phone label.
  static int classOf(std::string_view label);
};

/// One sentence for training: the audio (16 kHz mono), the aligner's phones before learned
/// refinement (PhoneSet::Cmu, as AlignResult::decoderPhones), and the reference phones.
struct BoundaryTrainingSentence {
  AudioBuffer audio;
  Tier decoded;
  Tier reference;
  PhoneSet referenceSet = PhoneSet::Thesis;
  double weight = 1.0;  ///< of each of its boundaries in the likelihood
};

struct BoundaryTrainOptions {
  double searchSeconds = 0.050;  ///< candidate window (boundaries whose reference lies outside are left out)
  double priorSeconds = 0.025;   ///< scale of the distance feature
  int hidden = 48;               ///< hidden units
  double l2 = 1e-4;              ///< weight decay
  int epochs = 40;               ///< passes of minibatch Adam over the boundaries
  int batch = 256;               ///< boundaries per step
  double learningRate = 0.003;
  unsigned seed = 1;             ///< initial weights and the order of the boundaries
  bool keepSilenceStop = false;  ///< the model's keepSilenceStop
  bool isValid(std::string* why = nullptr) const;
};

struct BoundaryTrainReport {
  BoundaryModel model;
  int examples = 0;       ///< boundaries used
  int outsideWindow = 0;  ///< boundaries whose reference lay beyond the window
  double finalLoss = 0;   ///< mean negative log-likelihood per example
  bool cancelled = false;
};

/// Learns a model. Throws DataError when no sentence gives a usable boundary.
BoundaryTrainReport trainBoundaryModel(const std::vector<BoundaryTrainingSentence>& sentences,
                                       const BoundaryTrainOptions& options, ProgressSink& progress);

}  // namespace thead::core
