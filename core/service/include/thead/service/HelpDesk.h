#pragma once
// The help-desk agent (thesis §3.6.2): the client holds the talent model, the server sends only
// the animation parameters and the speech -- a few kbit/s instead of video. The parameters are
// POST /v1/synth's "params" format: per output frame the mouth sample, the sample blended in with
// its weight, the eye sample and the base frame (model frame ids, delta-coded), and the audio as
// Opus; the client renders them with its own 2.5D renderer.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "thead/media/Audio.h"
#include "thead/player/Synthesize.h"
#include "thead/player/TalkingHead.h"

namespace thead::core {

/// A model build's fingerprint (a hash of its model.json): the same build has the same frame
/// ids wherever it is copied; another build, even of the same session, has not.
std::string modelFingerprint(const std::filesystem::path& modelDir);

/// The "params" reply of a plan: {"format": "thead-params", "version": 1, "fingerprint", "fps",
/// "frames", "mouth", "eyes", "base" (each delta-coded: a frame's id minus the one before), "blends"
/// ([frame, sample, weight in thousandths] where a junction blends), "audio": {"codec": "opus",
/// "container": "ogg", "encoding": "base64", "data"}}.
std::string animationParamsJson(const AnimationPlan& plan, const std::string& fingerprint,
                                const std::string& opusBase64);

/// What a client got from the server.
struct RemoteAnimation {
  double fps = 30;
  std::vector<PlayerFrame> frames;
  AudioBuffer audio;  ///< decoded, 16 kHz mono
  std::string fingerprint;
  size_t replyBytes = 0;    ///< the whole reply body
  size_t audioBytes = 0;    ///< of it, the Opus file (before base64)
  double replySeconds = 0;  ///< from sending the request to the last byte of the reply
};

/// Reads a "params" reply. Throws DataError for a reply that is not one, or whose columns disagree.
RemoteAnimation parseAnimationParams(std::string_view json);

/// Throws DataError naming the first frame whose samples or base frame the model does not have, or
/// when the fingerprint is another model's (what to do: use the model the server serves).
void checkAnimationAgainst(const RemoteAnimation& animation, const TalkingHead& head);

struct RemoteRequest {
  std::string url;    ///< the server: http://HOST:PORT
  std::string token;  ///< bearer token, if the server asks for one
  std::string text;
  std::string voice = "kal16";
  uint64_t seed = 1;
  std::string format = "params";  ///< or mp4 (to compare the bandwidth)
};

struct HttpReply {
  int status = 0;
  std::string contentType, body;
  double seconds = 0;  ///< request sent to last byte
};

/// POST URL/v1/synth. Throws IoError when the server cannot be reached, DataError for a URL that
/// is not http://HOST[:PORT].
HttpReply postSynth(const RemoteRequest& request);

/// postSynth in the params format, read. Throws DataError with the server's message for an error reply.
RemoteAnimation fetchRemoteAnimation(const RemoteRequest& request);

}  // namespace thead::core
