// thead probe VIDEO | thead frame VIDEO N -o OUT.png
#include <cstdio>

#include <opencv2/imgcodecs.hpp>

#include "Commands.h"
#include "thead/base/Error.h"
#include "thead/media/Probe.h"

namespace thead::app {

void addMediaCommands(CLI::App& app, CommandRun& run) {
  auto video = std::make_shared<std::string>();
  auto indexDir = std::make_shared<std::string>();
  CLI::App* p = app.add_subcommand("probe", "Show what a media file holds: frames, rate, size, duration, audio");
  p->add_option("VIDEO", *video, "video file, image folder or image pattern (frames/%05d.png)")->required();
  p->add_option("--index-dir", *indexDir, "keep frame indexes here (default: beside the video)");
  p->callback([video, indexDir, &run] {
    run = [video, indexDir] {
      core::VideoReaderOptions o;
      o.indexDir = *indexDir;
      std::printf("%s", core::describe(core::probeMedia(*video, o)).c_str());
      return 0;
    };
  });

  struct FrameArgs {
    std::string video, out, indexDir;
    int64_t n = 0;
  };
  auto fa = std::make_shared<FrameArgs>();
  CLI::App* f = app.add_subcommand("frame", "Write frame N (0-based, display order) of a video as an image");
  f->add_option("VIDEO", fa->video, "video file, image folder or image pattern")->required();
  f->add_option("N", fa->n, "frame number, 0-based")->required();
  f->add_option("-o,--output", fa->out, "image to write (PNG, JPEG, ...)")->required();
  f->add_option("--index-dir", fa->indexDir, "keep frame indexes here (default: beside the video)");
  f->callback([fa, &run] {
    run = [fa] {
      core::VideoReaderOptions o;
      o.indexDir = fa->indexDir;
      auto reader = core::VideoReader::open(fa->video, o);
      cv::Mat img = reader->frame(fa->n);
      bool ok = false;
      try {
        ok = cv::imwrite(fa->out, img);
      } catch (const cv::Exception&) {
      }
      if (!ok)
        throw core::IoError("cannot write the image (unknown extension or unwritable folder)",
                            core::ErrorContext::inFile(fa->out));
      std::printf("frame %lld of %lld (%dx%d) written to %s\n", static_cast<long long>(fa->n),
                  static_cast<long long>(reader->frameCount()), img.cols, img.rows, fa->out.c_str());
      return 0;
    };
  });
}

}  // namespace thead::app
