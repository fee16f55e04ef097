#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "BuildStages.h"
#include "FrameBlocks.h"
#include "SampleBlocks.h"
#include "Sqlite.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/database/ModelDatabase.h"
#include "thead/media/Audio.h"
#include "thead/samples/AlphaMask.h"
#include "thead/speech/Markup.h"

namespace thead::core::build {

namespace fs = std::filesystem;

namespace {

/// For each frame, whether its head angles jump more than limitDeg from the median of its
/// neighbours (five on each side).
std::vector<char> poseOutliers(const std::vector<ExtractedFrame>& frames, double limitDeg) {
  std::vector<char> out(frames.size(), 0);
  if (limitDeg <= 0) return out;
  const int n = static_cast<int>(frames.size());
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < 3 && !out[i]; ++a) {
      std::vector<double> v;
      for (int k = std::max(0, i - 5); k <= std::min(n - 1, i + 5); ++k)
        if (k != i) v.push_back(frames[k].pose[a]);
      if (v.size() < 4) continue;
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      if (std::abs(frames[i].pose[a] - v[v.size() / 2]) > limitDeg) out[i] = 1;
    }
  }
  return out;
}

}  // namespace

std::vector<FrameAcoustics::Vector> sentenceAcoustics(const Session& session, const Sentence& s,
                                                      const std::vector<double>& times) {
  const AudioBuffer audio = decodeAudio(session.resolve(s.audio.empty() ? s.video : s.audio));
  const double offset = session.avOffsetOf(s).count();
  std::vector<double> at;
  for (double t : times) at.push_back(t - offset);
  return frameAcoustics(audio, at).frames;
}

std::vector<PcaBasis> fitPca(const std::vector<PartPlan>& plans,
                             const std::vector<std::pair<const Item*, Extracted>>& all,
                             const BuildModelOptions& options) {
  std::vector<PcaBasis> bases(plans.size());
  for (size_t k = 0; k < plans.size(); ++k) {
    if (!plans[k].normalized) continue;
    std::vector<std::vector<float>> data;
    for (const auto& [it, e] : all)
      for (const auto& s : e.parts[k]) data.push_back(s.pcaInput);
    if (data.size() >= 2)
      bases[k] = PcaBasis::fit(data, plans[k].gridW, plans[k].gridH, options.keepVariance, options.maxComponents);
  }

  return bases;
}

namespace {

/// The sample archives being written (MODEL/parts/P.samples) and what the catalog records of
/// them: where each next sample goes, its ordinal, the last key sample's ordinal, the PSNR sums.
struct Archives {
  std::vector<std::ofstream> files;
  std::vector<int64_t> offsets, ordinals, keys;
  std::vector<double> psnrSum, psnrMin;

