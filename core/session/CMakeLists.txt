# core/session: recording sessions (a folder with a JSON manifest), the batch runner every
# step over a session shares, and importing recordings.
thead_core_library(session
  SOURCES src/Session.cpp src/BatchRunner.cpp src/Import.cpp
  PUBLIC_DEPS thead::base thead::labels
  PRIVATE_DEPS thead::media nlohmann_json::nlohmann_json)
