// thead-closures [MODEL]: the closure corrector (thesis §4.2). Errors in opening are told here,
// in one place, with what to fix.
#include <QApplication>
#include <QCommandLineParser>
#include <QMessageBox>
#include <cstdio>

#include "ClosureWindow.h"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setApplicationName("thead-closures");
  QCommandLineParser cli;
  cli.setApplicationDescription("Check and correct every closure (m, b, p) of a model against the recorded lips.");
  cli.addHelpOption();
  cli.addPositionalArgument("MODEL", "model folder (thead db build)");
  cli.process(app);
  thead::app::ClosureWindow w;
  try {
    if (!cli.positionalArguments().isEmpty()) w.openModel(cli.positionalArguments().first().toStdString());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "thead-closures: %s\n", e.what());
    if (!qEnvironmentVariableIsSet("THEAD_NO_DIALOGS"))
      QMessageBox::critical(nullptr, "thead closure corrector", QString::fromUtf8(e.what()));
    return 1;
  }
  w.show();
  return app.exec();
}
