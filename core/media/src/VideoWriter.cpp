#include "thead/media/VideoWriter.h"

#include <cstdio>
#include <cstring>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "FfmpegUtil.h"
#include "thead/base/Error.h"

extern "C" {
#include <libavutil/channel_layout.h>
#include <libavutil/opt.h>
}

namespace thead::core {

namespace {
constexpr int kEncoderThreads = 4;  ///< libx264's frame threads, whatever the machine's cores
constexpr int kSwsPadding = 64;     ///< bytes after each source row that swscale may read
}  // namespace

bool VideoWriterOptions::isValid(std::string* why) const {
  auto bad = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (!rate.fps.valid()) return bad("frame rate must be positive");
  if (crf < 0 || crf > 51) return bad("crf must be between 0 and 51");
  if (audioBitrate < 8000) return bad("audioBitrate must be at least 8000 bits per second");
  if (keyFrameSeconds < 1) return bad("keyFrameSeconds must be at least 1");
  if (ff::isEncoderPreset(preset)) return true;
  return bad("unknown x264 preset \"" + preset + "\"");
}

struct VideoWriter::Impl {
  std::filesystem::path path, tmp;
  int width = 0, height = 0;
  VideoWriterOptions options;
  ff::OutputFormatPtr fmt;
  ff::CodecPtr venc, aenc;
  AVStream* vst = nullptr;
  AVStream* ast = nullptr;
  ff::FramePtr vframe, aframe;
  ff::PacketPtr pkt;
  ff::SwsPtr sws;
  cv::Mat padded;         ///< the frame as swscale reads it: BGR rows, each with its last pixel repeated after it
  AudioBuffer audio;      // resampled to the encoder's rate
  int64_t audioNext = 0;  // next sample frame to encode
  int64_t frames = 0;
  bool finished = false;

  ErrorContext ctx() const { return ErrorContext::inFile(path); }

  void check(int rc, const char* what) const {
    if (rc < 0) throw IoError(std::string(what) + " (" + ff::errorText(rc) + ")", ctx());
  }

  void drain(AVCodecContext* enc, AVStream* st) {
    while (true) {
      int rc = avcodec_receive_packet(enc, pkt.get());
      if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
      check(rc, "encoding failed");
      av_packet_rescale_ts(pkt.get(), enc->time_base, st->time_base);
      pkt->stream_index = st->index;
      check(av_interleaved_write_frame(fmt.get(), pkt.get()), "cannot write to the file");
    }
  }

  /// Encodes the audio that plays before time `until` (seconds); all of it with flush.
  void encodeAudioUntil(double until, bool flush) {
    if (!aenc) return;
    const int frameSize = aenc->frame_size > 0 ? aenc->frame_size : 1024;
    int64_t end = std::min<int64_t>(audio.frameCount(), static_cast<int64_t>(until * audio.sampleRate));
    while (audioNext + (flush ? 0 : frameSize) <= end && audioNext < end) {
      int n = static_cast<int>(std::min<int64_t>(frameSize, end - audioNext));
      check(av_frame_make_writable(aframe.get()), "audio frame");
      aframe->nb_samples = n;
      for (int c = 0; c < audio.channels; ++c) {
        float* dst = reinterpret_cast<float*>(aframe->data[c]);
        for (int i = 0; i < n; ++i) dst[i] = audio.samples[static_cast<size_t>((audioNext + i) * audio.channels + c)];
      }
      aframe->pts = audioNext;
      check(avcodec_send_frame(aenc.get(), aframe.get()), "audio encoding failed");
      drain(aenc.get(), ast);
      audioNext += n;
    }
  }
};

VideoWriter::VideoWriter(const std::filesystem::path& path, int width, int height, const VideoWriterOptions& options,
                         const AudioBuffer* audio)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.width = width;
  m.height = height;
  m.options = options;
  std::string why;
  if (!options.isValid(&why)) throw DataError(why, m.ctx());
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    throw DataError(
        "H.264 in yuv420p needs an even width and height, got " + std::to_string(width) + "x" + std::to_string(height),
        m.ctx());
  m.tmp = path;
  m.tmp += ".part";
  AVFormatContext* raw = nullptr;
  av_log_set_level(AV_LOG_FATAL);  // libx264 and the AAC encoder chatter on stderr otherwise
  m.check(avformat_alloc_output_context2(&raw, nullptr, "mp4", m.tmp.c_str()), "cannot create an MP4 muxer");
  m.fmt.reset(raw);

