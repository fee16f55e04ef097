// thead-examiner [SESSION [--sentence ID]] | thead-examiner --video V [--audio A] --labels L
// The examiner of audio, phonemes and video (thesis §2.5). Errors in opening are told here,
// in one place, with what to fix.
#include <QApplication>
#include <QCommandLineParser>
#include <QMessageBox>
#include <cstdio>

#include "ExaminerWindow.h"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setApplicationName("thead-examiner");
  QCommandLineParser cli;
  cli.setApplicationDescription(
      "Examine and correct the alignment of audio, phonemes and video of a recording session.");
  cli.addHelpOption();
  cli.addPositionalArgument("SESSION", "session folder");
  QCommandLineOption sentence("sentence", "sentence id to show first", "ID");
  QCommandLineOption video("video", "a video opened alone", "FILE");
  QCommandLineOption audio("audio", "its audio (default: the video's sound)", "FILE");
  QCommandLineOption labels("labels", "its labels (.phn, .TextGrid, ...)", "FILE");
  cli.addOptions({sentence, video, audio, labels});
  cli.process(app);
  thead::app::ExaminerWindow w;
  try {
    if (cli.isSet(video)) {
      if (!cli.isSet(labels)) throw std::runtime_error("--video needs --labels");
      w.openFiles(cli.value(video).toStdString(), cli.value(audio).toStdString(), cli.value(labels).toStdString());
    } else if (!cli.positionalArguments().isEmpty()) {
      w.openSession(cli.positionalArguments().first().toStdString());
      if (cli.isSet(sentence))
        for (int i = 0; i < w.sentenceCount(); ++i) {
          w.selectSentence(i);
          if (w.item().id == cli.value(sentence).toStdString()) break;
        }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "thead-examiner: %s\n", e.what());
    if (!qEnvironmentVariableIsSet("THEAD_NO_DIALOGS"))
      QMessageBox::critical(nullptr, "thead examiner", QString::fromUtf8(e.what()));
    return 1;
  }
  w.show();
  return app.exec();
}
