// thead db masks MODEL [--part P] [--export DIR] [--import FILE] [--contours FILE] [--fit]: the
// model's alpha masks (thesis §2.3.3): what each is, which samples it cuts, and edits saved as
// undoable database edits (thead db undo brings the old mask back).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/core.hpp>

#include "Commands.h"
#include "thead/base/Error.h"
#include "thead/database/ModelDatabase.h"
#include "thead/database/ModelMasks.h"
#include "thead/media/ImageFiles.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/player/MaskPreview.h"
#include "thead/samples/AlphaMask.h"

namespace thead::app {

namespace fs = std::filesystem;

namespace {

constexpr int kSeamSamples = 20;  // --fit: samples the seam is averaged over

struct MaskArgs {
  std::string model, part, exportDir, importFile, contoursFile, format = "png";
  int samples = 0;
  bool fit = false, dryRun = false, fromLips = false;
  core::MaskFitOptions fitOptions;
};

void printMask(const core::ModelDatabase& db, const core::ModelPart& p, const std::vector<core::ModelFrame>& frames,
               const core::HeadModel& head) {
  const auto m = db.mask(p.name);
  std::printf("%-10s %dx%d px, %.2f px/mm: ", p.name.c_str(), p.view.width, p.view.height, p.view.pxPerMm);
  if (!m)
    std::printf("no mask (opaque)\n");
  else if (m->painted)
    std::printf("painted (%s)\n", m->png.filename().c_str());
  else
    std::printf("contours of %zu and %zu points (%s, %s)\n", m->contours.inner.size(), m->contours.outer.size(),
                m->contours.smooth ? "smooth curves" : "polygons", m->png.filename().c_str());
  const core::MaskCoverage c = core::maskCoverage(frames, db.maskAlpha(p.name), core::PartFeatures(p.view, &head));
  std::printf("           %s\n", c.summary(p.name).c_str());
}

/// --export: each mask as one channel, N samples of each part as RGB + the mask as alpha (the
/// files compositors open), and the contours.
void exportMasks(const core::ModelDatabase& db, const std::vector<const core::ModelPart*>& parts,
                 const std::vector<core::ModelFrame>& frames, const MaskArgs& a) {
  const fs::path dir = a.exportDir;
  const std::string ext = a.format == "tif" ? ".tif" : a.format == "exr" ? ".exr" : ".png";
  fs::create_directories(dir);
  core::MaskContours contours;
  for (const auto* p : parts) {
    const cv::Mat alpha = db.maskAlpha(p->name);
    const fs::path mask = dir / (p->name + "-mask" + ext);
    cv::Mat grey;
    alpha.convertTo(grey, CV_8U, 255.0);
    core::writeImageFile(mask, grey, {}, core::ImageDepth::UInt16);
    std::printf("wrote %s (one channel)\n", mask.c_str());
    // The samples one by one, and on a contact sheet (columns of the square root, the alpha kept).
    const int cols = static_cast<int>(std::ceil(std::sqrt(std::max(1, a.samples))));
    const int rows = (a.samples + cols - 1) / std::max(1, cols);
    cv::Mat sheet(rows * p->view.height, cols * p->view.width, CV_8UC3, cv::Scalar(0, 0, 0));
    cv::Mat sheetAlpha(sheet.size(), CV_32F, cv::Scalar(0));
    for (int i = 0; i < a.samples && !frames.empty(); ++i) {
      const core::ModelFrame& f = frames[(static_cast<size_t>(i) * frames.size()) / a.samples];
      const auto s = db.sample(p->name, f.id);
      if (!s) continue;
      const fs::path out = dir / (p->name + "-" + f.sentence + "-" + std::to_string(f.frame) + ext);
      core::writeImageFile(out, *s, alpha, core::ImageDepth::UInt16);
      std::printf("wrote %s (RGBA)\n", out.c_str());
      const cv::Rect at((i % cols) * p->view.width, (i / cols) * p->view.height, p->view.width, p->view.height);
      s->copyTo(sheet(at));
      alpha.copyTo(sheetAlpha(at));
    }
    if (a.samples > 0) {
      const fs::path out = dir / (p->name + "-sheet" + ext);
      core::writeImageFile(out, sheet, sheetAlpha, core::ImageDepth::UInt16);
      std::printf("wrote %s (%d samples, %dx%d, RGBA)\n", out.c_str(), a.samples, cols, rows);
    }
    if (const auto m = db.mask(p->name); m && !m->painted) contours.parts[p->name] = m->contours;
  }
  if (!contours.parts.empty()) {
    core::writeMaskContours(contours, dir / core::MaskContours::kFileName);
    std::printf("wrote %s\n", (dir / core::MaskContours::kFileName).c_str());
  }
}

/// A painted mask as the part's alpha: the file's alpha channel where it has one, else its first.
cv::Mat paintedAlpha(const fs::path& file) {
  const core::ImageFile img = core::readImageFile(file);
  cv::Mat a;
  cv::extractChannel(img.pixels, a, img.hasAlpha ? img.channels - 1 : 0);
  return a;
}

int runMasks(const MaskArgs& a) {
  core::ModelDatabase db = core::ModelDatabase::open(a.model);
  const core::HeadModel head = mesh::readHeadModel(mesh::modelHeadDir(a.model));  // places the eyes' lids
  const std::vector<core::ModelFrame> frames = db.frames();
  std::vector<const core::ModelPart*> parts;
  for (const auto& p : db.parts())
    if (p.normalized && (a.part.empty() || p.name == a.part)) parts.push_back(&p);
  if (!a.part.empty()) parts = {&core::maskablePart(db, a.part)};
  const int actions = !a.importFile.empty() + !a.contoursFile.empty() + a.fit;
  if (actions > 1) throw core::DataError("one edit at a time: --import, --contours or --fit");
  if (!a.importFile.empty()) {
    if (a.part.empty()) throw core::DataError("--import needs --part (the part the painted mask is for)");
    const core::EditResult r =
        db.importMask(a.part, paintedAlpha(a.importFile), fs::path(a.importFile).filename().string());
    std::printf("%s (history %lld; thead db undo takes it back)\n", r.description.c_str(),
                static_cast<long long>(r.historyId));
  } else if (!a.contoursFile.empty()) {
    const core::MaskContours c = core::readMaskContours(a.contoursFile);
    for (const auto* p : parts)
      if (const core::PartContours* pc = c.find(p->name)) {
        const core::EditResult r = db.setMask(p->name, *pc, "the " + p->name + " mask from " + a.contoursFile);
        std::printf("%s (history %lld)\n", r.description.c_str(), static_cast<long long>(r.historyId));
      }
  } else if (a.fit) {
    const core::ModelPart& p = core::maskablePart(db, a.part.empty() ? "mouth" : a.part);
    const core::PartFeatures features(p.view, &head);
    const core::MaskCoverage before = core::maskCoverage(frames, db.maskAlpha(p.name), features);
    const auto current = db.mask(p.name);
    const bool grow = current && !current->painted && !a.fromLips;
    const core::PartContours fitted =
        core::fitMaskToSamples(frames, features, a.fitOptions, grow ? &current->contours : nullptr);
    const core::MaskCoverage after = core::maskCoverage(frames, core::partAlpha(fitted, p.view), features);
    std::printf("now:    %s\nfitted: %s (%s, inner %zu points, outer %zu)\n", before.summary(p.name).c_str(),
                after.summary(p.name).c_str(), fitted.smooth ? "smooth curves" : "polygons", fitted.inner.size(),
                fitted.outer.size());
    // The seam each mask makes where the 2.5D renderer joins the samples to the face.
    if (const core::TalkingHead th = core::TalkingHead::open(a.model, head); th.hasBaseFace())
      std::printf(
          "seam:   now %.2f, fitted %.2f grey levels a pixel across the soft border (the mean of %d samples "
          "on the first frame)\n",
          core::meanMaskSeam(th, p.name, core::alphaMask8(db.maskAlpha(p.name)), kSeamSamples),
          core::meanMaskSeam(th, p.name, core::alphaMask8(core::partAlpha(fitted, p.view)), kSeamSamples),
          kSeamSamples);
    if (a.dryRun) {
      std::printf("dry run: nothing saved\n");
      return 0;
    }
    const core::EditResult r = db.setMask(p.name, fitted, "the " + p.name + " mask fitted to the samples");
    std::printf("saved: %s (history %lld; thead db undo takes it back)\n", r.description.c_str(),
                static_cast<long long>(r.historyId));
  }
  for (const auto* p : parts) printMask(db, *p, frames, head);
  if (!a.exportDir.empty()) exportMasks(db, parts, frames, a);
  return 0;
}

}  // namespace

void addMasksCommand(CLI::App* db, CommandRun& run) {
  auto a = std::make_shared<MaskArgs>();
  CLI::App* m = db->add_subcommand(
      "masks",
      "The alpha masks of the model's parts (§2.3.3): what each is and how many samples' lips (or lids) it cuts; "
      "import a mask painted elsewhere, set contours from a file, or fit a part's to the samples (each an undoable "
      "edit)");
  m->add_option("MODEL", a->model, "model folder")->required();
  m->add_option("--part", a->part, "only this part (mouth, eye-left, eye-right)");
  m->add_option("--export", a->exportDir,
                "write each mask as one channel (16-bit PNG, TIFF or half-float OpenEXR: --format) and the contours "
                "(masks.json) here");
  m->add_option("--format", a->format, "with --export: png (16-bit, default), tif (16-bit) or exr (half float)")
      ->check(CLI::IsMember({"png", "tif", "exr"}));
  m->add_option("--samples", a->samples,
                "with --export: also this many samples of each part, spread over the model, as RGBA with the mask as "
                "alpha, one by one and on a contact sheet (PART-sheet)")
      ->check(CLI::Range(0, 10000));
  m->add_option("--import", a->importFile,
                "a mask painted in another tool (PNG, TIFF, OpenEXR ...: its alpha channel, else its first; the part's "
                "size, e.g. an exported mask repainted) as the part's alpha; needs --part");
  m->add_option("--contours", a->contoursFile, "contours (masks.json, thead-mask-contours) as the parts' masks");
  m->add_flag("--fit", a->fit,
              "fit the contours of the mouth (or --part) to the samples: the inner one grown to hold every sample's "
              "lips (an eye: lids) with a margin, the outer a ramp further out; a few points on smooth curves");
  m->add_option("--margin", a->fitOptions.marginMm, "with --fit: mm outside the outermost lips (default 1.5)");
  m->add_option("--simplify", a->fitOptions.simplifyMm,
                "with --fit: mm the thinned contours may cut off the grown hull (default 0.3; 0: the outline's "
                "polygons, many points)");
  m->add_option("--ramp", a->fitOptions.rampMm, "with --fit: mm from the inner contour to the outer (default 6)");
  m->add_option("--outliers", a->fitOptions.outlierSds,
                "with --fit: lip points farther than this many robust SDs from their kind's median are taken as "
                "mis-measured and left out (default 0: every lip point inside the view is held)");
  m->add_flag("--from-lips,--from-features", a->fromLips,
              "with --fit: contours around the lips (lids) alone (default: the current contours grown where the "
              "features leave them, keeping the chin or brow they hold)");
  m->add_flag("--dry-run", a->dryRun, "with --fit: report, save nothing");
  m->callback([a, &run] { run = [a] { return runMasks(*a); }; });
}

}  // namespace thead::app
