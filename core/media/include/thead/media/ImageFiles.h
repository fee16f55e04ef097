#pragma once
// Image files for the tools compositors and painters use (OpenImageIO): samples with their alpha
// as RGBA at 8 or 16 bits (PNG, TIFF) or half float (OpenEXR), masks as one channel, and any
// image those tools write read back (a mask painted in Krita or GIMP). Our own intermediate PNGs
// stay with OpenCV; these are the files people open elsewhere.

#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace thead::core {

/// Bits per channel of a written file. OpenEXR files are always half float.
enum class ImageDepth { UInt8, UInt16 };

/// The file formats writeImageFile writes, by extension: ".png", ".tif"/".tiff", ".exr".
bool isImageFileFormat(const std::filesystem::path& path);

/// Writes pixels (8-bit BGR or grey) with an optional alpha (CV_8U, or CV_32F in 0..1, the
/// pixels' size; empty: none) as RGB(A) or Y(A), the format by the extension, atomically (a
/// partial file is never left under the name). The colours are not multiplied by the alpha; PNG
/// and TIFF files store them so (TIFF marked unassociated), OpenEXR multiplied, as it defines. Throws DataError for a
/// bad format or sizes, IoError naming the file when it cannot be written.
void writeImageFile(const std::filesystem::path& path, const cv::Mat& pixels, const cv::Mat& alpha = {},
                    ImageDepth depth = ImageDepth::UInt16);

/// An image read with OpenImageIO: CV_32F, values 0..1 (no colour conversion; PNG and TIFF
/// colours not multiplied by the alpha, OpenEXR's as stored, multiplied), the file's channels in
/// its order (R, G, B, A; grey; grey and alpha). Throws IoError naming the
/// file when it cannot be read.
struct ImageFile {
  cv::Mat pixels;
  int channels = 0;
  std::string format;  ///< OpenImageIO's format name ("png", "tiff", "openexr")
  int bitsPerChannel = 0;
  bool hasAlpha = false;  ///< the file marks its last channel as alpha
};
ImageFile readImageFile(const std::filesystem::path& path);

}  // namespace thead::core
