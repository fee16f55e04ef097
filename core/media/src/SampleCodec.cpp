#include "thead/media/SampleCodec.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/imgproc.hpp>

#include "FfmpegUtil.h"
#include "thead/base/Error.h"

extern "C" {
#include <libavutil/opt.h>
}

namespace thead::core {

std::string_view sampleCodecName(SampleCodecKind k) { return k == SampleCodecKind::H264 ? "h264" : "hevc"; }

SampleCodecKind parseSampleCodec(std::string_view name) {
  if (name == "h264") return SampleCodecKind::H264;
  if (name == "hevc" || name == "h265") return SampleCodecKind::Hevc;
  throw DataError("unknown sample codec \"" + std::string(name) + "\" (h264 or hevc)");
}

bool SampleCodecOptions::isValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (crf < 0 || crf > 51) return bad("crf must be between 0 and 51");
  if (keyInterval < 0) return bad("the key interval must be 0 (automatic) or more");
  if (ff::isEncoderPreset(preset)) return true;
  return bad("unknown x264/x265 preset \"" + preset + "\"");
}

int SampleCodecOptions::keyIntervalFor(int width, int height) const {
  if (keyInterval > 0) return keyInterval;
  // Measured: about 5 ns a pixel for an inter sample, three times that for a key (HEVC, 4:4:4).
  const double pixels = std::max(1.0, static_cast<double>(width) * height);
  return std::clamp(static_cast<int>(300000.0 / pixels), 4, 30);
}

namespace {

void toPlanes(const cv::Mat& bgr, AVFrame* f, bool full) {
  if (full) {
    cv::Mat ycc;
    cv::cvtColor(bgr, ycc, cv::COLOR_BGR2YCrCb);
    cv::Mat ch[3];
    cv::split(ycc, ch);
    const int order[3] = {0, 2, 1};  // Y, Cb, Cr planes
    for (int p = 0; p < 3; ++p)
      for (int y = 0; y < bgr.rows; ++y) std::memcpy(f->data[p] + y * f->linesize[p], ch[order[p]].ptr(y), bgr.cols);
  } else {
    cv::Mat i420;
    cv::cvtColor(bgr, i420, cv::COLOR_BGR2YUV_I420);
    const int w = bgr.cols, h = bgr.rows;
    const uint8_t* src = i420.ptr();
    for (int y = 0; y < h; ++y) std::memcpy(f->data[0] + y * f->linesize[0], src + y * w, w);
    src += w * h;
    for (int p = 1; p < 3; ++p) {
      for (int y = 0; y < h / 2; ++y) std::memcpy(f->data[p] + y * f->linesize[p], src + y * (w / 2), w / 2);
      src += (w / 2) * (h / 2);
    }
  }
}

cv::Mat fromPlanes(const AVFrame* f, int w, int h, bool full) {
  cv::Mat bgr;
  if (full) {
    cv::Mat ch[3];
    const int order[3] = {0, 2, 1};
    for (int p = 0; p < 3; ++p) {
      ch[order[p]].create(h, w, CV_8U);
      for (int y = 0; y < h; ++y) std::memcpy(ch[order[p]].ptr(y), f->data[p] + y * f->linesize[p], w);
    }
    cv::Mat ycc;
    cv::merge(ch, 3, ycc);
    cv::cvtColor(ycc, bgr, cv::COLOR_YCrCb2BGR);
  } else {
    cv::Mat i420(h * 3 / 2, w, CV_8U);
    uint8_t* dst = i420.ptr();
    for (int y = 0; y < h; ++y) std::memcpy(dst + y * w, f->data[0] + y * f->linesize[0], w);
    dst += w * h;
    for (int p = 1; p < 3; ++p) {
      for (int y = 0; y < h / 2; ++y) std::memcpy(dst + y * (w / 2), f->data[p] + y * f->linesize[p], w / 2);
      dst += (w / 2) * (h / 2);
    }
    cv::cvtColor(i420, bgr, cv::COLOR_YUV2BGR_I420);
  }
  return bgr;
}

}  // namespace

