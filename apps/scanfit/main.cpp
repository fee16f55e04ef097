// thead-scanfit [SCAN] [--units U] [--head DIR] [--landmarks FILE]: the head model fitted to a
// talent's 3D scan. Errors in opening are told here, in one place, with what to fix.
#include <QApplication>
#include <QCommandLineParser>
#include <QMessageBox>
#include <cstdio>

#include "ScanFitWindow.h"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setApplicationName("thead-scanfit");
  QCommandLineParser cli;
  cli.setApplicationDescription("Fit the head model to a talent's 3D scan: pick the landmarks, fit, look, save.");
  cli.addHelpOption();
  cli.addPositionalArgument("SCAN", "scan file: PLY, OBJ, OFF, STL, PCD, XYZ/ASC/PTS/TXT/CSV or VTK legacy");
  cli.addOption({"units", "the scan file's unit: mm, cm, m or in (default: guessed)", "UNIT"});
  cli.addOption({"head", "head model folder to fit (default: the generic head)", "DIR"});
  cli.addOption({"landmarks", "landmark file to start from (.json or .csv)", "FILE"});
  cli.process(app);
  thead::app::ScanFitWindow w;
  try {
    if (cli.isSet("head")) w.openHead(cli.value("head").toStdString());
    if (!cli.positionalArguments().isEmpty()) {
      std::optional<thead::mesh::LengthUnit> units;
      if (cli.isSet("units")) {
        units = thead::mesh::parseUnit(cli.value("units").toStdString());
        if (!units)
          throw std::runtime_error("unknown --units \"" + cli.value("units").toStdString() + "\": mm, cm, m or in");
      }
      w.openScan(cli.positionalArguments().first().toStdString(), units);
      if (cli.isSet("landmarks") && !w.openLandmarks(cli.value("landmarks").toStdString()))
        throw std::runtime_error(w.lastMessage().toStdString());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "thead-scanfit: %s\n", e.what());
    if (!qEnvironmentVariableIsSet("THEAD_NO_DIALOGS"))
      QMessageBox::critical(nullptr, "thead scan fitter", QString::fromUtf8(e.what()));
    return 1;
  }
  w.show();
  return app.exec();
}
