#include "thead/session/Session.h"

#include <ctime>

#include <nlohmann/json.hpp>

#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"
#include "thead/base/Text.h"

namespace thead::core {
namespace {

using json = nlohmann::json;

std::optional<StepStatus> statusFromName(const std::string& s) {
  if (s == "pending") return StepStatus::Pending;
  if (s == "done") return StepStatus::Done;
  if (s == "failed") return StepStatus::Failed;
  return std::nullopt;
}

}  // namespace

std::string_view stepStatusName(StepStatus s) {
  switch (s) {
    case StepStatus::Pending:
      return "pending";
    case StepStatus::Done:
      return "done";
    case StepStatus::Failed:
      return "failed";
  }
  return "?";
}

std::string utcNow() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

double Sentence::fps() const {
  try {
    const size_t slash = frameRate.find('/');
    const double num = std::stod(frameRate.substr(0, slash));
    const double den = slash == std::string::npos ? 1.0 : std::stod(frameRate.substr(slash + 1));
    return den > 0 ? num / den : 0.0;
  } catch (const std::exception&) {
    return 0.0;
  }
}

const StepState* Sentence::step(const std::string& name) const {
  auto it = steps.find(name);
  return it == steps.end() ? nullptr : &it->second;
}

bool Session::isInside(const std::filesystem::path& relative) {
  if (relative.empty()) return true;
  if (relative.is_absolute() || relative.has_root_name() || relative.has_root_directory()) return false;
  int depth = 0;
  for (const auto& part : relative.lexically_normal()) {
    if (part == "..")
      --depth;
    else if (part != "." && !part.empty())
      ++depth;
    if (depth < 0) return false;
  }
  return true;
}

std::filesystem::path Session::resolve(const std::filesystem::path& relative) const {
  if (!isInside(relative))
    throw DataError("path \"" + relative.string() + "\" is not inside the session (paths must be relative, without ..)",
                    ErrorContext::inFile(manifestPath()));
  return (root_ / relative).lexically_normal();
}

Session Session::create(const std::filesystem::path& dir, const std::string& name) {
  if (std::filesystem::exists(dir / kManifestName))
    throw DataError("a session already exists here", ErrorContext::inFile(dir / kManifestName));
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError("cannot create the session folder: " + ec.message(), ErrorContext::inFile(dir));
  Session s;
  s.root_ = std::filesystem::absolute(dir).lexically_normal();
  s.name_ = name;
  s.created_ = utcNow();
  s.save();
  return s;
}

Session Session::openOrCreate(const std::filesystem::path& dir, const std::string& name) {
  return std::filesystem::exists(dir / kManifestName) ? open(dir) : create(dir, name);
}

Session Session::open(const std::filesystem::path& dir) {
  std::filesystem::path manifest = dir / kManifestName;
  if (!std::filesystem::exists(manifest))
    throw IoError("not a session folder: there is no " + std::string(kManifestName), ErrorContext::inFile(dir));
  std::string text = readTextFile(manifest).utf8;
  auto fail = [&](const std::string& what) -> void {
    throw DataError("session manifest: " + what, ErrorContext::inFile(manifest));
  };
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // a syntax error, or a number out of range (1e999)
    throw DataError(std::string("session manifest is not valid JSON: ") + e.what(), ErrorContext::inFile(manifest));
  }
  try {
    if (!j.is_object() || !jsonFormatIs(j, "thead-session")) fail("not a thead session manifest");
    int version = jsonWholeOr<int>(j, "version", 0);
    if (version > kVersion)
      fail("written by a newer thead (version " + std::to_string(version) + "; this one reads " +
           std::to_string(kVersion) + ")");
    if (version < 1) fail("missing or bad \"version\"");
    Session s;
    s.root_ = std::filesystem::absolute(dir).lexically_normal();
    s.name_ = j.value("name", "");
    s.created_ = j.value("created", "");
    s.calibration_ = j.value("calibration", "");
    if (!isInside(s.calibration_)) fail("calibration path leaves the session");
    s.avOffset_ = Seconds(j.value("av_offset_s", 0.0));
    const std::string speech = j.value("speech", "recorded");
    if (speech != "recorded" && speech != "synthetic")
      fail("\"speech\" must be \"recorded\" or \"synthetic\", not \"" + speech + "\"");
    s.syntheticSpeech_ = speech == "synthetic";
    for (const auto& js : j.value("sentences", json::array())) {
      Sentence st;
      st.id = js.at("id").get<std::string>();
      st.video = js.value("video", "");
      st.audio = js.value("audio", "");
      st.transcript = js.value("transcript", "");
      st.labels = js.value("labels", "");
      st.calibration = js.value("calibration", "");
      st.frames = jsonWholeOr<int64_t>(js, "frames", 0);
      st.frameRate = js.value("frameRate", "");
      st.duration = js.value("duration", 0.0);
      if (js.contains("av_offset_s")) st.avOffset = Seconds(js.at("av_offset_s").get<double>());
      const json steps = js.value("steps", json::object());  // kept alive: items() refers to it
      for (const auto& [step, state] : steps.items()) {
        StepState ss;
        auto status = statusFromName(state.value("status", ""));
        if (!status) fail("sentence \"" + st.id + "\": unknown status of step \"" + step + "\"");
        ss.status = *status;
        ss.message = state.value("message", "");
        ss.time = state.value("time", "");
        st.steps[step] = ss;
      }
      for (const auto* p : {&st.video, &st.audio, &st.labels, &st.calibration})
        if (!isInside(*p)) fail("sentence \"" + st.id + "\": path \"" + p->string() + "\" leaves the session");
      if (s.find(st.id)) fail("two sentences have the id \"" + st.id + "\"");
      s.sentences_.push_back(std::move(st));
    }
    return s;
  } catch (const json::exception& e) {
    fail(std::string("unexpected content: ") + e.what());
  }
  return {};  // not reached
}

