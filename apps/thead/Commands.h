#pragma once
// Each command of `thead` registers itself on the CLI11 app; when chosen, it sets `run` to the
// work to do after parsing. Commands throw thead::core::Error for bad input; main() catches.

#include <functional>

#include <CLI/CLI.hpp>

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
/// "model" (generate, check) and "talent" (record, sheet).
void addTalentCommands(CLI::App& app, CommandRun& run);
/// Adds "label" under the session command.
void addLabelSessionCommand(CLI::App& session, CommandRun& run);

}  // namespace thead::app
