#include "thead/media/ImageFiles.h"

#include <algorithm>
#include <system_error>
#include <vector>

#include <OpenImageIO/imageio.h>

#include "thead/base/Error.h"

namespace thead::core {

namespace fs = std::filesystem;

namespace {

std::string lowerExtension(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

}  // namespace

bool isImageFileFormat(const fs::path& path) {
  const std::string e = lowerExtension(path);
  return e == ".png" || e == ".tif" || e == ".tiff" || e == ".exr";
}

void writeImageFile(const fs::path& path, const cv::Mat& pixels, const cv::Mat& alpha, ImageDepth depth) {
  if (!isImageFileFormat(path))
    throw DataError("write images as .png, .tif or .exr (got \"" + path.extension().string() + "\")",
                    ErrorContext::inFile(path));
  if (pixels.empty() || pixels.depth() != CV_8U || (pixels.channels() != 1 && pixels.channels() != 3))
    throw DataError("an image to write is 8-bit grey or BGR", ErrorContext::inFile(path));
  if (!alpha.empty() && (alpha.size() != pixels.size() || alpha.channels() != 1))
    throw DataError("the alpha to write is one channel of the picture's size", ErrorContext::inFile(path));
  const int colours = pixels.channels(), n = colours + (alpha.empty() ? 0 : 1);
  // Interleaved float, RGB(A) or Y(A), 0..1.
  std::vector<float> data(static_cast<size_t>(pixels.total()) * n);
  for (int y = 0; y < pixels.rows; ++y)
    for (int x = 0; x < pixels.cols; ++x) {
      float* d = &data[(static_cast<size_t>(y) * pixels.cols + x) * n];
      if (colours == 3) {
        const cv::Vec3b& p = pixels.at<cv::Vec3b>(y, x);
        d[0] = p[2] / 255.0f, d[1] = p[1] / 255.0f, d[2] = p[0] / 255.0f;
      } else {
        d[0] = pixels.at<uint8_t>(y, x) / 255.0f;
      }
      if (!alpha.empty())
        d[colours] =
            alpha.depth() == CV_32F ? std::clamp(alpha.at<float>(y, x), 0.0f, 1.0f) : alpha.at<uint8_t>(y, x) / 255.0f;
    }
  const bool exr = lowerExtension(path) == ".exr";
  if (exr && !alpha.empty())  // OpenEXR's colours are multiplied by the alpha (associated)
    for (size_t i = 0; i < data.size(); i += n)
      for (int c = 0; c < colours; ++c) data[i + c] *= data[i + colours];
  const OIIO::TypeDesc type =
      exr ? OIIO::TypeDesc::HALF : (depth == ImageDepth::UInt16 ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8);
  OIIO::ImageSpec spec(pixels.cols, pixels.rows, n, type);
  if (colours == 3)
    spec.channelnames =
        alpha.empty() ? std::vector<std::string>{"R", "G", "B"} : std::vector<std::string>{"R", "G", "B", "A"};
  else
    spec.channelnames = alpha.empty() ? std::vector<std::string>{"Y"} : std::vector<std::string>{"Y", "A"};
  spec.alpha_channel = alpha.empty() ? -1 : colours;
  // PNG and TIFF get the colours as they are, not multiplied by the alpha (TIFF marked so).
  if (!alpha.empty() && !exr) spec.attribute("oiio:UnassociatedAlpha", 1);
  spec.attribute("Software", "thead");
  // Written beside the file and renamed: a reader never sees half a file.
  std::error_code ec;
  if (path.has_parent_path() && !fs::is_directory(path.parent_path(), ec) &&
      !fs::create_directories(path.parent_path(), ec))
    throw IoError("can't make the image's folder: " + ec.message(), ErrorContext::inFile(path));
  const fs::path tmp = path.parent_path() / (".partial-" + path.filename().string());
  auto out = OIIO::ImageOutput::create(tmp.string());
  if (!out) throw IoError("no image writer for this file: " + OIIO::geterror(), ErrorContext::inFile(path));
  if (!out->open(tmp.string(), spec) || !out->write_image(OIIO::TypeDesc::FLOAT, data.data()) || !out->close()) {
    const std::string why = out->geterror();
    fs::remove(tmp, ec);
    throw IoError("can't write the image: " + why, ErrorContext::inFile(path));
  }
  fs::rename(tmp, path, ec);
  if (ec) throw IoError("can't write the image: " + ec.message(), ErrorContext::inFile(path));
}

ImageFile readImageFile(const fs::path& path) {
  if (!fs::exists(path)) throw IoError("no such image", ErrorContext::inFile(path));
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);  // colours as stored, not multiplied by the alpha
  auto in = OIIO::ImageInput::open(path.string(), &config);
  if (!in) throw IoError("can't read the image: " + OIIO::geterror(), ErrorContext::inFile(path));
  const OIIO::ImageSpec& spec = in->spec();
  ImageFile f;
  f.channels = std::min(spec.nchannels, 4);
  f.format = in->format_name();
  f.bitsPerChannel = static_cast<int>(spec.format.size() * 8);
  f.hasAlpha = spec.alpha_channel >= 0;
  f.pixels = cv::Mat(spec.height, spec.width, CV_32FC(f.channels));
  if (!in->read_image(0, 0, 0, f.channels, OIIO::TypeDesc::FLOAT, f.pixels.data)) {
    const std::string why = in->geterror();
    throw IoError("can't read the image: " + why, ErrorContext::inFile(path));
  }
  in->close();
  return f;
}

}  // namespace thead::core
