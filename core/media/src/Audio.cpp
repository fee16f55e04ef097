#include "thead/media/Audio.h"

#include <algorithm>
#include <cmath>

#include <sndfile.h>

#include "FfmpegUtil.h"
#include "thead/base/Error.h"

extern "C" {
#include <libavutil/channel_layout.h>
#include <libavutil/opt.h>
}

namespace thead::core {
namespace {

ff::SwrPtr makeResampler(const AVChannelLayout& inLayout, AVSampleFormat inFmt, int inRate, int outChannels,
                         int outRate) {
  AVChannelLayout outLayout;
  av_channel_layout_default(&outLayout, outChannels);
  SwrContext* swr = nullptr;
  if (swr_alloc_set_opts2(&swr, &outLayout, AV_SAMPLE_FMT_FLT, outRate, const_cast<AVChannelLayout*>(&inLayout), inFmt,
                          inRate, 0, nullptr) < 0 ||
      swr_init(swr) < 0) {
    swr_free(&swr);
    throw DataError("cannot set up audio resampling");
  }
  return ff::SwrPtr(swr);
}

void appendConverted(SwrContext* swr, const uint8_t** in, int inCount, int inRate, int outRate, int channels,
                     std::vector<float>& out) {
  int maxOut = static_cast<int>(av_rescale_rnd(swr_get_delay(swr, inRate) + inCount, outRate, inRate, AV_ROUND_UP));
  if (maxOut <= 0) return;
  size_t at = out.size();
  out.resize(at + static_cast<size_t>(maxOut) * channels);
  uint8_t* dst[1] = {reinterpret_cast<uint8_t*>(out.data() + at)};
  int got = swr_convert(swr, dst, maxOut, in, inCount);
  out.resize(at + static_cast<size_t>(std::max(got, 0)) * channels);
}

}  // namespace

bool AudioDecodeOptions::isValid(std::string* why) const {
  if (sampleRate < 1000 || sampleRate > 384000) {
    if (why) *why = "sampleRate must be between 1000 and 384000 Hz";
    return false;
  }
  if (channels != 1 && channels != 2) {
    if (why) *why = "channels must be 1 or 2";
    return false;
  }
  return true;
}

AudioBuffer decodeAudio(const std::filesystem::path& path, const AudioDecodeOptions& options) {
  std::string why;
  if (!options.isValid(&why)) throw DataError(why, ErrorContext::inFile(path));
  ff::FormatPtr fmt = ff::openInput(path);
  int ai = av_find_best_stream(fmt.get(), AVMEDIA_TYPE_AUDIO, -1, -1, nullptr, 0);
  if (ai < 0) throw DataError("the file has no audio stream", ErrorContext::inFile(path));
  AVStream* st = fmt->streams[ai];
  ff::CodecPtr dec = ff::openDecoder(st, path);
  ff::PacketPtr pkt = ff::makePacket();
  ff::FramePtr frame = ff::makeFrame();
  ff::SwrPtr swr;

  AudioBuffer out;
  out.sampleRate = options.sampleRate;
  out.channels = options.channels;
  int64_t firstPts = AV_NOPTS_VALUE;
  int damaged = 0;
  auto drain = [&]() {
    while (avcodec_receive_frame(dec.get(), frame.get()) == 0) {
      if (firstPts == AV_NOPTS_VALUE && frame->best_effort_timestamp != AV_NOPTS_VALUE)
        firstPts = frame->best_effort_timestamp;
      if (!swr)
        swr = makeResampler(frame->ch_layout, static_cast<AVSampleFormat>(frame->format), frame->sample_rate,
                            out.channels, out.sampleRate);
      appendConverted(swr.get(), const_cast<const uint8_t**>(frame->extended_data), frame->nb_samples,
                      frame->sample_rate, out.sampleRate, out.channels, out.samples);
      av_frame_unref(frame.get());
    }
  };
  while (av_read_frame(fmt.get(), pkt.get()) >= 0) {
    if (pkt->stream_index == ai && avcodec_send_packet(dec.get(), pkt.get()) < 0) ++damaged;
    av_packet_unref(pkt.get());
    drain();
  }
  avcodec_send_packet(dec.get(), nullptr);
  drain();
  if (swr) appendConverted(swr.get(), nullptr, 0, dec->sample_rate, out.sampleRate, out.channels, out.samples);
  if (out.samples.empty()) throw DataError("the audio stream holds no decodable sound", ErrorContext::inFile(path));

  // Align to the first video frame on the container's clock.
  int vi = av_find_best_stream(fmt.get(), AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (vi >= 0 && options.alignToVideo) {
    AVStream* vs = fmt->streams[vi];
    int64_t vStart = vs->start_time;
    int64_t aStart = firstPts != AV_NOPTS_VALUE ? firstPts : st->start_time;
    if (vStart != AV_NOPTS_VALUE && aStart != AV_NOPTS_VALUE) {
      double offset = aStart * av_q2d(st->time_base) - vStart * av_q2d(vs->time_base);
      out.offset = Seconds(offset);
      int64_t shift = std::llround(offset * out.sampleRate) * out.channels;
      if (shift > 0)
        out.samples.insert(out.samples.begin(), static_cast<size_t>(shift), 0.0f);
      else if (shift < 0)
        out.samples.erase(out.samples.begin(), out.samples.begin() + std::min<int64_t>(-shift, out.samples.size()));
    }
  }
  return out;
}

AudioBuffer readAudioFile(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw IoError("audio file not found", ErrorContext::inFile(path));
  SF_INFO info{};
  SNDFILE* f = sf_open(path.c_str(), SFM_READ, &info);
  if (!f)
    throw DataError(std::string("not an audio file libsndfile reads (") + sf_strerror(nullptr) + ")",
                    ErrorContext::inFile(path));
  AudioBuffer out;
  out.sampleRate = info.samplerate;
  out.channels = info.channels;
  out.samples.resize(static_cast<size_t>(info.frames) * info.channels);
  sf_count_t got = sf_readf_float(f, out.samples.data(), info.frames);
  sf_close(f);
  out.samples.resize(static_cast<size_t>(std::max<sf_count_t>(got, 0)) * info.channels);
  if (info.frames > 0 && got <= 0) throw DataError("cannot read the audio samples", ErrorContext::inFile(path));
  return out;
}

void writeWav(const std::filesystem::path& path, const AudioBuffer& audio) {
  THEAD_ASSERT(audio.channels > 0 && audio.sampleRate > 0, "audio buffer without rate or channels");
  std::filesystem::path tmp = path;
  tmp += ".tmp-thead";
  SF_INFO info{};
  info.samplerate = audio.sampleRate;
  info.channels = audio.channels;
  info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
  SNDFILE* f = sf_open(tmp.c_str(), SFM_WRITE, &info);
  if (!f) throw IoError(std::string("cannot write WAV: ") + sf_strerror(nullptr), ErrorContext::inFile(path));
  sf_command(f, SFC_SET_CLIPPING, nullptr, SF_TRUE);
  sf_count_t n = sf_writef_float(f, audio.samples.data(), audio.frameCount());
  sf_close(f);
  std::error_code ec;
  if (n != audio.frameCount()) {
    std::filesystem::remove(tmp, ec);
    throw IoError("cannot write all samples (disk full?)", ErrorContext::inFile(path));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw IoError("cannot replace file: " + ec.message(), ErrorContext::inFile(path));
}

AudioBuffer resample(const AudioBuffer& in, int sampleRate, int channels) {
  if (in.sampleRate == sampleRate && in.channels == channels) return in;
  AVChannelLayout layout;
  av_channel_layout_default(&layout, in.channels);
  ff::SwrPtr swr = makeResampler(layout, AV_SAMPLE_FMT_FLT, in.sampleRate, channels, sampleRate);
  AudioBuffer out;
  out.sampleRate = sampleRate;
  out.channels = channels;
  out.offset = in.offset;
  const uint8_t* src[1] = {reinterpret_cast<const uint8_t*>(in.samples.data())};
  appendConverted(swr.get(), src, static_cast<int>(in.frameCount()), in.sampleRate, sampleRate, channels, out.samples);
  appendConverted(swr.get(), nullptr, 0, in.sampleRate, sampleRate, channels, out.samples);
  return out;
}

}  // namespace thead::core
