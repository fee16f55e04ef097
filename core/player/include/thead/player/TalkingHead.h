#pragma once
// The talking head as the player sees it (thesis §2.3, §3.4.4, §3.5.2, §4.1.2): a model folder
// opened once -- sample archives memory-mapped, the unit-selection tables built, the parts'
// overlays, masks, backdrop and base-face texture ready -- and the two renderers that turn a
// frame of the animation (which mouth and eye samples, which base frame or head motion) into
// a picture:
//
//   3D    the head model (its base part textured with a recorded frontal frame) under the
//         frame's articulated pose (Fig. 3.19), the eye globes (textured from the same frame)
//         turned towards the gaze point, the mouth and eye samples texture-mapped on their
//         parts and alpha-blended through the masks (Eq. 2-1) -- the eye samples transparent
//         over their lid opening where they show no lid, so the globes show through and a
//         blink's lids cover them; offscreen OpenGL where a context can be had, the CPU
//         rasterizer otherwise; laid with a feathered outline on a recorded frame (the
//         backdrop, hair, ears, neck and shoulders: RecordedScene) moved with the head, where
//         the model has base-face crops, else on a plain backdrop.
//   2.5D  recorded base-face frames (the model's crops pasted on its backdrop), the mouth and
//         eyes overlaid at each base frame's recorded pose (§3.4.4): the head moves as it
//         was recorded.

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec2.hpp>
#include <opencv2/core.hpp>

#include "thead/base/Progress.h"
#include "thead/database/ModelDatabase.h"
#include "thead/geometry/Camera.h"
#include "thead/geometry/Pose.h"
#include "thead/model/HeadModel.h"
#include "thead/player/EyeMotion.h"
#include "thead/player/PartOverlay.h"
#include "thead/render/Renderer.h"
#include "thead/synthesis/UnitSelection.h"

namespace thead::core {

enum class HeadRendererKind { ThreeD, TwoAndHalfD };
std::optional<HeadRendererKind> headRendererFromName(std::string_view name);

/// What one output frame shows: model frame ids of the samples, and the head.
struct PlayerFrame {
  int64_t mouth = -1;       ///< mouth sample (model frame id)
  int64_t mouthBlend = -1;  ///< sample blended in at a junction, or -1
  float blend = 0;          ///< its weight (0..1)
  int64_t eyes = -1;        ///< eye samples of both eyes (model frame id), -1: the base frame's own (2.5D) / none
  int64_t base = -1;        ///< 2.5D: the recorded base frame (model frame id)
  HeadMotion head;          ///< 3D: motion from the rest pose
  glm::dvec2 gazeDeg{0.0};  ///< 3D: eye-globe turn (yaw, pitch), Fig. 3.21
};

class TalkingHead {
 public:
  /// Opens a model folder; head: the head model it was built with (MODEL/head, read by the
  /// caller through the mesh layer). Throws IoError / DataError naming what is missing.
  static TalkingHead open(const std::filesystem::path& modelDir, HeadModel head);
  /// The same, reporting its stages to progress; nullopt when progress asked to cancel (checked
  /// between stages). What it reads of the catalog is one consistent state (ReadSnapshot), even
  /// while the closure corrector commits edits to the same model.
  static std::optional<TalkingHead> open(const std::filesystem::path& modelDir, HeadModel head, ProgressSink& progress);
  TalkingHead(TalkingHead&&) noexcept;
  ~TalkingHead();