  const AVCodec* vc = avcodec_find_encoder_by_name("libx264");
  if (!vc) vc = avcodec_find_encoder(AV_CODEC_ID_H264);
  if (!vc) throw DataError("no H.264 encoder in this FFmpeg build", m.ctx());
  m.venc.reset(avcodec_alloc_context3(vc));
  AVRational tb{static_cast<int>(options.rate.fps.den), static_cast<int>(options.rate.fps.num)};
  m.venc->width = width;
  m.venc->height = height;
  m.venc->pix_fmt = AV_PIX_FMT_YUV420P;
  m.venc->time_base = tb;
  m.venc->framerate = av_inv_q(tb);
  m.venc->gop_size = static_cast<int>(options.keyFrameSeconds * options.rate.perSecond());
  // Tagged with the matrix the frames are converted with (BT.601 for SD, BT.709 for HD): a
  // player that honours the tag (browsers, ffplay, VLC) shows the colours written.
  m.venc->color_range = AVCOL_RANGE_MPEG;
  m.venc->colorspace = ff::writtenColourSpace(height);
  const bool hd = m.venc->colorspace == AVCOL_SPC_BT709;
  m.venc->color_primaries = hd ? AVCOL_PRI_BT709 : AVCOL_PRI_SMPTE170M;
  m.venc->color_trc = hd ? AVCOL_TRC_BT709 : AVCOL_TRC_SMPTE170M;
  if (m.fmt->oformat->flags & AVFMT_GLOBALHEADER) m.venc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av_opt_set(m.venc->priv_data, "preset", options.preset.c_str(), 0);
  av_opt_set(m.venc->priv_data, "crf", std::to_string(options.crf).c_str(), 0);
  av_opt_set(m.venc->priv_data, "profile", "high", 0);
  // A fixed thread count: the file does not depend on the machine's cores.
  m.venc->thread_count = kEncoderThreads;
  m.check(avcodec_open2(m.venc.get(), vc, nullptr), "cannot open the H.264 encoder");
  m.vst = avformat_new_stream(m.fmt.get(), nullptr);
  m.vst->time_base = tb;
  m.vst->avg_frame_rate = av_inv_q(tb);
  avcodec_parameters_from_context(m.vst->codecpar, m.venc.get());

  if (audio && audio->frameCount() > 0) {
    const AVCodec* ac = avcodec_find_encoder(AV_CODEC_ID_AAC);
    if (!ac) throw DataError("no AAC encoder in this FFmpeg build", m.ctx());
    int channels = std::min(audio->channels, 2);
    int rate = audio->sampleRate;
    static const int aacRates[] = {96000, 88200, 64000, 48000, 44100, 32000, 24000, 22050, 16000, 12000, 11025, 8000};
    bool supported = false;
    for (int r : aacRates) supported = supported || r == rate;
    if (!supported) rate = 48000;
    m.audio = resample(*audio, rate, channels);
    m.aenc.reset(avcodec_alloc_context3(ac));
    m.aenc->sample_fmt = AV_SAMPLE_FMT_FLTP;
    m.aenc->sample_rate = rate;
    av_channel_layout_default(&m.aenc->ch_layout, channels);
    m.aenc->bit_rate = options.audioBitrate;
    m.aenc->time_base = {1, rate};
    if (m.fmt->oformat->flags & AVFMT_GLOBALHEADER) m.aenc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    m.check(avcodec_open2(m.aenc.get(), ac, nullptr), "cannot open the AAC encoder");
    m.ast = avformat_new_stream(m.fmt.get(), nullptr);
    m.ast->time_base = {1, rate};
    avcodec_parameters_from_context(m.ast->codecpar, m.aenc.get());
    m.aframe = ff::makeFrame();
    m.aframe->format = AV_SAMPLE_FMT_FLTP;
    m.aframe->sample_rate = rate;
    av_channel_layout_copy(&m.aframe->ch_layout, &m.aenc->ch_layout);
    m.aframe->nb_samples = m.aenc->frame_size > 0 ? m.aenc->frame_size : 1024;
    m.check(av_frame_get_buffer(m.aframe.get(), 0), "audio frame");
  }

  m.check(avio_open(&m.fmt->pb, m.tmp.c_str(), AVIO_FLAG_WRITE), "cannot create the file");
  AVDictionary* opts = nullptr;
  av_dict_set(&opts, "movflags", "+faststart", 0);  // index first: browsers start playing at once
  int rc = avformat_write_header(m.fmt.get(), &opts);
  av_dict_free(&opts);
  m.check(rc, "cannot write the MP4 header");

  m.vframe = ff::makeFrame();
  m.vframe->format = AV_PIX_FMT_YUV420P;
  m.vframe->width = width;
  m.vframe->height = height;
  m.check(av_frame_get_buffer(m.vframe.get(), 0), "video frame");
  m.pkt = ff::makePacket();
}

VideoWriter::~VideoWriter() {
  if (impl_ && !impl_->finished) {
    impl_->fmt.reset();
    std::error_code ec;
    std::filesystem::remove(impl_->tmp, ec);
  }
}

