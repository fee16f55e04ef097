// thead: the command-line tool of Talking-Head Studio.
// Errors from any command are caught here, once, and printed as one line saying what to fix.

#include <cstdio>
#include <exception>

#include "Commands.h"
#include "thead/base/Error.h"
#include "thead/base/LeakCheck.h"

int main(int argc, char** argv) {
  CLI::App app{"Talking-Head Studio command-line tool (sample-based talking-head synthesis)", "thead"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("thead ") + THEAD_VERSION);
  thead::app::CommandRun run;
  thead::app::addConvertCommand(app, run);
  thead::app::addCoverageCommand(app, run);
  thead::app::addPhoneticsCommands(app, run);
  thead::app::addMediaCommands(app, run);
  thead::app::addSessionCommands(app, run);
  thead::app::addSpeechCommands(app, run);
  thead::app::addAlignCommands(app, run);
  thead::app::addAlignTrainCommand(app, run);
  thead::app::addTalentCommands(app, run);
  thead::app::addAnalysisCommands(app, run);
  thead::app::addDatabaseCommands(app, run);
  thead::app::addSelectCommand(app, run);
  thead::app::addEvaluateCommand(app, run);
  thead::app::addSynthCommand(app, run);
  thead::app::addServeCommand(app, run);
  thead::app::addNewscastCommand(app, run);
  thead::app::addSpeakCommand(app, run);
  thead::app::addClosuresCommand(app, run);
  thead::app::addScanCommands(app, run);
  thead::app::addDemoCommand(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  // Under AddressSanitizer the leak check runs as the command ends, not at exit (LeakCheck.h).
  struct LeakCheck {
    ~LeakCheck() { thead::core::checkLeaksNow(); }
  } leakCheck;
  try {
    return run ? run() : 0;
  } catch (const thead::core::Error& e) {
    std::fprintf(stderr, "thead: error: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "thead: internal error: %s\n", e.what());
  }
  return 1;
}
