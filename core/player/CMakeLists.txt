# core/player: from a target (text or recorded speech) to the video of the talent speaking it
# (thesis ch. 3): head motion from prosody, blinks, the 3D and 2.5D renderers, `thead synth`.
thead_core_library(player
  SOURCES src/PartOverlay.cpp src/MaskPreview.cpp src/Grain.cpp src/Preview.cpp src/RecordingComparison.cpp src/LowerFace.cpp src/VisualProsody.cpp src/EyeMotion.cpp src/TalkingHead.cpp src/OpenCache.cpp src/RecordedScene.cpp src/Synthesize.cpp src/MotionExtraction.cpp
  PUBLIC_DEPS thead::base thead::geometry thead::labels thead::model thead::render thead::samples thead::database
              thead::synthesis thead::media thead::speech thead::session
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs)
