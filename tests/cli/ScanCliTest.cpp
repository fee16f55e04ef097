// thead scan as a technician uses it: a synthetic scan with its truth, and the Cyberware scan,
// through info, landmarks, fit and model check; pictures left in build/screenshots; bad files
// told in one line naming the file.
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "TestSupport.h"

using thead::test::runCommand;
using thead::test::TempDir;

namespace {
std::string cli(const std::string& args) { return std::string("'") + THEAD_CLI + "' " + args; }
std::string q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

std::filesystem::path screenshot(const std::string& name) {
  const auto d = std::filesystem::path(THEAD_BINARY_DIR) / "screenshots";
  std::filesystem::create_directories(d);
  return d / name;
}

/// The fit's report (--report) as JSON.
nlohmann::json report(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

constexpr double kSyntheticMeanMm = 0.6;  // scan -> fit with 0.5 mm noise (measured 0.45)
constexpr double kCyberwareMeanMm = 1.0;  // measured 0.54
}  // namespace

TEST(ScanCli, EveryScanCommandHasHelp) {
  for (const char* c : {"scan info", "scan landmarks", "scan fit", "scan synth", "session head"}) {
    auto r = runCommand(cli(std::string(c) + " --help"));
    EXPECT_EQ(r.status, 0) << c;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << c;
  }
}

TEST(ScanCli, ASyntheticScanIsFittedFromItsTrueLandmarksAndTheHeadChecks) {
  TempDir dir;
  auto r = runCommand(cli("scan synth -o " + q(dir / "s.ply") + " --points 60000 --seed 3 --landmarks " +
                          q(dir / "truth.json") + " --truth " + q(dir / "truth-head")));
  ASSERT_EQ(r.status, 0) << r.output;
  r = runCommand(cli("scan info " + q(dir / "s.ply")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("PLY binary little-endian"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("millimetres"), std::string::npos) << r.output;
  r = runCommand(cli("scan fit " + q(dir / "s.ply") + " --landmarks " + q(dir / "truth.json") + " -o " +
                     q(dir / "head") + " --report " + q(dir / "fit.json") + " --picture " +
                     q(screenshot("scan-fit-synthetic.png"))));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = report(dir / "fit.json");
  EXPECT_LE(j["distance_mm"]["mean"].get<double>(), kSyntheticMeanMm) << r.output;
  for (const auto& l : j["landmarks"]) EXPECT_LE(l["fitted_mm"].get<double>(), 1.0) << l.dump();
  r = runCommand(cli("model check " + q(dir / "head")));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("valid"), std::string::npos) << r.output;
  cv::Mat pic = cv::imread(screenshot("scan-fit-synthetic.png").string());
  EXPECT_GT(pic.cols, 1000);
}

TEST(ScanCli, TheCyberwareScanFromItsProposalsToAHeadThatChecks) {
  THEAD_REQUIRE_SHARED_DATA(scan, "scans/fran_cut.vtk");
  TempDir dir;
  auto r = runCommand(cli("scan info " + q(scan) + " --picture " + q(screenshot("scan-info-cyberware.png"))));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("2205 points, 4224 triangles"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("metres"), std::string::npos) << r.output;
  r = runCommand(cli("scan landmarks " + q(scan) + " -o " + q(dir / "l.csv")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("15 landmarks proposed"), std::string::npos) << r.output;
  r = runCommand(cli("scan fit " + q(scan) + " --landmarks " + q(dir / "l.csv") + " -o " + q(dir / "head") +
                     " --report " + q(dir / "fit.json") + " --picture " + q(screenshot("scan-fit-cyberware.png"))));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_LE(report(dir / "fit.json")["distance_mm"]["mean"].get<double>(), kCyberwareMeanMm) << r.output;
  EXPECT_EQ(runCommand(cli("model check " + q(dir / "head"))).status, 0);
}

TEST(ScanCli, BadScansAndLandmarksAreOneLineNamingTheFile) {
  TempDir dir;
  thead::test::writeBytes(dir / "cut.ply",
                          "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\n"
                          "property float y\nproperty float z\nend_header\n0123456789");
  auto r = runCommand(cli("scan info " + q(dir / "cut.ply")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("cut.ply:3: the file declares 1000 vertex entries but is too short"), std::string::npos)
      << r.output;
  r = runCommand(cli("scan info " + q(dir / "cut.ply") + " --units furlongs"));
  EXPECT_NE(r.output.find("unknown --units"), std::string::npos) << r.output;
  ASSERT_EQ(runCommand(cli("scan synth -o " + q(dir / "s.obj") + " --points 5000")).status, 0);
  thead::test::writeBytes(dir / "l.csv",
                          "name,x,y,z\nnose-tip,0,0,0\near-lobe,1,2,3\nmouth-left,1,1,1\nmouth-right,2,2,2\n");
  r = runCommand(cli("scan fit " + q(dir / "s.obj") + " --landmarks " + q(dir / "l.csv") + " -o " + q(dir / "head")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("\"ear-lobe\" is not a landmark"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "head"));
}

TEST(ScanCli, AFittedHeadInTheSessionIsTheOneAnalysisAndTheModelUse) {
  TempDir dir;
  thead::test::writeBytes(dir / "s.txt", "Bin blue at f two now.\n");
  auto rec = runCommand(cli("talent record -o " + q(dir / "t") + " --text-file " + q(dir / "s.txt") +
                            " --size 320x240 --fps 25 --seed 3"));
  ASSERT_EQ(rec.status, 0) << rec.output;
  // A head fitted to a scan of a slightly different head, put where the session keeps its head.
  ASSERT_EQ(runCommand(cli("scan synth -o " + q(dir / "scan.ply") + " --points 40000 --deformation-mm 2 --landmarks " +
                           q(dir / "l.json")))
                .status,
            0);
  auto f = runCommand(
      cli("scan fit " + q(dir / "scan.ply") + " --landmarks " + q(dir / "l.json") + " -o " + q(dir / "t/head")));
  ASSERT_EQ(f.status, 0) << f.output;
  ASSERT_EQ(runCommand(cli("analyze-train " + q(dir / "t"))).status, 0);
  auto an = runCommand(cli("analyze " + q(dir / "t")));
  ASSERT_EQ(an.status, 0) << an.output;
  EXPECT_NE(an.output.find("head: scan ("), std::string::npos) << an.output;
  auto b = runCommand(cli("build-db " + q(dir / "t") + " -o " + q(dir / "m")));
  ASSERT_EQ(b.status, 0) << b.output;
  EXPECT_NE(b.output.find("head: scan ("), std::string::npos) << b.output;
  auto check = runCommand(cli("model check " + q(dir / "m/head")));
  EXPECT_NE(check.output.find("head model \"scan\""), std::string::npos) << check.output;
  // Without a scan: the head from the analysed recordings (the virtual talent is the generic
  // head, so its points stay within the analysis' error of the generic ones).
  auto h = runCommand(cli("session head " + q(dir / "t") + " -o " + q(dir / "from-recordings")));
  ASSERT_EQ(h.status, 0) << h.output;
  EXPECT_NE(h.output.find("reprojection error"), std::string::npos) << h.output;
  EXPECT_EQ(runCommand(cli("model check " + q(dir / "from-recordings"))).status, 0);
  auto none = runCommand(cli("session head " + q(dir / "nowhere")));
  EXPECT_NE(none.status, 0);
}