struct SampleEncoder::Impl {
  std::unique_ptr<AVCodecContext, ff::CodecCloser> ctx;
  std::unique_ptr<AVFrame, ff::FrameFree> frame;
  std::unique_ptr<AVPacket, ff::PacketFree> pkt;
  int w = 0, h = 0;
  bool full = false;
  int64_t pts = 0;
};

SampleEncoder::SampleEncoder(int width, int height, const SampleCodecOptions& o) : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("sample codec: " + why);
  if (width < 2 || height < 2 || width % 2 || height % 2)
    throw DataError("samples must have an even width and height, not " + std::to_string(width) + "x" +
                    std::to_string(height));
  av_log_set_level(AV_LOG_FATAL);
  const bool hevc = o.kind == SampleCodecKind::Hevc;
  const AVCodec* c = avcodec_find_encoder_by_name(hevc ? "libx265" : "libx264");
  if (!c) throw DataError(std::string("no ") + (hevc ? "libx265" : "libx264") + " encoder in this FFmpeg build");
  Impl& m = *impl_;
  m.w = width, m.h = height, m.full = o.chroma444;
  m.ctx.reset(avcodec_alloc_context3(c));
  m.ctx->width = width;
  m.ctx->height = height;
  m.ctx->pix_fmt = o.chroma444 ? AV_PIX_FMT_YUV444P : AV_PIX_FMT_YUV420P;
  m.ctx->color_range = o.chroma444 ? AVCOL_RANGE_JPEG : AVCOL_RANGE_MPEG;
  m.ctx->time_base = AVRational{1, 30};
  const int keyInterval = o.keyIntervalFor(width, height);
  m.ctx->gop_size = keyInterval;
  m.ctx->max_b_frames = 0;
  m.ctx->thread_count = 1;
  av_opt_set(m.ctx->priv_data, "preset", o.preset.c_str(), 0);
  av_opt_set(m.ctx->priv_data, "crf", std::to_string(o.crf).c_str(), 0);
  av_opt_set(m.ctx->priv_data, "forced-idr", "1", 0);
  // No delay (one packet per sample), and rate-distortion tuned for fidelity (PSNR) rather than
  // for psycho-visual sharpness: samples are compared and blended, not watched one by one.
  if (hevc) {
    av_opt_set(m.ctx->priv_data, "tune", "psnr", 0);
    const std::string params =
        "keyint=" + std::to_string(keyInterval) +
        ":min-keyint=1:scenecut=0:bframes=0:rc-lookahead=0:frame-threads=1:pools=none:repeat-headers=1:info=0:hash=0"
        ":log-level=none";
    av_opt_set(m.ctx->priv_data, "x265-params", params.c_str(), 0);
  } else {
    av_opt_set(m.ctx->priv_data, "tune", "psnr,zerolatency", 0);
    av_opt_set(m.ctx->priv_data, "x264-params", "scenecut=0:repeat-headers=1", 0);
  }
  if (int e = avcodec_open2(m.ctx.get(), c, nullptr); e < 0)
    throw DataError("cannot open the sample encoder: " + ff::errorText(e));
  m.frame.reset(av_frame_alloc());
  m.frame->format = m.ctx->pix_fmt;
  m.frame->width = width;
  m.frame->height = height;
  if (av_frame_get_buffer(m.frame.get(), 0) < 0) throw DataError("out of memory for a sample frame");
  m.pkt.reset(av_packet_alloc());
}

SampleEncoder::~SampleEncoder() = default;

EncodedSample SampleEncoder::encode(const cv::Mat& bgr, bool key) {
  Impl& m = *impl_;
  if (bgr.cols != m.w || bgr.rows != m.h || bgr.type() != CV_8UC3)
    throw DataError("a sample of the wrong size or type for its encoder");
  av_frame_make_writable(m.frame.get());
  toPlanes(bgr, m.frame.get(), m.full);
  m.frame->pts = m.pts++;
  m.frame->pict_type = key ? AV_PICTURE_TYPE_I : AV_PICTURE_TYPE_NONE;
  if (int e = avcodec_send_frame(m.ctx.get(), m.frame.get()); e < 0)
    throw DataError("sample encoding failed: " + ff::errorText(e));
  EncodedSample out;
  int e = avcodec_receive_packet(m.ctx.get(), m.pkt.get());
  if (e < 0) throw DataError("the sample encoder held a sample back (" + ff::errorText(e) + ")");
  out.bytes.assign(m.pkt->data, m.pkt->data + m.pkt->size);
  out.key = (m.pkt->flags & AV_PKT_FLAG_KEY) != 0;
  av_packet_unref(m.pkt.get());
  return out;
}

