#pragma once
// Each command of `thead` registers itself on the CLI11 app; when chosen, it sets `run` to the
// work to do after parsing. Commands throw thead::core::Error for bad input; main() catches.

#include <filesystem>
#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "thead/geometry/Camera.h"
#include "thead/player/TalkingHead.h"
#include "thead/session/Session.h"
#include "thead/synthesis/AnimationScript.h"
#include "thead/synthesis/UnitSelection.h"

namespace thead::app {

using CommandRun = std::function<int()>;

void addConvertCommand(CLI::App& app, CommandRun& run);
void addCoverageCommand(CLI::App& app, CommandRun& run);
void addPhoneticsCommands(CLI::App& app, CommandRun& run);
void addDemoCommand(CLI::App& app, CommandRun& run);
void addMediaCommands(CLI::App& app, CommandRun& run);
void addSessionCommands(CLI::App& app, CommandRun& run);
void addSpeechCommands(CLI::App& app, CommandRun& run);
void addAlignCommands(CLI::App& app, CommandRun& run);
void addAlignTrainCommand(CLI::App& app, CommandRun& run);
void addAnalysisCommands(CLI::App& app, CommandRun& run);
/// "model" (generate, check) and "talent" (record, sheet).
void addTalentCommands(CLI::App& app, CommandRun& run);
/// Draws a contact sheet of a virtual-talent sentence with its true landmarks (thead talent sheet).
int writeTalentSheet(const std::filesystem::path& session, const std::string& sentence,
                     const std::filesystem::path& out, int count, int columns);
/// build-db and db (stats, features, discard, restore, move-boundary, history, undo, redo, sample).
void addDatabaseCommands(CLI::App& app, CommandRun& run);
/// db masks: the parts' alpha masks, their coverage and their edits.
void addMasksCommand(CLI::App* db, CommandRun& run);
/// select: unit selection over a model; evaluate: its leave-one-out evaluation.
void addSelectCommand(CLI::App& app, CommandRun& run);
void addEvaluateCommand(CLI::App& app, CommandRun& run);
/// Opens a model folder for synthesis with the head model stored in it (MODEL/head).
core::TalkingHead openTalkingHead(const std::filesystem::path& model);
/// closures: the closure check and its corrections.
void addClosuresCommand(CLI::App& app, CommandRun& run);
/// scan: info, landmarks, fit, synth (3D scans and the scan fitter).
void addScanCommands(CLI::App& app, CommandRun& run);
/// synth: a video of the talent speaking a text or a recording.
void addSynthCommand(CLI::App& app, CommandRun& run);
/// serve: synthesis over HTTP (core/service).
void addServeCommand(CLI::App& app, CommandRun& run);
/// newscast: a news feed read by the talent, as a web site (core/service).
void addNewscastCommand(CLI::App& app, CommandRun& run);
/// speak: the help-desk agent's client (core/service HelpDesk.h).
void addSpeakCommand(CLI::App& app, CommandRun& run);
/// The unit-selection options (--skip-weight, --maxlen, ...) on a command.
/// The search's flags, and --settings FILE (readSearchSettings; the blends go to transitions when given).
void addSelectionOptions(CLI::App* command, core::SelectionOptions& options,
                         core::TransitionOptions* transitions = nullptr);
/// The session's camera (core::sessionCamera), what it assumed said on stdout.
core::CameraIntrinsics cameraOf(const core::Session& session);
/// Adds "label" under the session command.
void addLabelSessionCommand(CLI::App& session, CommandRun& run);
/// Adds "head" under the session command (the talent's head from the recordings).
void addSessionHeadCommand(CLI::App& session, CommandRun& run);

}  // namespace thead::app
