#include "FfmpegUtil.h"

#include "thead/base/Error.h"

namespace thead::core::ff {

std::string errorText(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

void OutputFormatCloser::operator()(AVFormatContext* c) const {
  if (!c) return;
  if (c->pb && !(c->oformat->flags & AVFMT_NOFILE)) avio_closep(&c->pb);
  avformat_free_context(c);
}

FormatPtr openInput(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw IoError("file not found", ErrorContext::inFile(path));
  if (std::filesystem::is_directory(path)) throw DataError("is a folder, not a media file", ErrorContext::inFile(path));
  av_log_set_level(AV_LOG_FATAL);
  AVFormatContext* raw = nullptr;
  int rc = avformat_open_input(&raw, path.c_str(), nullptr, nullptr);
  if (rc < 0) throw DataError("not a media file FFmpeg can read (" + errorText(rc) + ")", ErrorContext::inFile(path));
  FormatPtr fmt(raw);
  rc = avformat_find_stream_info(fmt.get(), nullptr);
  if (rc < 0)
    throw DataError("cannot read the streams of this file (" + errorText(rc) + ")", ErrorContext::inFile(path));
  return fmt;
}

CodecPtr openDecoder(const AVStream* stream, const std::filesystem::path& path, int threads) {
  const AVCodec* codec = avcodec_find_decoder(stream->codecpar->codec_id);
  if (!codec)
    throw DataError(std::string("no decoder for codec ") + avcodec_get_name(stream->codecpar->codec_id),
                    ErrorContext::inFile(path));
  CodecPtr ctx(avcodec_alloc_context3(codec));
  avcodec_parameters_to_context(ctx.get(), stream->codecpar);
  ctx->thread_count = threads;
  ctx->pkt_timebase = stream->time_base;
  int rc = avcodec_open2(ctx.get(), codec, nullptr);
  if (rc < 0)
    throw DataError("cannot open the " + std::string(codec->name) + " decoder (" + errorText(rc) + ")",
                    ErrorContext::inFile(path));
  return ctx;
}

bool isEncoderPreset(const std::string& preset) {
  static const char* presets[] = {"ultrafast", "superfast", "veryfast", "faster",  "fast",
                                  "medium",    "slow",      "slower",   "veryslow"};
  for (const char* p : presets)
    if (preset == p) return true;
  return false;
}

}  // namespace thead::core::ff
