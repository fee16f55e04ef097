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

AVColorSpace writtenColourSpace(int height) { return height >= 720 ? AVCOL_SPC_BT709 : AVCOL_SPC_SMPTE170M; }

int swsMatrix(AVColorSpace space, int height) {
  switch (space) {
    case AVCOL_SPC_BT709:
      return SWS_CS_ITU709;
    case AVCOL_SPC_FCC:
      return SWS_CS_FCC;
    case AVCOL_SPC_SMPTE240M:
      return SWS_CS_SMPTE240M;
    case AVCOL_SPC_BT2020_NCL:
    case AVCOL_SPC_BT2020_CL:
      return SWS_CS_BT2020;
    case AVCOL_SPC_BT470BG:
    case AVCOL_SPC_SMPTE170M:
      return SWS_CS_ITU601;
    default:
      return writtenColourSpace(height) == AVCOL_SPC_BT709 ? SWS_CS_ITU709 : SWS_CS_ITU601;
  }
}

bool setSwsColour(SwsContext* sws, AVColorSpace space, int height, bool fullRangeYuv, bool yuvIsSource) {
  const int* yuv = sws_getCoefficients(swsMatrix(space, height));
  const int* rgb = sws_getCoefficients(SWS_CS_DEFAULT);  // not used for the RGB side
  const int yuvRange = fullRangeYuv ? 1 : 0;
  return yuvIsSource ? sws_setColorspaceDetails(sws, yuv, yuvRange, rgb, 1, 0, 1 << 16, 1 << 16) >= 0
                     : sws_setColorspaceDetails(sws, rgb, 1, yuv, yuvRange, 0, 1 << 16, 1 << 16) >= 0;
}

}  // namespace thead::core::ff