int64_t VideoWriter::framesWritten() const { return impl_->frames; }

void VideoWriter::write(const cv::Mat& frame) {
  Impl& m = *impl_;
  THEAD_ASSERT(!m.finished, "write after finish");
  if (frame.cols != m.width || frame.rows != m.height)
    throw DataError("frame is " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) + ", the video is " +
                        std::to_string(m.width) + "x" + std::to_string(m.height),
                    ErrorContext{m.path, {}, m.frames});
  cv::Mat bgr;
  if (frame.type() == CV_8UC3)
    bgr = frame;
  else if (frame.type() == CV_8UC1)
    cv::cvtColor(frame, bgr, cv::COLOR_GRAY2BGR);
  else if (frame.type() == CV_8UC4)
    cv::cvtColor(frame, bgr, cv::COLOR_BGRA2BGR);
  else
    throw DataError("frames must be 8-bit BGR, BGRA or gray", ErrorContext{m.path, {}, m.frames});
  if (!m.sws) {
    m.sws.reset(sws_getContext(m.width, m.height, AV_PIX_FMT_BGR24, m.width, m.height, AV_PIX_FMT_YUV420P,
                               SWS_BICUBIC | SWS_ACCURATE_RND, nullptr, nullptr, nullptr));
    if (!m.sws) throw DataError("cannot convert frames to YUV", ErrorContext{m.path, {}, m.frames});
    ff::setSwsColour(m.sws.get(), m.venc->colorspace, m.height, false, false);
  }
  m.check(av_frame_make_writable(m.vframe.get()), "video frame");
  // swscale reads a little past the end of each row of its source, and what it reads there
  // reaches the picture: the frame goes to it in a buffer of our own, each row followed by its
  // last pixel repeated (as if the edge went on), instead of the next row's first pixels or, after
  // the last row, whatever the heap held (the same frames made different files before).
  if (m.padded.empty()) m.padded = cv::Mat(m.height + 1, m.width * 3 + kSwsPadding, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < m.height; ++y) {
    uint8_t* d = m.padded.ptr(y);
    std::memcpy(d, bgr.ptr(y), static_cast<size_t>(m.width) * 3);
    for (int k = m.width * 3; k < m.padded.cols; ++k) d[k] = d[k - 3];
  }
  const uint8_t* src[1] = {m.padded.data};
  int srcStride[1] = {static_cast<int>(m.padded.step[0])};
  sws_scale(m.sws.get(), src, srcStride, 0, m.height, m.vframe->data, m.vframe->linesize);
  m.vframe->pts = m.frames;
  m.check(avcodec_send_frame(m.venc.get(), m.vframe.get()), "video encoding failed");
  m.drain(m.venc.get(), m.vst);
  ++m.frames;
  m.encodeAudioUntil(m.options.rate.timeOf(m.frames).count(), false);
}

void VideoWriter::finish() {
  Impl& m = *impl_;
  if (m.finished) return;
  m.check(avcodec_send_frame(m.venc.get(), nullptr), "video encoding failed");
  m.drain(m.venc.get(), m.vst);
  if (m.aenc) {
    m.encodeAudioUntil(m.options.rate.timeOf(m.frames).count(), true);  // cut to the video's length
    m.check(avcodec_send_frame(m.aenc.get(), nullptr), "audio encoding failed");
    m.drain(m.aenc.get(), m.ast);
  }
  m.check(av_write_trailer(m.fmt.get()), "cannot finish the MP4 file");
  m.fmt.reset();
  std::error_code ec;
  std::filesystem::rename(m.tmp, m.path, ec);
  if (ec) throw IoError("cannot move the finished video into place: " + ec.message(), m.ctx());
  m.finished = true;
}

PngSequenceWriter::PngSequenceWriter(std::filesystem::path dir, std::string prefix, int digits)
    : dir_(std::move(dir)), prefix_(std::move(prefix)), digits_(digits) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw IoError("cannot create the folder: " + ec.message(), ErrorContext::inFile(dir_));
}

std::filesystem::path PngSequenceWriter::write(const cv::Mat& frame) {
  char name[64];
  std::snprintf(name, sizeof name, "%0*lld.png", digits_, static_cast<long long>(next_));
  std::filesystem::path p = dir_ / (prefix_ + name);
  bool ok = false;
  try {
    ok = cv::imwrite(p.string(), frame);
  } catch (const cv::Exception& e) {
    throw IoError(std::string("cannot write PNG: ") + e.what(), ErrorContext{p, {}, next_});
  }
  if (!ok) throw IoError("cannot write PNG", ErrorContext{p, {}, next_});
  ++next_;
  return p;
}

}  // namespace thead::core