  Archives(const BuildModelInputs& in, const std::vector<PartPlan>& plans)
      : files(plans.size()),
        offsets(plans.size()),
        ordinals(plans.size(), 0),
        keys(plans.size(), 0),
        psnrSum(plans.size(), 0),
        psnrMin(plans.size(), 99) {
    for (size_t k = 0; k < plans.size(); ++k) {
      files[k].open(in.model / "parts" / (plans[k].name + ".samples"), std::ios::binary | std::ios::trunc);
      const PartPlan& p = plans[k];
      char header[32] = "THEADSMP";
      uint32_t fields[4] = {1, static_cast<uint32_t>(p.normalized ? p.normalizer->view().width : p.width),
                            static_cast<uint32_t>(p.normalized ? p.normalizer->view().height : p.height),
                            p.codec.chroma444 ? 1u : 0u};
      std::memcpy(header + 8, fields, sizeof fields);
      files[k].write(header, sizeof header);
      offsets[k] = sizeof header;
    }
  }
};

/// The statements that write a sentence's rows, prepared once.
struct FrameRows {
  explicit FrameRows(sql::Database& db)
      : expression(
            db.prepare("INSERT OR REPLACE INTO expressions(part, name, sentence, duration_s) VALUES (?, ?, ?, ?)")),
        segment(db.prepare("INSERT INTO segments(sentence, idx, phoneme, begin_us, end_us) VALUES (?, ?, ?, ?, ?)")),
        discard(db.prepare("INSERT INTO discards(id, reason) VALUES (?, ?)")) {
    auto q = db.prepare("SELECT COALESCE(MAX(last_id), 0) FROM frame_blocks");
    q.step();
    nextId = q.integer(0) + 1;
  }
  sql::Statement expression, segment, discard;
  int64_t nextId = 1;  ///< the next frame's id
};

/// The catalog's meta table: version, viseme level, session, creation time, camera.
void writeMeta(sql::Database& db, const BuildModelInputs& in, const BuildModelOptions& options) {
  auto meta = db.prepare("INSERT INTO meta(key, value) VALUES (?, ?)");
  meta.bind(1, "version").bind(2, std::to_string(ModelDatabase::kVersion)).run();
  meta.bind(1, "viseme_level").bind(2, std::to_string(options.visemeLevel)).run();
  meta.bind(1, "session").bind(2, fs::absolute(in.session.root()).string()).run();
  meta.bind(1, "created").bind(2, utcNow()).run();
  meta.bind(1, "resampling").bind(2, resamplingName(options.resampling)).run();
  meta.bind(1, "camera")
      .bind(2, nlohmann::json{{"fx", in.camera.fx},
                              {"fy", in.camera.fy},
                              {"cx", in.camera.cx},
                              {"cy", in.camera.cy},
                              {"width", in.camera.width},
                              {"height", in.camera.height}}
                   .dump())
      .run();
}

/// One row per session sentence, with the frames of it the model uses.
void writeSentenceRows(sql::Database& db, const BuildModelInputs& in,
                       const std::vector<std::pair<const Item*, Extracted>>& all) {
  auto insSentence =
      db.prepare("INSERT INTO sentences(id, ord, transcript, frames, fps, used) VALUES (?, ?, ?, ?, ?, ?)");
  int order = 0;
  for (const auto& s : in.session.sentences()) {
    auto found = std::find_if(all.begin(), all.end(), [&](const auto& a) { return a.first->sentence == &s; });
    insSentence.bind(1, s.id).bind(2, order++).bind(3, s.transcript).bind(4, s.frames);
    insSentence.bind(5, s.fps())
        .bind(6, found == all.end() ? 0 : static_cast<int64_t>(found->second.frames.size()))
        .run();
  }
}

/// A sentence's segments, expression, frames (pose outliers discarded), sound and samples (into
/// the archives), then its frames relabelled.
void writeSentenceFrames(sql::Database& db, FrameRows& rows, Archives& ar, const BuildModelInputs& in,
                         const std::vector<PartPlan>& plans, const std::vector<PcaBasis>& bases, const Item& it,
                         const Extracted& e, const BuildModelOptions& options, BuildModelReport& report) {
  const std::string& id = it.sentence->id;
  for (size_t i = 0; i < e.segments.size(); ++i)
    rows.segment.bind(1, id)
        .bind(2, static_cast<int64_t>(i))
        .bind(3, phonemeName(e.segments[i].phoneme))
        .bind(4, catalog::segmentMicros(e.segments[i].range.begin.count()))
        .bind(5, catalog::segmentMicros(e.segments[i].range.end.count()))
        .run();
  const std::vector<char> outliers = poseOutliers(e.frames, options.poseOutlierDeg);
  // A sentence recorded as an expression (§3.4.6): an expression segment, its frames kept out
  // of the speech tables (discarded with the reason), played by the player at Expr markers.
  const std::optional<ExpressionMarker> expression = expressionSentence(it.sentence->transcript);
  if (expression) {
    rows.expression.bind(1, expression->part)
        .bind(2, expression->name)
        .bind(3, id)
        .bind(4, expression->duration.count())
        .run();
    ++report.expressions;
  }
  const std::string expressionReason =
      expression ? "expression " + expression->name + " (" + expression->part + ")" : "";
  std::vector<FrameAcoustics::Vector> sound;
  try {
    std::vector<double> times;
    for (const auto& f : e.frames) times.push_back(f.time);
    sound = sentenceAcoustics(in.session, *it.sentence, times);
  } catch (const Error&) {
    ++report.withoutAcoustics;  // the samples are still good; only the acoustic target misses them
  }
  std::vector<std::vector<catalog::SampleRow>> blocks(plans.size());  // the sentence's samples of each part
  std::vector<int64_t> soundIds;
  std::vector<std::vector<float>> soundRows;
  std::vector<catalog::FrameRow> frameRows;
  for (size_t i = 0; i < e.frames.size(); ++i) {
    const ExtractedFrame& f = e.frames[i];
    catalog::FrameRow fr;
    fr.id = rows.nextId++, fr.frame = f.frame, fr.time = f.time;
    for (int c = 0; c < 6; ++c) fr.values[c] = f.pose[c];
    fr.values[catalog::kMouthWidth] = f.widthMm, fr.values[catalog::kUpperLip] = f.upperMm;
    fr.values[catalog::kLowerLip] = f.lowerMm, fr.values[catalog::kOpening] = f.openingMm;
    fr.values[catalog::kEyeHeight] = f.eyeMm, fr.values[catalog::kConfidence] = f.confidence;
    if (outliers[i] || expression)
      rows.discard.bind(1, fr.id).bind(2, expression ? expressionReason : "pose outlier (found by build-db)").run();
    frameRows.push_back(fr);
    report.poseOutliers += outliers[i];
    const int64_t frameId = fr.id;
    if (i < sound.size()) soundIds.push_back(frameId), soundRows.emplace_back(sound[i].begin(), sound[i].end());
    for (size_t k = 0; k < plans.size(); ++k) {
      // A sentence beyond the base-face minutes has no crops (extracted by an earlier run with
      // another budget: they are left out).
      if (i >= e.parts[k].size() || (!plans[k].normalized && !it.baseCrops)) continue;
      const ExtractedSample& s = e.parts[k][i];
      if (s.key || i == 0) ar.keys[k] = ar.ordinals[k];
      ar.files[k].write(reinterpret_cast<const char*>(s.bytes.data()), static_cast<std::streamsize>(s.bytes.size()));
      catalog::SampleRow r;
      r.frameId = frameId, r.ordinal = ar.ordinals[k], r.keyOrdinal = ar.keys[k], r.offset = ar.offsets[k];
      r.size = static_cast<int64_t>(s.bytes.size()), r.psnr = s.psnr, r.cropX = s.cropX, r.cropY = s.cropY;
      if (bases[k].size()) r.pca = bases[k].project(s.pcaInput);
      blocks[k].push_back(std::move(r));
      ar.offsets[k] += static_cast<int64_t>(s.bytes.size());
      ++ar.ordinals[k];
      ar.psnrSum[k] += s.psnr;
      ar.psnrMin[k] = std::min<double>(ar.psnrMin[k], s.psnr);
    }
  }
  for (size_t k = 0; k < plans.size(); ++k)
    if (!blocks[k].empty()) catalog::writeSampleBlock(db, plans[k].name, id, blocks[k], !plans[k].normalized);
  catalog::writeAcousticBlock(db, id, soundIds, soundRows);
  catalog::writeFrameBlock(db, id, frameRows);
  catalog::relabelSentence(db, id);
  report.frames += static_cast<int64_t>(e.frames.size());
}

/// The parts' rows, PCA, eigen-image sheets and masks; returns the manifest's "parts" array.
nlohmann::ordered_json writePartRows(sql::Database& db, Archives& ar, const BuildModelInputs& in,
                                     const std::vector<PartPlan>& plans, const std::vector<PcaBasis>& bases,
                                     BuildModelReport& report) {
  auto insPart = db.prepare(
      "INSERT INTO parts(name, normalized, width, height, px_per_mm, origin_x, origin_y, offset_x, offset_y, "
      "chroma444, archive, samples, "
      "bytes, pca_components, pca_variance, mean_psnr, min_psnr, codec) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, "
      "?, ?, ?, ?, ?)");
  auto insPca = db.prepare(
      "INSERT INTO pca(part, grid_w, grid_h, mean, components, eigenvalues, total_variance) VALUES (?, ?, ?, ?, ?, ?, "
      "?)");
  nlohmann::ordered_json partsJson = nlohmann::ordered_json::array();
  for (size_t k = 0; k < plans.size(); ++k) {
    ar.files[k].close();
    if (!ar.files[k])
      throw IoError("cannot write the sample archive",
                    ErrorContext::inFile(in.model / "parts" / (plans[k].name + ".samples")));
    const PartPlan& p = plans[k];
    PartView v = p.normalized ? p.normalizer->view() : PartView{p.name, p.width, p.height, 1.0, {}, {}};
    const int64_t bytes = ar.offsets[k] - 32;
    insPart.bind(1, p.name).bind(2, p.normalized ? 1 : 0).bind(3, v.width).bind(4, v.height).bind(5, v.pxPerMm);
    insPart.bind(6, v.originMm.x)
        .bind(7, v.originMm.y)
        .bind(8, v.offsetMm.x)
        .bind(9, v.offsetMm.y)
        .bind(10, p.codec.chroma444 ? 1 : 0);
    insPart.bind(11, "parts/" + p.name + ".samples").bind(12, ar.ordinals[k]).bind(13, bytes).bind(14, bases[k].size());
    insPart.bind(15, bases[k].explained(bases[k].size()))
        .bind(16, ar.ordinals[k] ? ar.psnrSum[k] / ar.ordinals[k] : 0.0)
        .bind(17, ar.psnrMin[k]);
    insPart.bind(18, sampleCodecName(p.codec.kind)).run();
    if (bases[k].size()) {
      std::vector<float> comps;
      for (const auto& c : bases[k].components) comps.insert(comps.end(), c.begin(), c.end());
      std::vector<float> ev(bases[k].eigenvalues.begin(), bases[k].eigenvalues.end());
      insPca.bind(1, p.name)
          .bind(2, p.gridW)
          .bind(3, p.gridH)
          .bindBlob(4, bases[k].mean.data(), bases[k].mean.size() * sizeof(float));
      insPca.bindBlob(5, comps.data(), comps.size() * sizeof(float)).bindBlob(6, ev.data(), ev.size() * sizeof(float));
      insPca.bind(7, bases[k].totalVariance).run();
      cv::imwrite((in.model / ("eigen-" + p.name + ".png")).string(),
                  eigenImageSheet(bases[k], 12, std::max(2, 120 / p.gridW)));
    }
    if (p.normalized) {
      cv::imwrite((in.model / "masks" / (p.name + ".png")).string(), alphaMask8(p.alpha));
      if (const PartContours* pc = in.contours.find(p.name)) {
        auto poly = [](const std::vector<glm::dvec2>& v) {
          nlohmann::json a = nlohmann::json::array();
          for (const auto& q : v) a.push_back({q.x, q.y});
          return a.dump();
        };
        auto im = db.prepare("INSERT INTO masks(part, inner_contour, outer_contour, png) VALUES (?, ?, ?, ?)");
        im.bind(1, p.name).bind(2, poly(pc->inner)).bind(3, poly(pc->outer)).bind(4, "masks/" + p.name + ".png").run();
      }
    }
    report.samples += ar.ordinals[k];
    partsJson.push_back({{"name", p.name},
                         {"kind", p.normalized ? "normalized" : "recorded base face"},
                         {"width", v.width},
                         {"height", v.height},
                         {"px_per_mm", v.pxPerMm},
                         {"samples", ar.ordinals[k]},
                         {"bytes", bytes},
                         {"archive", "parts/" + p.name + ".samples"},
                         {"codec", sampleCodecName(p.codec.kind)},
                         {"crf", p.codec.crf},
                         {"key_interval", p.codec.keyIntervalFor(v.width, v.height)},
                         {"chroma", p.codec.chroma444 ? "4:4:4" : "4:2:0"},
                         {"pca_components", bases[k].size()}});
    if (p.normalized) partsJson.back()["resampling"] = resamplingName(p.resampling);
  }
  return partsJson;
}

}  // namespace