  const ModelDatabase& database() const;
  const SelectionDatabase& selection() const;
  const HeadModel& head() const;
  const CameraIntrinsics& camera() const;
  /// Kept frames in sentence order, and one by id (kept or of an expression segment).
  const std::vector<ModelFrame>& frames() const;
  const ModelFrame& frame(int64_t id) const;
  /// The recorded expression segments (§3.4.6) with their frames in order.
  struct Expression {
    ExpressionSegment segment;
    std::vector<ModelFrame> frames;
  };
  const std::vector<Expression>& expressions() const;
  /// The segment of a part's expression, nullptr if the model has none of that name.
  const Expression* expression(const std::string& part, const std::string& name) const;
  /// The overlay of a normalized part, nullptr if the model has no such part.
  const PartOverlay* overlay(const std::string& part) const;
  /// Draws a part through another mask from now on (8-bit, the part's view size), for a preview
  /// of an edited mask; the model on disk is unchanged. Throws DataError for a part without an
  /// overlay or a mask of another size. Renderers made before keep drawing through the overlay
  /// they hold a reference to: the same object, now with the new mask.
  void setMaskAlpha(const std::string& part, const cv::Mat& alpha8);
  /// The luminance noise (sd, grey levels) the 2.5D renderer adds to a part's samples: the
  /// model's grain file (calibrateGrain, Grain.h); 0 for a part it does not name or a model
  /// without one.
  double grainSd(const std::string& part) const;
  /// The unsharp amount the 2.5D renderer draws a part's samples with (partSharpen for the
  /// model's resampling).
  double sharpen(const std::string& part) const;
  /// Each recording's light as its base face shows it (ModelDatabase::baseLight; empty for a
  /// model built before it was measured).
  const std::map<std::string, cv::Vec3f>& baseLight() const;
  bool hasBaseFace() const;
  /// Whether a frame has a base-face crop (its sentence is within the build's base-face
  /// minutes); false without base-face crops.
  bool hasBaseCrop(const ModelFrame& frame) const;
  /// The first kept frame with a base-face crop; -1 without base-face crops.
  int64_t firstBaseFrame() const;
  /// The talent's rest pose: the median recorded angles and position.
  const Pose& restPose() const;
  /// The whole-frame backdrop (the model's backdrop.png, or the crops' border colour).
  const cv::Mat& backdrop() const;
  /// The model's eye samples by lid opening, sorted once at open. Throws the DataError that
  /// made them unusable (too few measured lid gaps).
  const EyeSamples& eyeSamples() const;
  /// The frame whose base crop textures the 3D head: near the rest pose, lids open, lips closed.
  int64_t textureFrame() const;
  /// The median lid opening of the model's frames, mm (what "lids open" means for it).
  double usualEyeOpeningMm() const;

 private:
  struct Impl;
  explicit TalkingHead(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

class HeadRenderer {
 public:
  virtual ~HeadRenderer() = default;
  virtual HeadRendererKind kind() const = 0;
  virtual std::string description() const = 0;
  /// The picture of a frame: 8-bit BGR of the model camera's size. Samples are decoded from
  /// the model (frames that follow each other in a recording decode fastest).
  virtual cv::Mat render(const PlayerFrame& frame) = 0;
  /// The pose the parts were drawn at in the last render.
  const Pose& lastPose() const { return lastPose_; }
  /// The 3D renderer in the recorded scene: how much of each pixel of the last render is the
  /// rendered head (float 0..1; the rest is the moved scene, RecordedScene). Empty otherwise.
  const cv::Mat& lastHeadWeight() const { return lastHeadWeight_; }

 protected:
  Pose lastPose_;
  cv::Mat lastHeadWeight_;
};

/// Makes a renderer over an open talking head (which must outlive it). backend: for the 3D
/// renderer (Auto: OpenGL if a context can be had). Throws DataError when the 2.5D renderer is
/// asked of a model without base-face crops.
/// A recorded base frame alone, as the 2.5D renderer starts each frame: the backdrop with the
/// frame's base-face crop pasted at its place (no part drawn over it). Throws DataError for a
/// model without base-face crops or a frame without one.
cv::Mat renderBaseFrame(const TalkingHead& head, int64_t frameId);

/// textureFrame: the model frame whose crop textures the 3D head and whose recorded scene it is
/// laid on (-1: head.textureFrame()).
std::unique_ptr<HeadRenderer> makeHeadRenderer(const TalkingHead& head, HeadRendererKind kind,
                                               RendererKind backend = RendererKind::Auto, int64_t textureFrame = -1);

/// Recorded base frames covering n output frames at fps (§3.4.4, §4.1.2): a stretch of one
/// recorded sentence that covers them (to within half an output frame), chosen at random (seed)
/// among those that do -- of a model that knows its recordings' light, among the half whose light
/// is nearest the session's median (kUsualLightShare), so that the face is under the talent's
/// usual light -- so that each seed brings another recording's head motion;
/// when none is long enough, the longest, joined to the frame of another stretch whose head pose
/// is nearest. excludeSentence: a sentence whose frames are not used (a leave-one-out, whose
/// recording the synthesis is compared with). Returns a model frame id per output frame.
/// Throws DataError when no frame is left.
/// The share of the long-enough recordings, nearest the session's median light, that base frames
/// are drawn from (chooseBaseFrames).
inline constexpr double kUsualLightShare = 0.5;
std::vector<int64_t> chooseBaseFrames(const TalkingHead& head, int n, double fps, uint64_t seed,
                                      const std::string& excludeSentence = {});

/// The 3D renderer's texture frame for a synthesis, as chooseBaseFrames draws a 2.5D one's
/// recording: a recording drawn at random (seed) among those under the usual light
/// (kUsualLightShare, when the model knows its recordings' light), never excludeSentence, and
/// in it the frame nearest the rest pose with the lids open and the lips closed.
int64_t chooseTextureFrame(const TalkingHead& head, uint64_t seed, const std::string& excludeSentence = {});

}  // namespace thead::core
