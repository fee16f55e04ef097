#include "thead/player/TalkingHead.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <unordered_map>
#include <unordered_set>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"
#include "thead/base/Random.h"
#include "thead/player/Grain.h"
#include "thead/player/OpenCache.h"
#include "thead/player/RecordedScene.h"

namespace thead::core {

namespace fs = std::filesystem;

std::optional<HeadRendererKind> headRendererFromName(std::string_view n) {
  if (n == "3d" || n == "3D") return HeadRendererKind::ThreeD;
  if (n == "2.5d" || n == "2.5D" || n == "25d") return HeadRendererKind::TwoAndHalfD;
  return std::nullopt;
}

struct TalkingHead::Impl {
  ModelDatabase db;
  SelectionDatabase selection;
  HeadModel head;
  CameraIntrinsics camera;
  std::vector<ModelFrame> frames;
  std::unordered_map<int64_t, const ModelFrame*> byId;
  std::vector<TalkingHead::Expression> expressions;
  std::map<std::string, std::unique_ptr<PartOverlay>> overlays;
  std::map<std::string, double> grain;         // MODEL/grain.json: noise sd per part, grey levels
  Resampling resampling = Resampling::Linear;  // of the normalized samples
  std::map<std::string, cv::Vec3f> baseLight;  // each recording's light (ModelDatabase::baseLight)
  bool baseFace = false;
  std::unordered_set<std::string> baseSentences;  // the sentences with base-face crops
  int64_t firstBaseFrame = -1;                    // the first kept frame with one
  Pose rest;
  cv::Mat backdrop;
  int64_t textureFrame = -1;
  double eyeOpenMm = 0;  // the median lid opening of the frames
  std::unique_ptr<EyeSamples> eyes;
  std::string eyesProblem;
  Impl(ModelDatabase&& d) : db(std::move(d)) {}
};

TalkingHead::TalkingHead(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
TalkingHead::TalkingHead(TalkingHead&&) noexcept = default;
TalkingHead::~TalkingHead() = default;

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

/// How badly a frame would texture the 3D head (lower is better): degrees from the rest pose,
/// plus mm of lip opening, plus twice the mm its lids are below the usual open height.
double textureScore(const ModelFrame& f, const Pose& rest, double eyeOpenMm) {
  const double angle = glm::length(f.pose.rotationDeg - rest.rotationDeg);
  const double lips = std::isfinite(f.openingMm) ? std::abs(f.openingMm) : 10;
  const double lids = std::isfinite(f.eyeHeightMm) ? std::max(0.0, eyeOpenMm - f.eyeHeightMm) : 5;
  return angle + lips + 2 * lids;
}

/// All the model's frames and the unit selection database: from the open cache when it holds
/// this catalog's contents, else from the catalog (then kept in the cache for a large model).
/// False when cancelled.
bool readFramesAndSelection(const ModelDatabase& db, const fs::path& dir, std::vector<ModelFrame>& all,
                            SelectionDatabase& selection, ProgressSink& progress) {
  const std::optional<int64_t> token = db.changeToken();
  const fs::path cache = token ? opencache::fileFor(dir) : fs::path();
  if (auto kept = opencache::read(cache, token.value_or(0))) {
    all = std::move(kept->frames);
    selection = std::move(kept->selection);
    return true;
  }
  progress.report(0.05, "reading the frames");
  all = db.frames();
  if (progress.cancelRequested()) return false;
  progress.report(0.4, "reading the frames for the search");
  selection = SelectionDatabase::fromModel(db, all);
  if (progress.cancelRequested()) return false;
  if (!cache.empty() && static_cast<int64_t>(all.size()) >= opencache::minFrames()) {
    progress.report(0.45, "keeping the frames for the next open");
    opencache::Contents c{std::move(all), std::move(selection)};
    opencache::write(cache, *token, c);
    all = std::move(c.frames);
    selection = std::move(c.selection);
  }
  return true;
}

}  // namespace

TalkingHead TalkingHead::open(const fs::path& dir, HeadModel head) {
  NullProgress quiet;
  return std::move(*open(dir, std::move(head), quiet));
}

std::optional<TalkingHead> TalkingHead::open(const fs::path& dir, HeadModel head, ProgressSink& progress) {
  progress.report(0, "opening the catalog");
  auto impl = std::make_unique<Impl>(ModelDatabase::open(dir));
  Impl& m = *impl;
  m.head = std::move(head);
  // One snapshot for everything read from the catalog: a closure corrector committing meanwhile
  // is seen entirely or not at all.
  std::optional<ModelDatabase::ReadSnapshot> snapshot(m.db.readSnapshot());
  m.camera = m.db.camera();
  m.resampling = m.db.sampleResampling();
  m.baseLight = m.db.baseLight();
  std::vector<ModelFrame> all;
  if (!readFramesAndSelection(m.db, dir, all, m.selection, progress)) return std::nullopt;
  for (const auto& e : m.db.expressions()) {
    TalkingHead::Expression x;
    x.segment = e;
    for (const auto& f : all)
      if (f.sentence == e.sentence) x.frames.push_back(f);
    if (x.frames.size() >= 3) m.expressions.push_back(std::move(x));
  }
  std::erase_if(all, [](const ModelFrame& f) { return f.discarded; });  // (after the expressions took theirs)
  m.frames = std::move(all);
  if (m.frames.empty()) throw DataError("the model has no kept frames", ErrorContext::inFile(dir));
  m.byId.reserve(m.frames.size());
  for (const auto& f : m.frames) m.byId[f.id] = &f;
  for (const auto& x : m.expressions)
    for (const auto& f : x.frames) m.byId.emplace(f.id, &f);
  for (const auto& p : m.db.parts()) {
    if (!p.normalized) {
      const std::set<std::string> with = m.db.sentencesWithSamples(p.name);
      m.baseSentences.insert(with.begin(), with.end());
      m.baseFace = !m.baseSentences.empty();
      continue;
    }
    PartNormalizer n(m.head, p.name, p.view.pxPerMm, p.view.offsetMm);
    if (n.view().width != p.view.width || n.view().height != p.view.height)
      throw DataError("the head model does not give the model's " + p.name + " view (" +
                          std::to_string(n.view().width) + "x" + std::to_string(n.view().height) + " against " +
                          std::to_string(p.view.width) + "x" + std::to_string(p.view.height) +
                          "): open it with the head model it was built with (MODEL/head)",
                      ErrorContext::inFile(dir));
    const auto mask = m.db.mask(p.name);  // the catalog's (an edited mask), else the build's file
    const fs::path maskFile = mask ? mask->png : dir / "masks" / (p.name + ".png");
    cv::Mat alpha = cv::imread(maskFile.string(), cv::IMREAD_GRAYSCALE);
    if (alpha.empty()) throw IoError("can't read the alpha mask", ErrorContext::inFile(maskFile));
    m.overlays[p.name] = std::make_unique<PartOverlay>(n, alpha);
  }
  if (!m.overlays.count(parts::kMouth)) throw DataError("the model has no mouth samples", ErrorContext::inFile(dir));
  snapshot.reset();
  if (progress.cancelRequested()) return std::nullopt;
  progress.report(0.8, "the eye samples and the rest pose");
  m.grain = readGrain(dir);
  if (m.overlays.count(parts::kEyeLeft) || m.overlays.count(parts::kEyeRight)) {
    try {
      m.eyes = std::make_unique<EyeSamples>(m.frames);
    } catch (const DataError& e) {
      m.eyesProblem = e.what();
    }
  }
  for (const auto& f : m.frames)
    if (m.baseSentences.count(f.sentence)) {
      m.firstBaseFrame = f.id;
      break;
    }
  // Rest pose: the median of each angle and coordinate.
  std::vector<double> c[6];
  for (const auto& f : m.frames) {
    for (int k = 0; k < 3; ++k) c[k].push_back(f.pose.rotationDeg[k]), c[3 + k].push_back(f.pose.translationMm[k]);
  }
  for (int k = 0; k < 3; ++k) m.rest.rotationDeg[k] = median(c[k]), m.rest.translationMm[k] = median(c[3 + k]);
  // Backdrop.
  m.backdrop = cv::imread((dir / "backdrop.png").string(), cv::IMREAD_COLOR);
  if (!m.backdrop.empty() && (m.backdrop.cols != m.camera.width || m.backdrop.rows != m.camera.height))
    m.backdrop.release();
  if (m.backdrop.empty()) {
    cv::Scalar colour(128, 128, 128);
    if (m.baseFace) {
      // An older model without a backdrop: the median colour of a crop's border.
      if (auto crop = m.db.sample(parts::kBase, m.firstBaseFrame)) {
        std::vector<double> ch[3];
        for (int x = 0; x < crop->cols; ++x)
          for (int k = 0; k < 3; ++k) ch[k].push_back(crop->at<cv::Vec3b>(0, x)[k]);
        colour = cv::Scalar(median(ch[0]), median(ch[1]), median(ch[2]));
      }
    }
    m.backdrop = cv::Mat(m.camera.height, m.camera.width, CV_8UC3, colour);
  }
  // The 3D texture frame: near the rest pose, lids open, lips closed.
  std::vector<double> eyes;
  for (const auto& f : m.frames)
    if (std::isfinite(f.eyeHeightMm)) eyes.push_back(f.eyeHeightMm);
  m.eyeOpenMm = median(eyes);
  double best = 1e300;
  for (const auto& f : m.frames)
    if (!m.baseFace || m.baseSentences.count(f.sentence))  // (a base crop textures it)
      if (const double score = textureScore(f, m.rest, m.eyeOpenMm); score < best) best = score, m.textureFrame = f.id;
  progress.report(1, "opened");
  return TalkingHead(std::move(impl));
}

const ModelDatabase& TalkingHead::database() const { return impl_->db; }
const SelectionDatabase& TalkingHead::selection() const { return impl_->selection; }
const HeadModel& TalkingHead::head() const { return impl_->head; }
const CameraIntrinsics& TalkingHead::camera() const { return impl_->camera; }
const std::vector<ModelFrame>& TalkingHead::frames() const { return impl_->frames; }
const ModelFrame& TalkingHead::frame(int64_t id) const {
  auto it = impl_->byId.find(id);
  THEAD_ASSERT(it != impl_->byId.end(), "a kept or expression frame of the model");
  return *it->second;
}
const std::vector<TalkingHead::Expression>& TalkingHead::expressions() const { return impl_->expressions; }
const TalkingHead::Expression* TalkingHead::expression(const std::string& part, const std::string& name) const {
  for (const auto& x : impl_->expressions)
    if (x.segment.part == part && x.segment.name == name) return &x;
  return nullptr;
}
double TalkingHead::grainSd(const std::string& part) const {
  auto it = impl_->grain.find(part);
  return it == impl_->grain.end() ? 0.0 : it->second;
}

const std::map<std::string, cv::Vec3f>& TalkingHead::baseLight() const { return impl_->baseLight; }
bool TalkingHead::hasBaseCrop(const ModelFrame& frame) const { return impl_->baseSentences.count(frame.sentence) > 0; }
int64_t TalkingHead::firstBaseFrame() const { return impl_->firstBaseFrame; }
double TalkingHead::sharpen(const std::string& part) const { return partSharpen(part, impl_->resampling); }

void TalkingHead::setMaskAlpha(const std::string& part, const cv::Mat& alpha8) {
  auto it = impl_->overlays.find(part);
  if (it == impl_->overlays.end()) throw DataError("the model has no overlay of the part \"" + part + "\"");
  *it->second = PartOverlay(it->second->normalizer(), alpha8.clone());
}

const PartOverlay* TalkingHead::overlay(const std::string& part) const {
  auto it = impl_->overlays.find(part);
  return it == impl_->overlays.end() ? nullptr : it->second.get();
}
bool TalkingHead::hasBaseFace() const { return impl_->baseFace; }
const Pose& TalkingHead::restPose() const { return impl_->rest; }
const cv::Mat& TalkingHead::backdrop() const { return impl_->backdrop; }
int64_t TalkingHead::textureFrame() const { return impl_->textureFrame; }
double TalkingHead::usualEyeOpeningMm() const { return impl_->eyeOpenMm; }
const EyeSamples& TalkingHead::eyeSamples() const {
  if (!impl_->eyes) throw DataError(impl_->eyesProblem.empty() ? "the model has no eye samples" : impl_->eyesProblem);
  return *impl_->eyes;
}

namespace {

// Decoded samples of the last few frames per part: a junction blends two streams, and the
// archive decodes fastest in recording order.
class SampleCache {
 public:
  explicit SampleCache(const ModelDatabase& db) : db_(db) {}
  const cv::Mat& get(const std::string& part, int64_t id) {
    auto& list = cache_[part];
    for (const auto& [k, img] : list)
      if (k == id) return img;
    std::optional<cv::Mat> s = db_.sample(part, id);
    if (!s) throw DataError("the model has no " + part + " sample of frame " + std::to_string(id));
    list.emplace_front(id, std::move(*s));
    if (list.size() > 6) list.pop_back();
    return list.front().second;
  }

