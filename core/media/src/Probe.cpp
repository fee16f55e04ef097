#include "thead/media/Probe.h"

#include <cstdio>

#include "FfmpegUtil.h"
#include "Readers.h"
#include "thead/base/Error.h"

namespace thead::core {

MediaInfo probeMedia(const std::filesystem::path& path, const VideoReaderOptions& options) {
  MediaInfo info;
  info.path = path;
  if (detail::isImageSequence(path)) {
    info.container = "image sequence";
    info.video = VideoReader::open(path, options)->info();
    info.duration = info.video->duration;
    return info;
  }
  {
    ff::FormatPtr fmt = ff::openInput(path);
    info.container = fmt->iformat->name;
    if (fmt->duration != AV_NOPTS_VALUE) info.duration = Seconds(fmt->duration / static_cast<double>(AV_TIME_BASE));
    int ai = av_find_best_stream(fmt.get(), AVMEDIA_TYPE_AUDIO, -1, -1, nullptr, 0);
    if (ai >= 0) {
      const AVStream* st = fmt->streams[ai];
      AudioStreamInfo a;
      a.codec = avcodec_get_name(st->codecpar->codec_id);
      a.sampleRate = st->codecpar->sample_rate;
      a.channels = st->codecpar->ch_layout.nb_channels;
      if (st->duration != AV_NOPTS_VALUE) a.duration = Seconds(st->duration * av_q2d(st->time_base));
      if (st->start_time != AV_NOPTS_VALUE) a.startTime = Seconds(st->start_time * av_q2d(st->time_base));
      info.audio = a;
    }
    if (av_find_best_stream(fmt.get(), AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0) < 0) return info;
  }
  info.video = VideoReader::open(path, options)->info();
  return info;
}

std::string describe(const MediaInfo& m) {
  std::string o;
  char buf[512];
  std::snprintf(buf, sizeof buf, "file:      %s\ncontainer: %s, %.3f s\n", m.path.c_str(), m.container.c_str(),
                m.duration.count());
  o += buf;
  if (m.video) {
    const VideoInfo& v = *m.video;
    std::snprintf(buf, sizeof buf, "video:     %s %dx%d, %s fps (%.3f), %lld frames, %.3f s, frame 0 at %.3f s%s\n",
                  v.codec.c_str(), v.width, v.height, v.rate.fps.toString().c_str(), v.rate.perSecond(),
                  static_cast<long long>(v.frameCount), v.duration.count(), v.startTime.count(),
                  v.damagedPackets ? (", " + std::to_string(v.damagedPackets) + " damaged packets").c_str() : "");
    o += buf;
  } else {
    o += "video:     none\n";
  }
  if (m.audio) {
    std::snprintf(buf, sizeof buf, "audio:     %s, %d Hz, %d channel(s), %.3f s, starts at %.3f s\n",
                  m.audio->codec.c_str(), m.audio->sampleRate, m.audio->channels, m.audio->duration.count(),
                  m.audio->startTime.count());
    o += buf;
  } else {
    o += "audio:     none\n";
  }
  return o;
}

}  // namespace thead::core
