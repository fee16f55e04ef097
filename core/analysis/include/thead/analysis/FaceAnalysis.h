#pragma once
// Locating the face and measuring its features in a frame (thesis §2.6.2): colour segmentation
// in HSL (Eq. 2-4) with boxes learnt from the technician's colour samples (OpenCV's face cascade
// or the motion since the last frame gives the face's box where no region has those colours),
// connected components filtered by the
// person's head model (sizes and relative positions of the features learnt from marked frames,
// scored as in Eq. 2-5; the shape/texture filter of Eq. 2-3 as one more eye source), then in
// tight windows the outer and inner lip contours, the eye openings and the nostrils; feature
// points refined by correlation kernels (marked frames, and cut from the recording by
// addRecordedKernels in SessionAnalysis.h), tracking from the last frame, and the pose by POSIT
// from the eye corners and nostrils.
//
// Departure: no conjugate-gradient search of the correlation -- an exhaustive normalized
// cross-correlation over the small search window with a parabolic sub-pixel peak is exact and
// fast enough for the speed goal. Motion (frame differencing) and the colour re-training within
// a sentence (SessionAnalysis.h, blockWhiteBalance) are here too.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <opencv2/core.hpp>

#include "thead/analysis/FaceTrack.h"
#include "thead/analysis/ShapeFilter.h"
#include "thead/geometry/Camera.h"
#include "thead/session/Session.h"

namespace thead::core {

/// A colour in the HSL space of thesis Eq. 2-4: hue in degrees [0, 360), saturation and
/// luminance in [0, 1].
struct Hsl {
  double h = 0, s = 0, l = 0;
};
Hsl toHsl(const cv::Vec3b& bgr);

/// An HSL box; the hue range may wrap around 360 (hueLo > hueHi).
struct HslBox {
  double hueLo = 0, hueHi = 360, satLo = 0, satHi = 1, lumLo = 0, lumHi = 1;
  bool contains(const Hsl& c) const;
};

/// The boxes of one colour class (skin, lips, hair), learnt from samples: the central 92% of
/// the samples' hue (around their circular mean) widened by 6 degrees, and the central 96% of
/// their saturation and luminance widened by `margin`.
struct ColourClass {
  std::string name;
  std::vector<HslBox> boxes;
  bool contains(const cv::Vec3b& bgr) const;
  static ColourClass learn(const std::string& name, const std::vector<cv::Vec3b>& samples, double margin = 0.04);
  /// 255 where a pixel of the image (8-bit BGR) is of this class, 0 elsewhere. Uses a table
  /// of all 2^24 colours, made on first use (16 MB, about a quarter of a second) and shared by
  /// copies: set the boxes before the first mask.
  cv::Mat mask(const cv::Mat& bgr) const;
  /// The same into `out`, reusing its memory.
  void mask(const cv::Mat& bgr, cv::Mat& out) const;

 private:
  struct Table {
    std::once_flag once;
    std::vector<uint8_t> lut;
  };
  std::shared_ptr<Table> table_ = std::make_shared<Table>();
};

/// The technician's training file (JSON, thead-analysis-training v1): colour samples per class
/// and frames with marked feature points.
struct AnalysisTraining {
  struct MarkedFrame {
    std::string sentence;
    int64_t frame = 0;
    std::vector<std::pair<std::string, glm::dvec2>> points;  ///< landmark name, pixels
    cv::Mat image;  ///< the frame (8-bit BGR), loaded by sampleRegions(); not in the file
  };
  /// A rectangle of one colour class in a frame of a sentence, to sample.
  struct ColourRegion {
    std::string colourClass;  ///< "skin", "lips" or "hair"
    std::string sentence;
    int64_t frame = 0;
    cv::Rect rect;  ///< pixels
  };
  std::vector<cv::Vec3b> skin, lips, hair;
  std::vector<ColourRegion> regions;  ///< sampled into skin/lips/hair by sampleRegions()
  std::vector<MarkedFrame> frames;

  /// Adds the pixels of every region to its class and loads the marked frames' images (for the
  /// feature kernels), reading the session's videos. Throws DataError naming a sentence that is
  /// not in the session.
  void sampleRegions(const Session& session);