nlohmann::ordered_json writeCatalog(const BuildModelInputs& in, const std::vector<PartPlan>& plans,
                                    const std::vector<PcaBasis>& bases,
                                    const std::vector<std::pair<const Item*, Extracted>>& all,
                                    const BuildModelOptions& options, BuildModelReport& report,
                                    ProgressSink& progress) {
  fs::remove(in.model / ModelDatabase::kManifestName);
  for (const char* suffix : {"", "-wal", "-shm"})
    fs::remove(in.model / (std::string(ModelDatabase::kCatalogName) + suffix));
  sql::Database db(in.model / ModelDatabase::kCatalogName, true);
  sql::Transaction tx(db);
  db.exec(catalog::kSchema);
  db.exec(catalog::kFrameTables);
  writeMeta(db, in, options);
  writeSentenceRows(db, in, all);
  Archives archives(in, plans);
  FrameRows rows(db);
  for (const auto& [it, e] : all) writeSentenceFrames(db, rows, archives, in, plans, bases, *it, e, options, report);
  nlohmann::ordered_json parts = writePartRows(db, archives, in, plans, bases, report);
  progress.report(0.95, "feature weights and viseme distances");
  catalog::recomputeDerived(db);
  tx.commit();
  db.exec("VACUUM");  // (packed, as thead db upgrade leaves a catalog: its text-keyed indexes fill in no order)
  writeMaskContours(in.contours, in.model / "masks" / MaskContours::kFileName);
  return parts;
}