const Sentence* Session::find(const std::string& id) const {
  for (const auto& s : sentences_)
    if (s.id == id) return &s;
  return nullptr;
}

Sentence* Session::find(const std::string& id) {
  return const_cast<Sentence*>(static_cast<const Session*>(this)->find(id));
}

void Session::add(Sentence sentence) {
  if (sentence.id.empty()) throw DataError("a sentence needs an id");
  if (find(sentence.id)) throw DataError("the session already has a sentence \"" + sentence.id + "\"");
  for (const auto* p : {&sentence.video, &sentence.audio, &sentence.labels, &sentence.calibration})
    resolve(*p);  // throws for a path outside the session
  sentences_.push_back(std::move(sentence));
}

bool Session::remove(const std::string& id) {
  auto it = std::find_if(sentences_.begin(), sentences_.end(), [&](const Sentence& s) { return s.id == id; });
  if (it == sentences_.end()) return false;
  sentences_.erase(it);
  return true;
}

void Session::setStep(const std::string& id, const std::string& step, StepStatus status, std::string message) {
  Sentence* s = find(id);
  THEAD_ASSERT(s != nullptr, "setStep on an unknown sentence");
  s->steps[step] = StepState{status, std::move(message), utcNow()};
}

void Session::save() const {
  json j;
  j["format"] = "thead-session";
  j["version"] = kVersion;
  j["name"] = name_;
  j["created"] = created_;
  j["calibration"] = calibration_.generic_string();
  if (avOffset_.count() != 0) j["av_offset_s"] = avOffset_.count();
  j["speech"] = syntheticSpeech_ ? "synthetic" : "recorded";
  json list = json::array();
  for (const auto& s : sentences_) {
    json js;
    js["id"] = s.id;
    js["video"] = s.video.generic_string();
    js["audio"] = s.audio.generic_string();
    js["transcript"] = s.transcript;
    js["labels"] = s.labels.generic_string();
    js["calibration"] = s.calibration.generic_string();
    js["frames"] = s.frames;
    js["frameRate"] = s.frameRate;
    js["duration"] = s.duration;
    if (s.avOffset) js["av_offset_s"] = s.avOffset->count();
    json steps = json::object();
    for (const auto& [name, st] : s.steps)
      steps[name] = {{"status", std::string(stepStatusName(st.status))}, {"message", st.message}, {"time", st.time}};
    js["steps"] = steps;
    list.push_back(std::move(js));
  }
  j["sentences"] = list;
  writeTextFile(manifestPath(), j.dump(2) + "\n");
}

}  // namespace thead::core