struct SampleDecoder::Impl {
  std::unique_ptr<AVCodecContext, ff::CodecCloser> ctx;
  std::unique_ptr<AVFrame, ff::FrameFree> frame;
  std::unique_ptr<AVPacket, ff::PacketFree> pkt;
  std::vector<uint8_t> buf;
  int w = 0, h = 0;

  cv::Mat feed(std::span<const uint8_t> data, bool wantPicture) {
    buf.resize(data.size() + AV_INPUT_BUFFER_PADDING_SIZE);
    std::memcpy(buf.data(), data.data(), data.size());
    std::memset(buf.data() + data.size(), 0, AV_INPUT_BUFFER_PADDING_SIZE);
    pkt->data = buf.data();
    pkt->size = static_cast<int>(data.size());
    if (int e = avcodec_send_packet(ctx.get(), pkt.get()); e < 0)
      throw DataError("corrupt sample stream: " + ff::errorText(e));
    int e = avcodec_receive_frame(ctx.get(), frame.get());
    if (e < 0) throw DataError("a sample packet gave no picture: " + ff::errorText(e));
    cv::Mat out;
    if (wantPicture) {
      if (frame->width != w || frame->height != h) throw DataError("a sample of an unexpected size in the stream");
      // The stream says how its colour is stored (4:4:4 full range or 4:2:0 video range).
      // (The H.264 decoder reports full-range streams in the old "J" formats.)
      const int f = frame->format;
      const bool is444 = f == AV_PIX_FMT_YUV444P || f == AV_PIX_FMT_YUVJ444P;
      if (!is444 && f != AV_PIX_FMT_YUV420P && f != AV_PIX_FMT_YUVJ420P)
        throw DataError("a sample stream of an unexpected pixel format");
      out = fromPlanes(frame.get(), w, h, is444);
    }
    av_frame_unref(frame.get());
    return out;
  }
};

SampleDecoder::SampleDecoder(int width, int height, SampleCodecKind kind) : impl_(std::make_unique<Impl>()) {
  av_log_set_level(AV_LOG_FATAL);
  const AVCodec* c = avcodec_find_decoder(kind == SampleCodecKind::Hevc ? AV_CODEC_ID_HEVC : AV_CODEC_ID_H264);
  if (!c) throw DataError("no decoder for the sample codec in this FFmpeg build");
  Impl& m = *impl_;
  m.w = width, m.h = height;
  m.ctx.reset(avcodec_alloc_context3(c));
  m.ctx->thread_count = 1;
  m.ctx->flags |= AV_CODEC_FLAG_LOW_DELAY;
  if (int e = avcodec_open2(m.ctx.get(), c, nullptr); e < 0)
    throw DataError("cannot open the sample decoder: " + ff::errorText(e));
  m.frame.reset(av_frame_alloc());
  m.pkt.reset(av_packet_alloc());
}

SampleDecoder::~SampleDecoder() = default;

cv::Mat SampleDecoder::decodeRun(std::span<const std::span<const uint8_t>> packets) {
  if (packets.empty()) throw DataError("nothing to decode");
  avcodec_flush_buffers(impl_->ctx.get());
  for (size_t i = 0; i + 1 < packets.size(); ++i) impl_->feed(packets[i], false);
  return impl_->feed(packets.back(), true);
}

cv::Mat SampleDecoder::decodeNext(std::span<const uint8_t> packet) { return impl_->feed(packet, true); }

double psnr(const cv::Mat& a, const cv::Mat& b) {
  CV_Assert(a.size() == b.size() && a.type() == b.type());
  double n = cv::norm(a, b, cv::NORM_L2SQR);
  if (n <= 0) return 99;
  double mse = n / (static_cast<double>(a.total()) * a.channels());
  return 10 * std::log10(255.0 * 255.0 / mse);
}

}  // namespace thead::core
