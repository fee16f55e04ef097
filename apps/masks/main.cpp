// thead-masks [MODEL] [--part P]: the alpha-mask contour editor (thesis §2.3.3). Errors in
// opening are told here, in one place, with what to fix.
#include <QApplication>
#include <QCommandLineParser>
#include <QMessageBox>
#include <cstdio>

#include "MaskWindow.h"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setApplicationName("thead-masks");
  QCommandLineParser cli;
  cli.setApplicationDescription("Look at a model's alpha masks over its samples, edit their contours, save them.");
  cli.addHelpOption();
  cli.addPositionalArgument("MODEL", "model folder (thead build-db)");
  cli.addOption({"part", "the part to edit first (mouth, eye-left, eye-right)", "PART", "mouth"});
  cli.process(app);
  thead::app::MaskWindow w;
  try {
    if (!cli.positionalArguments().isEmpty()) w.openModel(cli.positionalArguments().first().toStdString());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "thead-masks: %s\n", e.what());
    if (!qEnvironmentVariableIsSet("THEAD_NO_DIALOGS"))
      QMessageBox::critical(nullptr, "thead mask editor", QString::fromUtf8(e.what()));
    return 1;
  }
  if (w.hasModel() && cli.value("part") != "mouth") w.setPart(cli.value("part").toStdString());
  w.show();
  return app.exec();
}
