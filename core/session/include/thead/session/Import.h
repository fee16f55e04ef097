#pragma once
// Importing recordings into a session.
//   plain: a folder of video files (.mpg .mp4 .mkv .avi .mov .ts), each with a .txt transcript
//          of the same name and optionally a .wav sound track
//   grid:  GRID corpus files, NAME.mpg + NAME.align; the transcript is the aligned words
// The files are copied into the session (hard-linked when on the same file system): video/,
// audio/, labels/, transcripts in the manifest. Every video is indexed and checked (decodable,
// has sound, frame count); a bad item is reported one line and left out, the rest imported.
// Importing again into the same session resumes: sentences already imported are kept.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "thead/session/BatchRunner.h"

namespace thead::core {

enum class ImportLayout { Plain, Grid };

struct ImportOptions {
  ImportLayout layout = ImportLayout::Plain;
  std::string sessionName;  ///< empty: the session folder's name
  BatchOptions batch;       ///< parallel jobs for copying and indexing; `only`: import just these ids
  bool link = true;         ///< hard-link instead of copying where possible

  bool isValid(std::string* why = nullptr) const;
};

struct ImportReport {
  int found = 0;                      ///< candidate recordings in the source
  std::vector<BatchFailure> leftOut;  ///< bad items (missing pieces, unreadable), one per line
  BatchReport batch;                  ///< the copy-and-index step
  int imported = 0;                   ///< sentences in the session after import
};

/// Imports a folder of recordings into a session (created if needed). onProblem, if set, is
/// called as each bad item is found. Throws IoError if the source can't be listed.
ImportReport importRecordings(const std::filesystem::path& source, const std::filesystem::path& sessionDir,
                              const ImportOptions& options, ProgressSink& progress,
                              const std::function<void(const BatchFailure&)>& onProblem = {});

}  // namespace thead::core
