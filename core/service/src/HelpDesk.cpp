// The help-desk agent's parameter stream: written by the server, read and checked by the client,
// and the client's HTTP request (Boost.Beast).
#include "thead/service/HelpDesk.h"

#include <chrono>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>
#include <unistd.h>

#include "Base64.h"
#include "HttpFetch.h"
#include "ServiceUtil.h"
#include "thead/base/Error.h"

namespace thead::core {

namespace fs = std::filesystem;

namespace {

using service_util::readWhole;

nlohmann::json deltas(const std::vector<PlayerFrame>& frames, int64_t PlayerFrame::*column) {
  nlohmann::json out = nlohmann::json::array();
  int64_t previous = 0;
  for (const auto& f : frames) {
    out.push_back(f.*column - previous);
    previous = f.*column;
  }
  return out;
}

std::vector<int64_t> undelta(const nlohmann::json& column, size_t n, const char* name) {
  if (!column.is_array() || column.size() != n)
    throw DataError(std::string("a params reply whose \"") + name + "\" does not hold one number a frame");
  std::vector<int64_t> out;
  int64_t v = 0;
  for (const auto& d : column) {
    if (!d.is_number_integer())
      throw DataError(std::string("a params reply whose \"") + name + "\" holds a non-integer");
    v += d.get<int64_t>();
    out.push_back(v);
  }
  return out;
}

}  // namespace

std::string modelFingerprint(const fs::path& modelDir) {
  return service_util::fnv64Hex(readWhole(modelDir / "model.json"));
}

std::string animationParamsJson(const AnimationPlan& plan, const std::string& fingerprint,
                                const std::string& opusBase64) {
  nlohmann::json blends = nlohmann::json::array();
  for (size_t i = 0; i < plan.frames.size(); ++i)
    if (plan.frames[i].mouthBlend >= 0)
      blends.push_back({i, plan.frames[i].mouthBlend, std::lround(plan.frames[i].blend * 1000)});
  return nlohmann::json{
      {"format", "thead-params"},
      {"version", 1},
      {"fingerprint", fingerprint},
      {"fps", plan.fps},
      {"frames", plan.frames.size()},
      {"mouth", deltas(plan.frames, &PlayerFrame::mouth)},
      {"eyes", deltas(plan.frames, &PlayerFrame::eyes)},
      {"base", deltas(plan.frames, &PlayerFrame::base)},
      {"blends", blends},
      {"audio", {{"codec", "opus"}, {"container", "ogg"}, {"encoding", "base64"}, {"data", opusBase64}}}}
      .dump();
}

namespace {
RemoteAnimation readAnimationParams(std::string_view text);
}  // namespace

RemoteAnimation parseAnimationParams(std::string_view text) {
  try {
    return readAnimationParams(text);
  } catch (const nlohmann::json::exception& e) {  // a field missing or of another type
    throw DataError(std::string("malformed animation parameters: ") + e.what());
  }
}

namespace {

RemoteAnimation readAnimationParams(std::string_view text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("format", "") != "thead-params")
    throw DataError("the server's reply is not animation parameters (\"thead-params\")");
  if (j.value("version", 0) != 1) throw DataError("animation parameters of another version than 1");
  RemoteAnimation a;
  a.replyBytes = text.size();
  a.fingerprint = j.value("fingerprint", "");
  a.fps = j.value("fps", 0.0);
  if (!(a.fps > 0 && a.fps <= 240)) throw DataError("animation parameters without a frame rate (fps)");
  const auto& n = j.at("frames");
  if (!n.is_number_unsigned() || n.get<size_t>() > 10'000'000)
    throw DataError("animation parameters with a bad frame count");
  const size_t frames = n.get<size_t>();
  const auto mouth = undelta(j.at("mouth"), frames, "mouth"), eyes = undelta(j.at("eyes"), frames, "eyes"),
             base = undelta(j.at("base"), frames, "base");
  a.frames.resize(frames);
  for (size_t i = 0; i < frames; ++i) {
    a.frames[i].mouth = mouth[i];
    a.frames[i].eyes = eyes[i];
    a.frames[i].base = base[i];
  }
  for (const auto& b : j.at("blends")) {
    if (!b.is_array() || b.size() != 3 || !b[0].is_number_unsigned() || b[0].get<size_t>() >= frames ||
        !b[1].is_number_integer() || !b[2].is_number_integer())
      throw DataError("animation parameters with a bad blend [frame, sample, weight]");
    PlayerFrame& f = a.frames[b[0].get<size_t>()];
    f.mouthBlend = b[1].get<int64_t>();
    f.blend = static_cast<float>(std::clamp<int64_t>(b[2].get<int64_t>(), 0, 1000)) / 1000.0f;
  }
  const auto& audio = j.at("audio");
  if (audio.value("codec", "") != "opus" || audio.value("encoding", "") != "base64")
    throw DataError("animation parameters whose audio is not base64 Opus");
  const std::string opus = base64Decode(audio.at("data").get<std::string>());
  a.audioBytes = opus.size();
  const fs::path tmp = fs::temp_directory_path() / ("thead-params-" + std::to_string(::getpid()) + "-" +
                                                    std::to_string(reinterpret_cast<uintptr_t>(&a)) + ".ogg");
  {
    std::ofstream out(tmp, std::ios::binary);
    out.write(opus.data(), static_cast<std::streamsize>(opus.size()));
  }
  try {
    a.audio = decodeAudio(tmp);
  } catch (...) {
    fs::remove(tmp);
    throw;
  }
  fs::remove(tmp);
  return a;
}

}  // namespace