 private:
  const ModelDatabase& db_;
  std::map<std::string, std::deque<std::pair<int64_t, cv::Mat>>> cache_;
};

/// How the renderers draw a part over a face: its grain (seeded) and sharpening.
OverlayBlend partBlend(const TalkingHead& h, const std::string& part, uint64_t grainSeed) {
  OverlayBlend b;
  b.grainSd = h.grainSd(part);
  b.grainSeed = grainSeed;
  b.sharpen = h.sharpen(part);
  return b;
}

cv::Mat mouthSample(SampleCache& cache, const PlayerFrame& f) {
  // A header of its own (the data shared): the second get() may drop this sample from the cache.
  const cv::Mat a = cache.get(parts::kMouth, f.mouth);
  if (f.mouthBlend < 0 || f.blend <= 0) return a;
  cv::Mat out;
  cv::addWeighted(a, 1.0 - f.blend, cache.get(parts::kMouth, f.mouthBlend), f.blend, 0.0, out);
  return out;
}

}  // namespace

class HeadRenderer25d final : public HeadRenderer {
 public:
  explicit HeadRenderer25d(const TalkingHead& h) : h_(h), cache_(h.database()) {
    if (!h.hasBaseFace())
      throw DataError(
          "the 2.5D renderer needs base-face crops: build the model without --no-base-face, or use --renderer 3d");
  }
  HeadRendererKind kind() const override { return HeadRendererKind::TwoAndHalfD; }
  std::string description() const override { return "2.5d: recorded base frames, parts overlaid at their poses"; }
  cv::Mat render(const PlayerFrame& f) override {
    THEAD_ASSERT(f.base >= 0 && f.mouth >= 0, "a 2.5D frame names its base frame and mouth sample");
    cv::Mat img = h_.backdrop().clone();
    const cv::Mat& crop = cache_.get(parts::kBase, f.base);
    auto origin = h_.database().sampleOrigin(parts::kBase, f.base);
    if (!origin) throw DataError("no base-face crop for frame " + std::to_string(f.base));
    pasteFeathered(img, crop, *origin, std::max(3, crop.cols / 16));
    // The base face's grain (its crops are compressed harder than the samples) over the whole
    // frame, the backdrop included, as a camera's noise is; its own per base frame.
    if (const double sd = h_.grainSd(parts::kBase); sd > 0)
      img = withGrain(img, sd, static_cast<uint64_t>(f.base) * 0x9E3779B97F4A7C15ULL + 7);
    const Pose& pose = h_.frame(f.base).pose;
    lastPose_ = pose;
    // The grain of a frame follows from what it shows: the same frame renders the same picture.
    OverlayBlend blend = partBlend(h_, parts::kMouth,
                                   static_cast<uint64_t>(f.base) * 0x100000001b3ULL ^
                                       static_cast<uint64_t>(f.mouth) * 31 ^ static_cast<uint64_t>(f.mouthBlend + 1));
    h_.overlay(parts::kMouth)->draw(img, mouthSample(cache_, f), pose, h_.camera(), blend);
    if (f.eyes >= 0)
      for (const char* part : {parts::kEyeLeft, parts::kEyeRight})
        if (const PartOverlay* o = h_.overlay(part)) {
          blend = partBlend(h_, part, blend.grainSeed * 6364136223846793005ULL + 1442695040888963407ULL);
          o->draw(img, cache_.get(part, f.eyes), pose, h_.camera(), blend);
        }
    return img;
  }