  void write(const std::filesystem::path& path) const;
  /// Throws IoError, or DataError naming the file for a malformed or other-version file.
  static AnalysisTraining read(const std::filesystem::path& path);
};

/// What analysis knows of the person: colours and the head model of the features.
struct FaceModel {
  ColourClass skin, lips, hair;
  /// Feature points relative to the midpoint of the inner eye corners, in units of the inner
  /// eye-corner distance (mean over the marked frames).
  std::vector<std::pair<std::string, glm::dvec2>> layout;
  double innerEyeDistancePx = 0;  ///< mean over the marked frames
  /// The skin's colour under the training light: median B, G, R (0..255) of the two cheek
  /// patches (see skinReference()) of the marked frames; NaN when no marked frame had an image.
  /// analyzeVideo() white-balances a sentence lit otherwise to it before the colour classes.
  glm::dvec3 skinReferenceBgr{std::nan(""), std::nan(""), std::nan("")};
  /// 3D points of the pose features (head frame, mm), in the order of poseFeatures().
  std::vector<glm::dvec3> posePoints;
  /// True when posePoints were fitted to the marked frames (the given ones did not fit them).
  bool personalized = false;
  /// Correlation kernels (§2.6.2, "high accuracy feature points"): luminance patches around each
  /// marked point of the marked frames, by point name; empty when the frames had no images.
  /// Beyond the thesis, the kernels of the eye and mouth corners lie beside the corner, outside
  /// the eye or mouth (kernelRect). More kernels are cut from the recording itself by
  /// addRecordedKernels (SessionAnalysis.h).
  struct Kernel {
    std::string point;
    cv::Mat patch;      ///< 32-bit float luminance
    glm::dvec2 offset;  ///< the point's position in the patch (pixels)
    /// For a kernel cut from the recording, the shape of the feature where it was cut: mouth
    /// width and height over the inner eye-corner distance (mouth corners), the lid gap in mm
    /// and 0 (eye corners). NaN for the marked frames' kernels.
    glm::dvec2 shape{std::nan(""), std::nan("")};
    bool recorded() const { return !std::isnan(shape.x); }
  };
  std::vector<Kernel> kernels;
  /// Where the kernel of a feature point at p (pixels) is cut: a square of half the inner
  /// eye-corner distance, centred on p except at the eye and mouth corners, where it is moved
  /// outward, away from the eye's or the mouth's centre, to lie beside the corner.
  cv::Rect kernelRect(const std::string& point, glm::dvec2 p) const;
  /// How far each inner lip edge as marked lies beyond (positive) or within the edge the
  /// analysis measures, in pixels: half the median difference of the opening on the marked
  /// frames whose mouth is open (at least 1.5 px), within +-1 px; 0 without one. Added to every
  /// measured opening (a measured closure stays closed).
  double lipEdgeOffsetPx = 0;
  /// The shape/texture filter (Eq. 2-3) tuned on the marked frames (ShapeFilter.h); its
  /// components are one more source of eye candidates when the colour analysis finds no pair.
  /// shapeScan.bestScore is 0 when no marked frame had its image.
  ShapeScan shapeScan;

  /// OpenCV's frontal-face cascade (Debian's opencv-data), the face's box where no region has
  /// the person's colours; empty turns it off. A file that is missing or can't be loaded is an
  /// error (checkFaceCascade), not a face source silently lost.
  std::string faceCascade = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_alt2.xml";

  static FaceModel train(const AnalysisTraining& training, const std::vector<glm::dvec3>& posePoints);
  glm::dvec2 expected(const std::string& name, glm::dvec2 eyeMid, double eyeDistance) const;
};

/// Throws DataError, naming the file and what to do, when model.faceCascade names a cascade
/// that is missing or can't be loaded (analyzeVideo checks it first). Checked once per file.
void checkFaceCascade(const FaceModel& model);

/// The best match of a kernel in a 32-bit float luminance image: normalized cross-correlation
/// (mean removed, so robust to lighting as the thesis's high-pass filter is) over the positions
/// that put the kernel's point within `radius` pixels of `start`, the peak refined to sub-pixel
/// by a parabola in x and in y. ncc is -2 (and point NaN) when that area leaves the image.
struct KernelMatch {
  double ncc = -2;
  glm::dvec2 point{std::nan(""), std::nan("")};
};
KernelMatch matchKernel(const cv::Mat& luminance, const FaceModel::Kernel& kernel, glm::dvec2 start, int radius);

/// The six pose features, in order: four eye corners (left outer, left inner, right inner, right
/// outer) and two nostrils (left, right).
const std::vector<std::string>& poseFeatures();

/// The skin's colour in a frame: median B, G, R of two cheek patches placed from the six pose
/// points (poseFeatures() order, pixels): below each outer eye corner by 0.9 of the inner
/// eye-corner distance d, 0.15 d towards the nose, 0.3 d square. NaN when a patch leaves the
/// frame or the points are missing.
glm::dvec3 skinReference(const cv::Mat& bgr, const std::vector<glm::dvec2>& posePoints);

/// The feature points the analysis reports (FaceFrame::points order).
const std::vector<std::string>& analysisPointNames();

/// Temporal filtering of a sentence's track (§2.6.2: "filtering over time reduces the error"):
/// each feature point is smoothed over runs of found frames by a centred binomial filter of
/// 2 * halfWidth + 1 taps (shorter at the ends of a run), and the pose is estimated again from
/// the smoothed points. The inner lip midpoints of a frame measured closed are left as measured
/// (a closure lasts a frame or two). Frames that are not found are left as they are.
void filterTrack(FaceTrack& track, const FaceModel& model, const CameraIntrinsics& camera, int halfWidth = 2);

/// Analyses one frame (8-bit BGR). previous (may be null) is the last frame's result, used to
/// place the search windows; previousBgr (may be null) the last frame itself, for motion. The
/// face's region is the largest of the person's colours; where there is none, the last frame's
/// points' box when tracking, else OpenCV's face cascade (flag kCascadeFace), else the motion
/// since previousBgr by frame differencing (flag kMotionFace). The frame's found flag is false
/// with confidence 0 when the face or a pose feature is lost.
FaceFrame analyzeFrame(const cv::Mat& bgr, const FaceModel& model, const CameraIntrinsics& camera,
                       const FaceFrame* previous, const cv::Mat* previousBgr = nullptr);

}  // namespace thead::core
