# core/media: frame-exact video reading, audio decoding, video writing (FFmpeg libraries),
# WAV/FLAC files (libsndfile), image files for compositing tools (OpenImageIO: RGBA at 16 bits,
# TIFF, OpenEXR; its CMake config needs openimageio-tools installed).
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil libswscale libswresample)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
find_package(OpenImageIO CONFIG REQUIRED)

thead_core_library(media
  SOURCES src/Rational.cpp src/VideoIndex.cpp src/FfmpegVideoReader.cpp src/ImageSequenceReader.cpp
          src/VideoReader.cpp src/Audio.cpp src/VideoWriter.cpp src/Probe.cpp src/FfmpegUtil.cpp src/SampleCodec.cpp src/ImageFiles.cpp src/Remux.cpp
  PUBLIC_DEPS thead::base opencv_core
  PRIVATE_DEPS PkgConfig::FFMPEG PkgConfig::SNDFILE OpenImageIO::OpenImageIO opencv_imgproc opencv_imgcodecs)
target_include_directories(thead_media SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