 private:
  const TalkingHead& h_;
  SampleCache cache_;
};

class HeadRenderer3d final : public HeadRenderer {
 public:
  HeadRenderer3d(const TalkingHead& h, RendererKind backend, int64_t textureFrame) : h_(h), cache_(h.database()) {
    renderer_ = makeRenderer(backend, h.camera());
    const HeadPart* base = h.head().part(parts::kBase);
    if (!base) throw DataError("the head model has no base part");
    baseMesh_ = RenderMesh::fromPart(*base);
    pivot_ = h.head().landmarkPosition(landmarks::kSkullBase);
    // Background: the backdrop's median border colour.
    const cv::Mat& b = h.backdrop();
    std::vector<double> ch[3];
    for (int x = 0; x < b.cols; x += 2)
      for (int y : {0, b.rows - 1})
        for (int k = 0; k < 3; ++k) ch[k].push_back(b.at<cv::Vec3b>(y, x)[k]);
    for (int k = 0; k < 3; ++k) {
      std::nth_element(ch[k].begin(), ch[k].begin() + ch[k].size() / 2, ch[k].end());
      background_[k] = ch[k][ch[k].size() / 2];
    }
    // Base texture: the texture frame's crop (or its whole frame region of the backdrop when
    // the model has no crops), each vertex projected with that frame's pose.
    const ModelFrame& tf = h.frame(textureFrame);
    cv::Point origin(0, 0);
    if (h.hasBaseFace()) {
      baseTexture_ = cache_.get(parts::kBase, tf.id).clone();
      origin = *h.database().sampleOrigin(parts::kBase, tf.id);
    } else {
      baseTexture_ = h.backdrop().clone();
    }
    // The face under each part in the texture frame, normalized into the part's view: the
    // samples' colours are matched to it.
    {
      cv::Mat whole = h.backdrop().clone();
      if (h.hasBaseFace()) pasteFeathered(whole, baseTexture_, origin, 0);
      for (const char* name : {parts::kMouth, parts::kEyeLeft, parts::kEyeRight})
        if (const PartOverlay* o = h.overlay(name))
          reference_[name] = o->normalizer().normalize(whole, tf.pose, h.camera());
    }
    auto project = [&](RenderMesh& mesh) {
      for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::dvec2 q = h.camera().project(tf.pose.toCamera(glm::dvec3(mesh.positions[i])));
        mesh.texcoords[i] = glm::vec2(static_cast<float>((q.x - origin.x + 0.5) / baseTexture_.cols),
                                      static_cast<float>(1.0 - (q.y - origin.y + 0.5) / baseTexture_.rows));
      }
    };
    project(baseMesh_);
    // The recorded scene around the head (hair, ears, neck, shoulders, backdrop): the texture
    // frame as the 2.5D renderer draws it, moved with the head.
    if (h.hasBaseFace())
      scene_ = std::make_unique<RecordedScene>(renderBaseFrame(h, tf.id), tf.pose, h.head(), h.camera());
    // Eye globes, textured from the same frame (its lids open), turned about their centres.
    const std::pair<const char*, const char*> globes[2] = {{parts::kGlobeLeft, landmarks::kEyeLeftCentre},
                                                           {parts::kGlobeRight, landmarks::kEyeRightCentre}};
    for (const auto& [part, centre] : globes) {
      const HeadPart* g = h.head().part(part);
      if (!g || !h.head().landmark(centre)) continue;
      Globe gl;
      gl.mesh = RenderMesh::fromPart(*g);
      project(gl.mesh);
      gl.centre = h.head().landmarkPosition(centre);
      globes_.push_back(std::move(gl));
    }
    // The lid openings of the eye parts: uncovered pixels enclosed by the part's polygons.
    for (const char* name : {parts::kEyeLeft, parts::kEyeRight}) {
      const PartOverlay* o = h.overlay(name);
      if (!o) continue;
      cv::Mat outside = o->normalizer().coverage().clone();  // 255 on the part
      cv::Mat filled = outside.clone();
      cv::Mat ff = cv::Mat::zeros(filled.rows + 2, filled.cols + 2, CV_8U);
      for (int x = 0; x < filled.cols; ++x)
        for (int y : {0, filled.rows - 1})
          if (!filled.at<uint8_t>(y, x)) cv::floodFill(filled, ff, cv::Point(x, y), 128);
      for (int y = 0; y < filled.rows; ++y)
        for (int x : {0, filled.cols - 1})
          if (!filled.at<uint8_t>(y, x)) cv::floodFill(filled, ff, cv::Point(x, y), 128);
      opening_[name] = filled == 0;  // neither on the part nor reachable from the border
    }
  }
  HeadRendererKind kind() const override { return HeadRendererKind::ThreeD; }
  std::string description() const override {
    return std::string(scene_ ? "3d: head model in the recorded scene, " : "3d: head model, ") +
           renderer_->description();
  }
  cv::Mat render(const PlayerFrame& f) override {
    THEAD_ASSERT(f.mouth >= 0, "a frame names its mouth sample");
    const Pose pose = articulate(h_.restPose(), f.head, pivot_);
    lastPose_ = pose;
    renderer_->begin(scene_ ? RecordedScene::key() : background_);
    DrawCall call;
    call.modelToCamera = pose.headToCamera();
    call.mesh = &baseMesh_;
    call.texture = &baseTexture_;
    call.textureKey = 1;
    call.ambient = 1, call.diffuse = 0;  // the recorded texture carries its own light
    renderer_->draw(call);
    // A part's sample through its mask, colour-matched to the base texture; the eyes cut open
    // between their lids when there are globes to show.
    auto part = [&](const char* name, const cv::Mat& sample, bool eye) {
      const PartOverlay* o = h_.overlay(name);
      if (!o) return;
      cv::Mat tex = o->withAlpha(o->matchColour(sample, reference_.at(name)));
      if (eye && !globes_.empty()) {
        const glm::dvec3 gc = h_.head().landmarkPosition(
            std::string(name) == parts::kEyeLeft ? landmarks::kEyeLeftCentre : landmarks::kEyeRightCentre);
        const glm::dvec2 px = o->view().toPixel(glm::dvec2(gc.x, gc.y));
        cutOpening(tex, opening_.at(name), o->normalizer().coverage(),
                   cv::Point(static_cast<int>(px.x), static_cast<int>(px.y)));
      }
      DrawCall c = call;
      c.mesh = &o->mesh();
      c.texture = &tex;
      c.textureKey = 0;
      c.blend = true;
      c.depthTest = false, c.depthWrite = false, c.cullBackFaces = false;
      renderer_->draw(c);
    };
    // The globes under the lids, turned towards the gaze point.
    if (f.eyes >= 0)
      for (const Globe& g : globes_) {
        DrawCall c = call;
        c.mesh = &g.mesh;
        const glm::dmat3 r = rotationFromDegrees({-f.gazeDeg.y, f.gazeDeg.x, 0});
        glm::dmat4 turn(1.0);
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) turn[a][b] = r[a][b];
        turn[3] = glm::dvec4(g.centre - r * g.centre, 1.0);
        c.modelToCamera = call.modelToCamera * turn;
        // Behind the base face's sockets: the depth test keeps them inside the openings.
        c.depthTest = true, c.depthWrite = false, c.cullBackFaces = true;
        renderer_->draw(c);
      }
    if (!scene_) part(parts::kMouth, mouthSample(cache_, f), false);
    if (f.eyes >= 0)
      for (const char* name : {parts::kEyeLeft, parts::kEyeRight})
        if (h_.overlay(name)) part(name, cache_.get(name, f.eyes), true);
    if (!scene_) return renderer_->finish();
    // In the recorded scene: the head laid on it, then the mouth drawn as the 2.5D renderer draws
    // it (colour-matched to the face under it, sharpened, grained), which may reach past the face's
    // outline with a dropped jaw.
    cv::Mat img = scene_->composite(renderer_->finish(), pose, &lastHeadWeight_);
    // The base face's grain, as the 2.5D renderer adds it, its own per frame shown.
    const uint64_t shown =
        static_cast<uint64_t>(f.mouth) * 0x9E3779B97F4A7C15ULL ^ static_cast<uint64_t>(f.eyes + 1) * 0x100000001b3ULL ^
        static_cast<uint64_t>(std::llround(1000 * (f.head.rotationDeg.x + 7 * f.head.rotationDeg.y)));
    if (const double sd = h_.grainSd(parts::kBase); sd > 0) img = withGrain(img, sd, shown + 7);
    const OverlayBlend blend = partBlend(
        h_, parts::kMouth, static_cast<uint64_t>(f.mouth) * 0x100000001b3ULL ^ static_cast<uint64_t>(f.mouthBlend + 1));
    if (const PartOverlay* o = h_.overlay(parts::kMouth))
      o->draw(img, mouthSample(cache_, f), pose, h_.camera(), blend);
    return img;
  }

 private:
  const TalkingHead& h_;
  SampleCache cache_;
  std::unique_ptr<Renderer> renderer_;
  RenderMesh baseMesh_;
  cv::Mat baseTexture_;
  glm::dvec3 pivot_{0.0};
  cv::Scalar background_{128, 128, 128};
  std::map<std::string, cv::Mat> reference_;
  struct Globe {
    RenderMesh mesh;
    glm::dvec3 centre{0.0};
  };
  std::vector<Globe> globes_;
  std::map<std::string, cv::Mat> opening_;
  std::unique_ptr<RecordedScene> scene_;  // null without base-face crops: a plain backdrop

  // Over the lid opening, between the lids, the sample becomes transparent so that the turned
  // globe shows there. The lids are found down the globe centre's column: the run of pixels
  // unlike the lids' skin (the median colour of the part's opaque pixels) around the centre;
  // a closed eye has none and stays opaque.
  static void cutOpening(cv::Mat& bgra, const cv::Mat& opening, const cv::Mat& coverage, cv::Point centre) {
    std::vector<int> ch[3];
    for (int y = 0; y < bgra.rows; ++y)
      for (int x = 0; x < bgra.cols; ++x)
        if (coverage.at<uint8_t>(y, x) && bgra.at<cv::Vec4b>(y, x)[3] == 255)
          for (int k = 0; k < 3; ++k) ch[k].push_back(bgra.at<cv::Vec4b>(y, x)[k]);
    if (ch[0].empty() || centre.x < 0 || centre.y < 0 || centre.x >= bgra.cols || centre.y >= bgra.rows) return;
    int skin[3];
    for (int k = 0; k < 3; ++k) {
      std::nth_element(ch[k].begin(), ch[k].begin() + ch[k].size() / 2, ch[k].end());
      skin[k] = ch[k][ch[k].size() / 2];
    }
    auto unlikeSkin = [&](int x, int y) {
      const cv::Vec4b& p = bgra.at<cv::Vec4b>(y, x);
      return std::abs(p[0] - skin[0]) + std::abs(p[1] - skin[1]) + std::abs(p[2] - skin[2]) > 60;
    };
    // The run around the centre row (allowing the pupil's dark and the sclera's light alike).
    int top = -1, bottom = -1;
    for (int d = 0; d <= 2 && top < 0; ++d)
      for (int y : {centre.y - d, centre.y + d})
        if (y >= 0 && y < bgra.rows && opening.at<uint8_t>(y, centre.x) && unlikeSkin(centre.x, y)) {
          top = bottom = y;
          break;
        }
    if (top < 0) return;  // lids closed over the centre
    while (top > 0 && opening.at<uint8_t>(top - 1, centre.x) && unlikeSkin(centre.x, top - 1)) --top;
    while (bottom + 1 < bgra.rows && opening.at<uint8_t>(bottom + 1, centre.x) && unlikeSkin(centre.x, bottom + 1))
      ++bottom;
    for (int y = top; y <= bottom; ++y)
      for (int x = 0; x < bgra.cols; ++x)
        if (opening.at<uint8_t>(y, x) && unlikeSkin(x, y)) bgra.at<cv::Vec4b>(y, x)[3] = 0;
  }
};

