#include "thead/session/Import.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/Audio.h"
#include "thead/media/VideoReader.h"

namespace thead::core {
namespace {

namespace fs = std::filesystem;

const char* kStep = "import";

bool isVideo(const fs::path& p) {
  static const std::set<std::string> ext = {".mpg", ".mpeg", ".mp4", ".mkv", ".avi", ".mov", ".ts", ".m2ts", ".vob"};
  return ext.count(toLowerAscii(p.extension().string())) > 0;
}

/// Copies (or hard-links) a file into the session; replaces what is there.
void bring(const fs::path& from, const fs::path& to, bool link) {
  fs::create_directories(to.parent_path());
  std::error_code ec;
  fs::remove(to, ec);
  if (link) {
    fs::create_hard_link(from, to, ec);
    if (!ec) return;
  }
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) throw IoError("cannot copy into the session: " + ec.message(), ErrorContext::inFile(from));
}

std::string wordsOf(const LabelTimeline& tl) {
  std::string out;
  if (const Tier* w = tl.words())
    for (const auto& iv : w->intervals)
      if (!isSilenceLabel(iv.text)) out += (out.empty() ? "" : " ") + iv.text;
  return out;
}

struct Candidate {
  std::string id;
  fs::path video, transcript, wav, align;
};

}  // namespace

bool ImportOptions::isValid(std::string* why) const { return batch.isValid(why); }

ImportReport importRecordings(const fs::path& source, const fs::path& sessionDir, const ImportOptions& options,
                              ProgressSink& progress, const std::function<void(const BatchFailure&)>& onProblem) {
  std::string why;
  if (!options.isValid(&why)) throw DataError(why);
  if (!fs::is_directory(source)) throw IoError("the source is not a folder", ErrorContext::inFile(source));
  ImportReport report;
  auto problem = [&](const std::string& id, const std::string& message) {
    report.leftOut.push_back({id, message});
    if (onProblem) onProblem(report.leftOut.back());
  };

  // 1. Find the recordings and check that each has its pieces.
  std::vector<fs::path> videos;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(source, ec))
    if (e.is_regular_file() && isVideo(e.path())) videos.push_back(e.path());
  if (ec) throw IoError("cannot list the source folder: " + ec.message(), ErrorContext::inFile(source));
  std::sort(videos.begin(), videos.end());
  std::vector<Candidate> candidates;
  std::set<std::string> ids;
  for (const auto& v : videos) {
    ++report.found;
    Candidate c;
    c.id = v.stem().string();
    c.video = v;
    if (!options.batch.only.empty() &&
        std::find(options.batch.only.begin(), options.batch.only.end(), c.id) == options.batch.only.end()) {
      --report.found;  // not asked for
      continue;
    }
    if (!ids.insert(c.id).second) {
      problem(c.id, v.filename().string() + ": another video has the same name; left out");
      continue;
    }
    fs::path stem = v;
    stem.replace_extension();
    if (options.layout == ImportLayout::Grid) {
      c.align = fs::path(stem.string() + ".align");
      if (!fs::exists(c.align)) {
        problem(c.id, v.filename().string() + ": no " + c.align.filename().string() + " beside it; left out");
        continue;
      }
    } else {
      c.transcript = fs::path(stem.string() + ".txt");
      if (!fs::exists(c.transcript)) {
        problem(c.id, v.filename().string() + ": no transcript " + c.transcript.filename().string() + "; left out");
        continue;
      }
      fs::path wav(stem.string() + ".wav");
      if (fs::exists(wav)) c.wav = wav;
    }
    candidates.push_back(std::move(c));
  }

  // 2. Register them in the session (those not there yet) and copy + index in parallel.
  Session session = Session::openOrCreate(
      sessionDir, options.sessionName.empty() ? fs::absolute(sessionDir).filename().string() : options.sessionName);
  std::vector<std::string> scope;
  std::map<std::string, Candidate> byId;
  for (auto& c : candidates) {
    scope.push_back(c.id);
    if (!session.find(c.id)) {
      Sentence s;
      s.id = c.id;
      s.video = fs::path("video") / c.video.filename();
      session.add(std::move(s));
    }
    byId[c.id] = c;
  }
  session.save();

  const fs::path root = session.root();
  const bool link = options.link;
  const ImportLayout layout = options.layout;
  SentenceWork work = [&byId, root, link, layout](Sentence& s) -> StepOutcome {
    const Candidate& c = byId.at(s.id);
    s.video = fs::path("video") / c.video.filename();
    bring(c.video, root / s.video, link);
    // Index the video in place and check it.
    VideoReaderOptions vo;
    auto reader = VideoReader::open(root / s.video, vo);
    const VideoInfo& info = reader->info();
    s.frames = info.frameCount;
    s.frameRate = info.rate.fps.toString();
    s.duration = info.duration.count();
    reader->frame(info.frameCount - 1);  // the last frame decodes
    if (!c.wav.empty()) {
      s.audio = fs::path("audio") / c.wav.filename();
      bring(c.wav, root / s.audio, link);
      AudioBuffer a = readAudioFile(root / s.audio);
      if (a.frameCount() == 0) return StepOutcome::failure(c.wav.filename().string() + ": the WAV holds no sound");
    } else if (!info.hasAudio) {
      return StepOutcome::failure(c.video.filename().string() + ": the video has no sound track and there is no " +
                                  c.id + ".wav");
    }
    if (layout == ImportLayout::Grid) {
      LabelTimeline tl = readLabels(c.align);
      s.transcript = wordsOf(tl);
      s.labels = Session::labelsFile(c.id, c.align.extension().string());
      bring(c.align, root / s.labels, link);
      double labelled = tl.extent.end.count();
      if (labelled > s.duration + 0.2)
        return StepOutcome::failure(c.video.filename().string() + ": the video lasts " + formatSeconds(s.duration) +
                                    " s but its alignment runs to " + formatSeconds(labelled) +
                                    " s (truncated video?)");
    } else {
      s.transcript = std::string(trim(readTextFile(c.transcript).utf8));
    }
    if (trim(s.transcript).empty()) return StepOutcome::failure(c.id + ": the transcript is empty");
    return StepOutcome::success();
  };

  BatchOptions bo = options.batch;
  bo.only = scope;
  report.batch = runBatch(session, kStep, work, bo, progress);

  // 3. Leave out what failed: report it, and take it out of the session.
  for (const auto& f : report.batch.failures) {
    problem(f.id, f.message);
    if (const Sentence* s = session.find(f.id)) {
      for (const auto& p : {s->video, s->audio, s->labels}) {
        if (p.empty()) continue;
        fs::remove(root / p, ec);
        fs::remove(fs::path((root / p).string() + ".thmap"), ec);
      }
    }
    session.remove(f.id);
  }
  session.save();
  report.imported = static_cast<int>(session.sentences().size());
  return report;
}

}  // namespace thead::core
