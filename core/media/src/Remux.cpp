// Stream copy from one container to another (libavformat): an MP4 into MPEG-TS for HLS.
#include "thead/media/Remux.h"

#include <algorithm>
#include <cmath>
#include <system_error>
#include <vector>

#include "FfmpegUtil.h"
#include "thead/base/Error.h"
#include "thead/media/Audio.h"

namespace thead::core {

namespace {

/// A file written under NAME.part and renamed to NAME when whole; removed if never renamed.
struct PartFile {
  std::filesystem::path final, tmp;
  explicit PartFile(std::filesystem::path path) : final(std::move(path)), tmp(final.string() + ".part") {}
  ~PartFile() {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
  }
  /// Throws IoError naming the file with FFmpeg's reason when r < 0.
  void check(int r, const char* what) const {
    if (r < 0) throw IoError(std::string(what) + ": " + ff::errorText(r), ErrorContext::inFile(final));
  }
  void commit() const {
    std::error_code ec;
    std::filesystem::rename(tmp, final, ec);
    if (ec) throw IoError("cannot rename " + tmp.string() + ": " + ec.message(), ErrorContext::inFile(final));
  }
};

}  // namespace

void remuxToMpegTs(const std::filesystem::path& in, const std::filesystem::path& out) {
  ff::FormatPtr input = ff::openInput(in);
  const PartFile file(out);
  const std::filesystem::path& tmp = file.tmp;
  auto check = [&](int r, const char* what) { file.check(r, what); };
  AVFormatContext* raw = nullptr;
  check(avformat_alloc_output_context2(&raw, nullptr, "mpegts", tmp.c_str()), "cannot create an MPEG-TS muxer");
  std::unique_ptr<AVFormatContext, ff::OutputFormatCloser> output(raw);
  std::vector<int> map(input->nb_streams, -1);
  for (unsigned i = 0; i < input->nb_streams; ++i) {
    const AVCodecParameters* p = input->streams[i]->codecpar;
    if (p->codec_type != AVMEDIA_TYPE_VIDEO && p->codec_type != AVMEDIA_TYPE_AUDIO) continue;
    AVStream* s = avformat_new_stream(output.get(), nullptr);
    if (!s) throw IoError("out of memory", ErrorContext::inFile(out));
    check(avcodec_parameters_copy(s->codecpar, p), "cannot copy the stream's parameters");
    s->codecpar->codec_tag = 0;
    s->time_base = input->streams[i]->time_base;
    map[i] = s->index;
  }
  check(avio_open(&output->pb, tmp.c_str(), AVIO_FLAG_WRITE), "cannot write");
  check(avformat_write_header(output.get(), nullptr), "cannot write the MPEG-TS header");
  AVPacket* packet = av_packet_alloc();
  int r;
  while ((r = av_read_frame(input.get(), packet)) >= 0) {
    const int to = map[static_cast<size_t>(packet->stream_index)];
    if (to >= 0) {
      av_packet_rescale_ts(packet, input->streams[packet->stream_index]->time_base, output->streams[to]->time_base);
      packet->stream_index = to;
      packet->pos = -1;
      r = av_interleaved_write_frame(output.get(), packet);
      if (r < 0) {
        av_packet_free(&packet);
        check(r, "cannot write a packet");
      }
    }
    av_packet_unref(packet);
  }
  av_packet_free(&packet);
  if (r != AVERROR_EOF) check(r, "cannot read the input");
  check(av_write_trailer(output.get()), "cannot finish the MPEG-TS file");
  output.reset();
  file.commit();
}

}  // namespace thead::core

namespace thead::core {

void writeOpus(const std::filesystem::path& path, const AudioBuffer& audio, int bitrate) {
  const AVCodec* codec = avcodec_find_encoder_by_name("libopus");
  if (!codec) throw DataError("no Opus encoder (libopus) in this FFmpeg build", ErrorContext::inFile(path));
  int rate = audio.sampleRate;
  if (rate != 8000 && rate != 12000 && rate != 16000 && rate != 24000 && rate != 48000) rate = 48000;
  const AudioBuffer mono = resample(audio, rate, 1);
  const PartFile file(path);
  const std::filesystem::path& tmp = file.tmp;
  auto check = [&](int r, const char* what) { file.check(r, what); };
  AVFormatContext* raw = nullptr;
  check(avformat_alloc_output_context2(&raw, nullptr, "ogg", tmp.c_str()), "cannot create an Ogg muxer");
  std::unique_ptr<AVFormatContext, ff::OutputFormatCloser> output(raw);
  ff::CodecPtr enc(avcodec_alloc_context3(codec));
  enc->sample_fmt = AV_SAMPLE_FMT_S16;
  enc->sample_rate = rate;
  av_channel_layout_default(&enc->ch_layout, 1);
  enc->bit_rate = bitrate;
  enc->time_base = {1, rate};
  if (output->oformat->flags & AVFMT_GLOBALHEADER) enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  check(avcodec_open2(enc.get(), codec, nullptr), "cannot open the Opus encoder");
  AVStream* stream = avformat_new_stream(output.get(), nullptr);
  stream->time_base = {1, rate};
  check(avcodec_parameters_from_context(stream->codecpar, enc.get()), "Opus parameters");
  check(avio_open(&output->pb, tmp.c_str(), AVIO_FLAG_WRITE), "cannot write");
  check(avformat_write_header(output.get(), nullptr), "cannot write the Ogg header");
  ff::FramePtr frame = ff::makeFrame();
  frame->format = AV_SAMPLE_FMT_S16;
  frame->sample_rate = rate;
  av_channel_layout_copy(&frame->ch_layout, &enc->ch_layout);
  frame->nb_samples = enc->frame_size > 0 ? enc->frame_size : rate / 50;
  check(av_frame_get_buffer(frame.get(), 0), "audio frame");
  ff::PacketPtr packet = ff::makePacket();
  auto drain = [&] {
    for (;;) {
      const int r = avcodec_receive_packet(enc.get(), packet.get());
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      check(r, "Opus encoding failed");
      av_packet_rescale_ts(packet.get(), enc->time_base, stream->time_base);
      packet->stream_index = stream->index;
      check(av_interleaved_write_frame(output.get(), packet.get()), "cannot write a packet");
    }
  };
  const int64_t n = mono.frameCount();
  for (int64_t at = 0; at < n; at += frame->nb_samples) {
    check(av_frame_make_writable(frame.get()), "audio frame");
    auto* out = reinterpret_cast<int16_t*>(frame->data[0]);
    for (int i = 0; i < frame->nb_samples; ++i) {
      const float v = at + i < n ? mono.samples[static_cast<size_t>(at + i)] : 0.0f;  // the last frame padded
      out[i] = static_cast<int16_t>(std::lround(std::clamp(v, -1.0f, 1.0f) * 32767.0f));
    }
    frame->pts = at;
    check(avcodec_send_frame(enc.get(), frame.get()), "Opus encoding failed");
    drain();
  }
  check(avcodec_send_frame(enc.get(), nullptr), "Opus encoding failed");
  drain();
  check(av_write_trailer(output.get()), "cannot finish the Ogg file");
  output.reset();
  file.commit();
}

}  // namespace thead::core
