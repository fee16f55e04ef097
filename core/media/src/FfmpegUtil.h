#pragma once
// Internal: RAII holders for FFmpeg objects and error text.

#include <filesystem>
#include <memory>
#include <string>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/avutil.h>
#include <libswresample/swresample.h>
#include <libswscale/swscale.h>
}

namespace thead::core::ff {

std::string errorText(int code);

/// True for a speed preset of libx264 and libx265 (ultrafast ... veryslow).
bool isEncoderPreset(const std::string& preset);

/// The YUV matrix a video of this height is written in and tagged with: BT.709 from 720 lines up
/// (HD), BT.601 (SMPTE 170M) below, as players assume for untagged video of each size.
AVColorSpace writtenColourSpace(int height);
/// swscale's coefficients (SWS_CS_*) for a stream's matrix tag; unspecified: by size, as
/// writtenColourSpace.
int swsMatrix(AVColorSpace space, int height);
/// Makes sws convert between YUV (matrix swsMatrix(space, height), video or full range) and RGB
/// (full range) in either direction. Returns false where swscale cannot (it then keeps BT.601).
bool setSwsColour(SwsContext* sws, AVColorSpace space, int height, bool fullRangeYuv, bool yuvIsSource);

struct FormatCloser {
  void operator()(AVFormatContext* c) const { avformat_close_input(&c); }
};
struct OutputFormatCloser {
  void operator()(AVFormatContext* c) const;
};
struct CodecCloser {
  void operator()(AVCodecContext* c) const { avcodec_free_context(&c); }
};
struct PacketFree {
  void operator()(AVPacket* p) const { av_packet_free(&p); }
};
struct FrameFree {
  void operator()(AVFrame* f) const { av_frame_free(&f); }
};
struct SwsFree {
  void operator()(SwsContext* s) const { sws_freeContext(s); }
};
struct SwrFree {
  void operator()(SwrContext* s) const { swr_free(&s); }
};

using FormatPtr = std::unique_ptr<AVFormatContext, FormatCloser>;
using OutputFormatPtr = std::unique_ptr<AVFormatContext, OutputFormatCloser>;
using CodecPtr = std::unique_ptr<AVCodecContext, CodecCloser>;
using PacketPtr = std::unique_ptr<AVPacket, PacketFree>;
using FramePtr = std::unique_ptr<AVFrame, FrameFree>;
using SwsPtr = std::unique_ptr<SwsContext, SwsFree>;
using SwrPtr = std::unique_ptr<SwrContext, SwrFree>;

inline PacketPtr makePacket() { return PacketPtr(av_packet_alloc()); }
inline FramePtr makeFrame() { return FramePtr(av_frame_alloc()); }

/// Opens a media file and reads its stream info. Throws IoError (missing) or DataError (not media).
FormatPtr openInput(const std::filesystem::path& path);
/// Opens a decoder for a stream. Throws DataError naming the codec when none is available.
CodecPtr openDecoder(const AVStream* stream, const std::filesystem::path& path, int threads = 1);

}  // namespace thead::core::ff
