// thead-preview [MODEL]: the synthesis preview (thesis §3.1, §3.3). Errors in opening are told
// here, in one place, with what to fix.
#include <QApplication>
#include <QCommandLineParser>
#include <QMessageBox>
#include <cstdio>

#include "PreviewWindow.h"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setApplicationName("thead-preview");
  QCommandLineParser cli;
  cli.setApplicationDescription("Type a sentence, see and hear the talent say it, and see why it looks as it does.");
  cli.addHelpOption();
  cli.addPositionalArgument("MODEL", "model folder (thead build-db)");
  cli.addOption({"text", "a sentence to synthesize at once", "TEXT"});
  cli.process(app);
  thead::app::PreviewWindow w;
  try {
    if (!cli.positionalArguments().isEmpty()) w.openModel(cli.positionalArguments().first().toStdString());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "thead-preview: %s\n", e.what());
    if (!qEnvironmentVariableIsSet("THEAD_NO_DIALOGS"))
      QMessageBox::critical(nullptr, "thead synthesis preview", QString::fromUtf8(e.what()));
    return 1;
  }
  w.show();
  if (cli.isSet("text")) {
    w.setText(cli.value("text"));
    w.synthesize();
  }
  return app.exec();
}