void writeManifest(const BuildModelInputs& in, const nlohmann::ordered_json& parts, size_t sentences,
                   const BuildModelOptions& options, const BuildModelReport& report) {
  nlohmann::ordered_json manifest;
  manifest["format"] = "thead-model";
  manifest["version"] = ModelDatabase::kVersion;
  manifest["created"] = utcNow();
  manifest["session"] = in.session.name();
  manifest["sentences"] = static_cast<int>(sentences);
  manifest["frames"] = report.frames;
  manifest["catalog"] = ModelDatabase::kCatalogName;
  manifest["viseme_level"] = options.visemeLevel;
  manifest["parts"] = parts;
  writeTextFile(in.model / ModelDatabase::kManifestName, manifest.dump(2) + "\n");
}

void writeBaseLight(const fs::path& model) {
  nlohmann::json light = nlohmann::json::object();
  {
    const ModelDatabase db = ModelDatabase::open(model);
    const std::vector<ModelPart>& modelParts = db.parts();
    if (std::none_of(modelParts.begin(), modelParts.end(), [](const ModelPart& p) { return p.name == parts::kBase; }))
      return;
    std::string last;
    for (const ModelFrame& f : db.frames()) {
      if (f.discarded || f.sentence == last) continue;
      const std::optional<cv::Mat> crop = db.sample(parts::kBase, f.id);
      if (!crop || crop->cols < 4 || crop->rows < 4) continue;
      last = f.sentence;
      // The inner half, where the face is (the crop's sides hold hair, backdrop, shoulders).
      const cv::Scalar m = cv::mean((*crop)(cv::Rect(crop->cols / 4, crop->rows / 4, crop->cols / 2, crop->rows / 2)));
      light[f.sentence] = {std::round(m[0] * 100) / 100, std::round(m[1] * 100) / 100, std::round(m[2] * 100) / 100};
    }
  }
  if (light.empty()) return;
  sql::Database db(model / ModelDatabase::kCatalogName, true);
  db.prepare("INSERT OR REPLACE INTO meta(key, value) VALUES ('base_light', ?)").bind(1, light.dump()).run();
}

}  // namespace thead::core::build
