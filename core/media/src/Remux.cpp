// Stream copy from one container to another (libavformat): an MP4 into MPEG-TS for HLS.
#include "thead/media/Remux.h"

#include <system_error>
#include <vector>

#include "FfmpegUtil.h"
#include "thead/base/Error.h"

namespace thead::core {

void remuxToMpegTs(const std::filesystem::path& in, const std::filesystem::path& out) {
  ff::FormatPtr input = ff::openInput(in);
  const std::filesystem::path tmp = out.string() + ".part";
  struct RemoveUnlessRenamed {
    const std::filesystem::path& file;
    ~RemoveUnlessRenamed() {
      std::error_code ec;
      std::filesystem::remove(file, ec);
    }
  } cleanup{tmp};
  auto check = [&](int r, const char* what) {
    if (r < 0) throw IoError(std::string(what) + ": " + ff::errorText(r), ErrorContext::inFile(out));
  };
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
  std::error_code ec;
  std::filesystem::rename(tmp, out, ec);
  if (ec) throw IoError("cannot rename " + tmp.string() + ": " + ec.message(), ErrorContext::inFile(out));
}

}  // namespace thead::core