cv::Mat renderBaseFrame(const TalkingHead& head, int64_t frameId) {
  if (!head.hasBaseFace()) throw DataError("the model has no base-face crops (built with --no-base-face)");
  const auto crop = head.database().sample(parts::kBase, frameId);
  const auto origin = head.database().sampleOrigin(parts::kBase, frameId);
  if (!crop || !origin) throw DataError("no base-face crop for frame " + std::to_string(frameId));
  cv::Mat img = head.backdrop().clone();
  pasteFeathered(img, *crop, *origin, std::max(3, crop->cols / 16));
  return img;
}

std::unique_ptr<HeadRenderer> makeHeadRenderer(const TalkingHead& head, HeadRendererKind kind, RendererKind backend,
                                               int64_t textureFrame) {
  if (kind == HeadRendererKind::TwoAndHalfD) return std::make_unique<HeadRenderer25d>(head);
  return std::make_unique<HeadRenderer3d>(head, backend, textureFrame >= 0 ? textureFrame : head.textureFrame());
}

namespace {

/// Consecutive kept frames of one recorded sentence: a run of base frames without a cut.
struct BaseStretch {
  std::vector<const ModelFrame*> frames;
  /// Seconds it plays, its last frame shown for one frame period of its recording.
  double seconds() const {
    const double period = frames.size() > 1 ? (frames.back()->time - frames.front()->time) / (frames.size() - 1) : 0.04;
    return frames.back()->time - frames.front()->time + period;
  }
};

/// How far apart two head poses look: degrees of rotation plus 0.2 a mm of translation.
double poseStep(const Pose& a, const Pose& b) {
  return glm::length(a.rotationDeg - b.rotationDeg) + 0.2 * glm::length(a.translationMm - b.translationMm);
}

/// Of the items (stretches, recordings), the share nearest the median light (its chroma: B - G and
/// R - G, which a viewer sees as a cast; the brightness matters less), nearest first, when the
/// model knows the lights of at least 8 of them; else all of them, as they were.
template <class T, class SentenceOf>
std::vector<T> underUsualLight(const TalkingHead& head, std::vector<T> items, SentenceOf sentenceOf) {
  constexpr size_t kMinKnown = 8, kMinKept = 4;
  const auto& lights = head.baseLight();
  std::vector<std::pair<T, cv::Vec2f>> known;
  for (const T& s : items) {
    auto it = lights.find(sentenceOf(s));
    if (it != lights.end())
      known.emplace_back(s, cv::Vec2f(it->second[0] - it->second[1], it->second[2] - it->second[1]));
  }
  if (known.size() < kMinKnown) return items;
  auto median = [&](int k) {
    std::vector<float> v;
    for (const auto& [s, c] : known) v.push_back(c[k]);
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const cv::Vec2f m(median(0), median(1));
  std::stable_sort(known.begin(), known.end(),
                   [&](const auto& a, const auto& b) { return cv::norm(a.second - m) < cv::norm(b.second - m); });
  const size_t keep = std::max(kMinKept, static_cast<size_t>(std::ceil(kUsualLightShare * known.size())));
  std::vector<T> out;
  for (size_t i = 0; i < std::min(keep, known.size()); ++i) out.push_back(known[i].first);
  return out;
}

}  // namespace

std::vector<int64_t> chooseBaseFrames(const TalkingHead& head, int n, double fps, uint64_t seed,
                                      const std::string& excludeSentence) {
  THEAD_ASSERT(n >= 0 && fps > 0, "a frame count and a positive rate");
  std::vector<BaseStretch> stretches;
  for (const auto& f : head.frames()) {
    if (f.sentence == excludeSentence || !head.hasBaseCrop(f)) continue;
    if (stretches.empty() || stretches.back().frames.back()->sentence != f.sentence ||
        f.frame != stretches.back().frames.back()->frame + 1)
      stretches.emplace_back();
    stretches.back().frames.push_back(&f);
  }
  if (stretches.empty())
    throw DataError(excludeSentence.empty()
                        ? std::string("the model has no base-face crops (built with --no-base-face)")
                        : "the model has no base-face crops outside sentence \"" + excludeSentence + "\"");
  SplitMix64 rng(seed ^ 0xBA5Eull);
  // Half an output frame of slack: a recording of exactly the output's length covers it.
  const double need = n / fps - 0.5 / fps;
  std::vector<const BaseStretch*> longEnough;
  for (const auto& s : stretches)
    if (s.seconds() >= need) longEnough.push_back(&s);
  longEnough =
      underUsualLight(head, std::move(longEnough), [](const BaseStretch* s) { return s->frames.front()->sentence; });
  const BaseStretch* cur = nullptr;
  if (!longEnough.empty()) {
    cur = longEnough[static_cast<size_t>(rng.uniform() * longEnough.size()) % longEnough.size()];
  } else {
    cur = &*std::max_element(stretches.begin(), stretches.end(),
                             [](const BaseStretch& a, const BaseStretch& b) { return a.seconds() < b.seconds(); });
  }
  std::vector<int64_t> out;
  out.reserve(static_cast<size_t>(n));
  double start = 0;  // output time at which cur->frames[first] plays
  size_t first = 0, k = 0;
  for (int i = 0; i < n; ++i) {
    const double t = i / fps;
    const double local = cur->frames[first]->time + (t - start);
    while (k + 1 < cur->frames.size() && cur->frames[k + 1]->time <= local + 1e-9) ++k;
    if (local > cur->frames.back()->time + 0.5 / fps) {
      // Join where the head is nearest the pose it leaves: any frame of another stretch that has
      // a second (25 frames) after it, so that the cut is as small as the recordings allow.
      const Pose& p = cur->frames.back()->pose;
      const BaseStretch* next = nullptr;
      size_t at = 0;
      double best = 1e300;
      for (const auto& s : stretches) {
        if (&s == cur || s.frames.size() < 10) continue;
        const size_t last = s.frames.size() > 25 ? s.frames.size() - 25 : 0;
        for (size_t j = 0; j <= last; ++j) {
          const double d = poseStep(s.frames[j]->pose, p);
          if (d < best) best = d, next = &s, at = j;
        }
      }
      if (next)
        cur = next, first = at;
      else
        first = 0;  // only one stretch: play it again
      start = t, k = first;
    }
    out.push_back(cur->frames[k]->id);
  }
  return out;
}

int64_t chooseTextureFrame(const TalkingHead& head, uint64_t seed, const std::string& excludeSentence) {
  std::map<std::string, std::vector<const ModelFrame*>> bySentence;
  for (const auto& f : head.frames())
    if (f.sentence != excludeSentence && (!head.hasBaseFace() || head.hasBaseCrop(f)))
      bySentence[f.sentence].push_back(&f);
  if (bySentence.empty()) return head.textureFrame();
  std::vector<std::string> ids;
  for (const auto& [id, frames] : bySentence) ids.push_back(id);
  ids = underUsualLight(head, std::move(ids), [](const std::string& id) { return id; });
  SplitMix64 rng(seed ^ 0x7E47ull);
  const std::string& pick = ids[static_cast<size_t>(rng.uniform() * ids.size()) % ids.size()];
  int64_t best = -1;
  double bestScore = 1e300;
  for (const ModelFrame* f : bySentence.at(pick))
    if (const double score = textureScore(*f, head.restPose(), head.usualEyeOpeningMm()); score < bestScore)
      bestScore = score, best = f->id;
  return best >= 0 ? best : head.textureFrame();
}

}  // namespace thead::core
