#pragma once
// Pictures of a scan and of a fit for the technician (thead scan info/fit --picture): the scan
// seen from the front of the head, the fitted head shaded, and the fitted head coloured by its
// distance to the scan with a scale bar in mm.

#include <filesystem>

#include "thead/mesh/Scan.h"
#include "thead/mesh/ScanFit.h"

namespace thead::app {

/// Six views of a scan (along +-x, +-y, +-z of its file) with its texture or shaded; written as
/// an image (PNG, JPEG...).
void writeScanViews(const mesh::Scan& scan, const std::filesystem::path& out);

/// The fit: scan, fitted head, residual colours (0 to scaleMm, grey where no scan is near).
void writeFitPicture(const mesh::Scan& scan, const mesh::ScanFitReport& fit, double scaleMm,
                     const std::filesystem::path& out);

}  // namespace thead::app