void checkAnimationAgainst(const RemoteAnimation& animation, const TalkingHead& head) {
  const std::string mine = modelFingerprint(head.database().dir());
  if (animation.fingerprint != mine)
    throw DataError("the server animates another model (fingerprint " + animation.fingerprint + ", this one " + mine +
                    "): open the model the server serves, copied from it");
  std::set<int64_t> ids;
  for (const auto& f : head.frames()) ids.insert(f.id);
  for (const auto& e : head.expressions())
    for (const auto& f : e.frames) ids.insert(f.id);
  auto known = [&](int64_t id) { return id == -1 || ids.count(id) > 0; };
  for (size_t i = 0; i < animation.frames.size(); ++i) {
    const PlayerFrame& f = animation.frames[i];
    if (!known(f.mouth) || !known(f.mouthBlend) || !known(f.eyes) || !known(f.base) || f.mouth < 0 || f.base < 0)
      throw DataError("frame " + std::to_string(i) + " of the animation names a sample this model does not have");
  }
}

HttpReply postSynth(const RemoteRequest& request) {
  if (request.url.rfind("http://", 0) != 0) throw DataError("--connect takes http://HOST:PORT, not " + request.url);
  HttpUrl url = parseHttpUrl(request.url);
  url.target = "/v1/synth";
  std::map<std::string, std::string> headers{{"Content-Type", "application/json"}};
  if (!request.token.empty()) headers["Authorization"] = "Bearer " + request.token;
  const std::string body = nlohmann::json{
      {"text", request.text},
      {"voice", request.voice},
      {"seed", request.seed},
      {"format",
       request.format}}.dump();
  const HttpExchange r =
      httpExchange(url, "POST", body, headers, 512u << 20, "cannot reach the server at " + request.url);
  return {r.status, r.contentType, r.body, r.seconds};
}

RemoteAnimation fetchRemoteAnimation(const RemoteRequest& request) {
  RemoteRequest r = request;
  r.format = "params";
  const HttpReply reply = postSynth(r);
  if (reply.status != 200) {
    std::string message = "the server answered " + std::to_string(reply.status);
    const auto j = nlohmann::json::parse(reply.body, nullptr, false);
    if (j.is_object() && j.contains("error") && j["error"].is_object() && j["error"].contains("message") &&
        j["error"]["message"].is_string())
      message += ": " + j["error"]["message"].get<std::string>();
    throw DataError(message);
  }
  RemoteAnimation a = parseAnimationParams(reply.body);
  a.replySeconds = reply.seconds;
  return a;
}

}  // namespace thead::core
