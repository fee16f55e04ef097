// Frame-exact random access on the FFmpeg libraries.
//
// Opening a file builds (or loads) its index by decoding every frame once: display order,
// best-effort timestamps, frame types, packet byte positions. frame(n) then seeks to the last
// key frame at or before n (by byte position in MPEG program/transport streams, whose
// timestamp seeks are imprecise; by timestamp elsewhere), decodes forward and identifies each
// decoded frame by its timestamp. A seek that lands after the target, or a target that never
// comes out, retries one key frame earlier. Reading forward within reach continues decoding
// without a seek.

#include <algorithm>
#include <cstring>

#include <sys/stat.h>

#include "FfmpegUtil.h"
#include "Readers.h"
#include "thead/base/Error.h"

extern "C" {
#include <libavutil/imgutils.h>
}

namespace thead::core::detail {
namespace {

FrameType frameType(AVPictureType t) {
  switch (t) {
    case AV_PICTURE_TYPE_I:
      return FrameType::I;
    case AV_PICTURE_TYPE_P:
      return FrameType::P;
    case AV_PICTURE_TYPE_B:
      return FrameType::B;
    default:
      return FrameType::Other;
  }
}

struct FileStamp {
  uint64_t size = 0;
  int64_t time = 0;
};

FileStamp stampOf(const std::filesystem::path& p) {
  struct stat st {};
  if (stat(p.c_str(), &st) != 0) return {};
  return {static_cast<uint64_t>(st.st_size), static_cast<int64_t>(st.st_mtime)};
}

class FfmpegVideoReader final : public VideoReader {
 public:
  FfmpegVideoReader(const std::filesystem::path& path, const VideoReaderOptions& options) : path_(path) {
    fmt_ = ff::openInput(path);
    stream_ = av_find_best_stream(fmt_.get(), AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
    if (stream_ < 0) throw DataError("the file has no video stream", ErrorContext::inFile(path));
    st_ = fmt_->streams[stream_];
    checkFrameSize(st_->codecpar->width, st_->codecpar->height, -1);
    codec_ = ff::openDecoder(st_, path);
    packet_ = ff::makePacket();
    decoded_ = ff::makeFrame();

    info_.path = path;
    info_.codec = avcodec_get_name(st_->codecpar->codec_id);
    info_.width = st_->codecpar->width;
    info_.height = st_->codecpar->height;
    info_.hasAudio = av_find_best_stream(fmt_.get(), AVMEDIA_TYPE_AUDIO, -1, -1, nullptr, 0) >= 0;

    FileStamp stamp = stampOf(path);
    if (options.cacheIndex) {
      indexPath_ = indexPathFor(path, options);
      if (auto loaded = VideoIndex::load(indexPath_);
          loaded && loaded->fileSize == stamp.size && loaded->fileTime == stamp.time && !loaded->frames.empty()) {
        index_ = std::move(*loaded);
        info_.indexFromCache = true;
      }
    }
    if (!info_.indexFromCache) {
      buildIndex();
      index_.fileSize = stamp.size;
      index_.fileTime = stamp.time;
      if (options.cacheIndex) {
        try {
          std::filesystem::create_directories(indexPath_.parent_path());
          index_.save(indexPath_);
        } catch (const std::exception&) {
          indexPath_.clear();  // a read-only place: work without a saved index
        }
      }
    }
    info_.rate = index_.frameRate;
    info_.frameCount = index_.frameCount();
    info_.duration = info_.rate.timeOf(info_.frameCount);
    info_.startTime = index_.startTime();
    if (info_.width == 0) {
      info_.width = index_.width;
      info_.height = index_.height;
    }
  }

  const VideoInfo& info() const override { return info_; }
  const VideoIndex* index() const override { return &index_; }
  std::filesystem::path indexPath() const override { return indexPath_; }

  cv::Mat frame(int64_t n) override {
    if (n < 0 || n >= index_.frameCount())
      throw DataError("frame " + std::to_string(n) + " is out of range: the video has " +
                          std::to_string(index_.frameCount()) + " frames",
                      ErrorContext{path_, {}, n});
    // Forward within reach: keep decoding.
    if (synced_ && n > last_ && index_.keyFrameBefore(n) <= last_ + 1) {
      if (decodeUntil(n) == Outcome::Found) return output_;
    }
    int64_t key = index_.keyFrameBefore(n);
    for (int attempt = 0; attempt < 4; ++attempt) {
      seekTo(key);
      if (decodeUntil(n) == Outcome::Found) return output_;
      if (key == 0) break;
      key = index_.keyFrameBefore(key - 1);  // landed late or lost the target: one GOP back
    }
    synced_ = false;
    throw DataError("frame " + std::to_string(n) + " cannot be decoded (the file may be damaged)",
                    ErrorContext{path_, {}, n});
  }

 private:
  enum class Outcome { Found, Overshot, End };

  void buildIndex() {
    struct Raw {
      int64_t pts, dts, pos;
      AVPictureType type;
      bool key;
    };
    std::vector<Raw> raw;
    int64_t decodeOrder = 0;
    std::vector<std::pair<int64_t, int64_t>> dtsOrder;  // (pkt_dts, arrival) for decode ranks
    auto drain = [&]() {
      while (avcodec_receive_frame(codec_.get(), decoded_.get()) == 0) {
        const AVFrame* f = decoded_.get();
        checkFrameSize(f->width, f->height, static_cast<int64_t>(raw.size()));
        raw.push_back({f->best_effort_timestamp, f->pkt_dts, f->pkt_pos, f->pict_type, f->key_frame != 0});
        if (index_.width == 0) {
          index_.width = f->width;
          index_.height = f->height;
        }
        av_frame_unref(decoded_.get());
      }
    };
    while (true) {
      int rc = av_read_frame(fmt_.get(), packet_.get());
      if (rc < 0) break;
      if (packet_->stream_index == stream_) {
        ++decodeOrder;
        if (avcodec_send_packet(codec_.get(), packet_.get()) < 0) ++info_.damagedPackets;
        drain();
      }
      av_packet_unref(packet_.get());
    }
    avcodec_send_packet(codec_.get(), nullptr);
    drain();
    avcodec_flush_buffers(codec_.get());
    if (raw.empty())
      throw DataError("no video frame could be decoded (truncated or damaged file?)", ErrorContext::inFile(path_));

    // Decode order: frames come out in display order; rank them by packet dts (arrival order
    // when dts is missing).
    std::vector<size_t> byDts(raw.size());
    for (size_t i = 0; i < raw.size(); ++i) byDts[i] = i;
    std::stable_sort(byDts.begin(), byDts.end(), [&](size_t a, size_t b) {
      int64_t da = raw[a].dts == AV_NOPTS_VALUE ? INT64_MAX : raw[a].dts;  // flushed at the end
      int64_t db = raw[b].dts == AV_NOPTS_VALUE ? INT64_MAX : raw[b].dts;
      return da < db;
    });

    AVRational rate = av_guess_frame_rate(fmt_.get(), st_, nullptr);
    if (rate.num <= 0 || rate.den <= 0) rate = {25, 1};
    index_.frameRate = FrameRate{{rate.num, rate.den}};
    index_.timeBase = {st_->time_base.num, st_->time_base.den};
    index_.codec = info_.codec;
    const char* fmtName = fmt_->iformat->name;
    index_.byteSeekable = !(fmt_->iformat->flags & AVFMT_NO_BYTE_SEEK) &&
                          (std::strstr(fmtName, "mpeg") != nullptr || std::strstr(fmtName, "mpegts") != nullptr);
    // Timestamps must rise; fill missing or repeated ones from the frame duration.
    int64_t step = av_rescale_q(1, av_inv_q(rate), st_->time_base);
    if (step <= 0) step = 1;
    index_.frames.resize(raw.size());
    int64_t prev = INT64_MIN;
    for (size_t i = 0; i < raw.size(); ++i) {
      int64_t pts = raw[i].pts;
      if (pts == AV_NOPTS_VALUE || (prev != INT64_MIN && pts <= prev)) pts = prev == INT64_MIN ? 0 : prev + step;
      prev = pts;
      auto& e = index_.frames[i];
      e.pts = pts;
      e.position = raw[i].pos;
      e.type = frameType(raw[i].type);
      e.key = raw[i].key || (i == 0);
    }
    for (size_t r = 0; r < byDts.size(); ++r) index_.frames[byDts[r]].decodeIndex = static_cast<int32_t>(r);
    // References, as in the thesis's map: P and B refer back to the last I/P; B also forward.
    int32_t lastRef = -1;
    for (size_t i = 0; i < raw.size(); ++i) {
      auto& e = index_.frames[i];
      if (e.type != FrameType::I) e.backward = lastRef;
      if (e.type == FrameType::I || e.type == FrameType::P || e.type == FrameType::Other)
        lastRef = static_cast<int32_t>(i);
    }
    int32_t nextRef = -1;
    for (size_t i = raw.size(); i-- > 0;) {
      auto& e = index_.frames[i];
      if (e.type == FrameType::B)
        e.forward = nextRef;
      else
        nextRef = static_cast<int32_t>(i);
    }
    index_.startPts = index_.frames.front().pts;
    synced_ = false;
    needSeek_ = true;
  }

  void seekTo(int64_t key) {
    const FrameEntry& e = index_.frames[static_cast<size_t>(key)];
    int rc = -1;
    if (index_.byteSeekable && e.position >= 0)
      rc = avformat_seek_file(fmt_.get(), -1, INT64_MIN, e.position, e.position, AVSEEK_FLAG_BYTE);
    if (rc < 0) rc = av_seek_frame(fmt_.get(), stream_, e.pts, AVSEEK_FLAG_BACKWARD);
    if (rc < 0) av_seek_frame(fmt_.get(), stream_, INT64_MIN, AVSEEK_FLAG_BACKWARD | AVSEEK_FLAG_ANY);
    avcodec_flush_buffers(codec_.get());
    synced_ = false;
    eof_ = false;
    needSeek_ = false;
  }

  /// Decodes forward until frame n comes out.
  Outcome decodeUntil(int64_t n) {
    if (needSeek_) return Outcome::End;
    while (true) {
      int rc = avcodec_receive_frame(codec_.get(), decoded_.get());
      if (rc == 0) {
        Outcome o = place(n);
        av_frame_unref(decoded_.get());
        if (o != Outcome::End) return o;
        continue;
      }
      if (rc == AVERROR_EOF) {
        needSeek_ = true;
        synced_ = false;
        return Outcome::End;
      }
      // EAGAIN: feed a packet.
      if (eof_) {
        needSeek_ = true;
        return Outcome::End;
      }
      rc = av_read_frame(fmt_.get(), packet_.get());
      if (rc < 0) {
        eof_ = true;
        avcodec_send_packet(codec_.get(), nullptr);
        continue;
      }
      if (packet_->stream_index == stream_) avcodec_send_packet(codec_.get(), packet_.get());
      av_packet_unref(packet_.get());
    }
  }

  /// Identifies the decoded frame; returns Found (converted into output_), Overshot, or End
  /// (not yet there: keep decoding).
  Outcome place(int64_t n) {
    int64_t pts = decoded_->best_effort_timestamp;
    int64_t p = pts == AV_NOPTS_VALUE ? -1 : index_.findPts(pts);
    if (p < 0) {
      if (!synced_) return Outcome::End;  // can't tell which frame this is yet
      p = last_ + 1;
    }
    synced_ = true;
    last_ = p;
    if (p < n) return Outcome::End;
    if (p > n) return Outcome::Overshot;
    convert();
    return Outcome::Found;
  }

  /// Refuses frames larger than kMaxVideoSide (the stream's header, or a decoded frame n >= 0).
  void checkFrameSize(int width, int height, int64_t n) const {
    if (width <= kMaxVideoSide && height <= kMaxVideoSide) return;
    throw DataError("the video's frames are " + std::to_string(width) + "x" + std::to_string(height) +
                        " pixels: more than this program reads (" + std::to_string(kMaxVideoSide) +
                        " a side; a talking head needs no more than 4K: scale it down, e.g. ffmpeg -i IN -vf "
                        "scale=1920:-2 OUT)",
                    n >= 0 ? ErrorContext{path_, {}, n} : ErrorContext::inFile(path_));
  }

  void convert() {
    const AVFrame* f = decoded_.get();
    checkFrameSize(f->width, f->height, last_);
    SwsContext* before = sws_.get();
    sws_.reset(sws_getCachedContext(sws_.release(), f->width, f->height, static_cast<AVPixelFormat>(f->format),
                                    f->width, f->height, AV_PIX_FMT_BGR24, SWS_BILINEAR | SWS_ACCURATE_RND, nullptr,
                                    nullptr, nullptr));
    if (!sws_) throw DataError("cannot convert this pixel format", ErrorContext{path_, {}, last_});
    if (sws_.get() != before || f->colorspace != swsSpace_ || f->color_range != swsRange_) {
      // The stream's own matrix and range (as players decode it), not swscale's BT.601 default.
      const auto fmt = static_cast<AVPixelFormat>(f->format);
      const bool full = f->color_range == AVCOL_RANGE_JPEG || fmt == AV_PIX_FMT_YUVJ420P ||
                        fmt == AV_PIX_FMT_YUVJ422P || fmt == AV_PIX_FMT_YUVJ444P;
      ff::setSwsColour(sws_.get(), f->colorspace, f->height, full, true);
      swsSpace_ = f->colorspace, swsRange_ = f->color_range;
    }
    output_ = cv::Mat(f->height, f->width, CV_8UC3);  // a new buffer each time: callers own what they get
    uint8_t* dst[4] = {output_.data, nullptr, nullptr, nullptr};
    int dstStride[4] = {static_cast<int>(output_.step[0]), 0, 0, 0};
    sws_scale(sws_.get(), f->data, f->linesize, 0, f->height, dst, dstStride);
  }

  std::filesystem::path path_;
  ff::FormatPtr fmt_;
  ff::CodecPtr codec_;
  ff::PacketPtr packet_;
  ff::FramePtr decoded_;
  ff::SwsPtr sws_;
  AVColorSpace swsSpace_ = AVCOL_SPC_UNSPECIFIED;  // the matrix and range sws_ was set up for
  AVColorRange swsRange_ = AVCOL_RANGE_UNSPECIFIED;
  int stream_ = -1;
  AVStream* st_ = nullptr;
  VideoIndex index_;
  VideoInfo info_;
  std::filesystem::path indexPath_;
  cv::Mat output_;
  bool synced_ = false;
  bool eof_ = false;
  bool needSeek_ = true;
  int64_t last_ = -1;
};

}  // namespace

std::unique_ptr<VideoReader> openFfmpegVideo(const std::filesystem::path& path, const VideoReaderOptions& options) {
  return std::make_unique<FfmpegVideoReader>(path, options);
}

}  // namespace thead::core::detail
