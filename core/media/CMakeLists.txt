# core/media: frame-exact video reading, audio decoding, video writing (FFmpeg libraries),
# WAV/FLAC files (libsndfile).
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil libswscale libswresample)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)

thead_core_library(media
  SOURCES src/Rational.cpp src/VideoIndex.cpp src/FfmpegVideoReader.cpp src/ImageSequenceReader.cpp
          src/VideoReader.cpp src/Audio.cpp src/VideoWriter.cpp src/Probe.cpp src/FfmpegUtil.cpp src/SampleCodec.cpp
  PUBLIC_DEPS thead::base opencv_core
  PRIVATE_DEPS PkgConfig::FFMPEG PkgConfig::SNDFILE opencv_imgproc opencv_imgcodecs)
target_include_directories(thead_media SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
