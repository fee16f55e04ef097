// The fuzz targets replayed in the normal test suite (THEAD_FUZZ_REPLAY): every seed of
// corpus/NAME and every input that once made a finding (regressions/NAME) goes through its
// target; a reader may only accept it or refuse it with a core::Error (FuzzSupport.h: anything
// else aborts). The findings are also checked for the clear error they now give.
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <sqlite3.h>

#include "FuzzSupport.h"
#include "thead/analysis/FaceTrack.h"
#include "thead/base/Error.h"
#include "thead/database/ModelDatabase.h"
#include "thead/geometry/Camera.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/Audio.h"
#include "thead/media/VideoIndex.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/mesh/ScanIo.h"
#include "thead/player/VisualProsody.h"
#include "thead/service/HelpDesk.h"
#include "thead/session/Session.h"
#include "thead/synthesis/SearchSettings.h"

namespace fs = std::filesystem;
using namespace thead;

namespace thead::fuzz {

std::map<std::string, Target>& registry() {
  static std::map<std::string, Target> targets;
  return targets;
}

int registerTarget(const char* name, Target target) {
  registry()[name] = target;
  return 0;
}

}  // namespace thead::fuzz

namespace {

const fs::path kFuzzDir = THEAD_FUZZ_DIR;
constexpr size_t kTargets = 23;  // tests/fuzz/CMakeLists.txt

std::string bytesOf(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs every file of dir through the target; returns how many.
int replay(fuzz::Target target, const fs::path& dir) {
  int n = 0;
  if (!fs::is_directory(dir)) return 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string b = bytesOf(e.path());
    SCOPED_TRACE(e.path().string());
    target(reinterpret_cast<const uint8_t*>(b.data()), b.size());
    ++n;
  }
  return n;
}

/// The refusal a reader gives a finding's input: its message, or "" when it took it.
template <class F>
std::string refusal(F&& read) {
  try {
    read();
  } catch (const core::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(FuzzReplay, EveryTargetRunsItsSeedsAndPastFindingsClean) {
  EXPECT_EQ(fuzz::registry().size(), kTargets) << "a target of tests/fuzz left out of the replay";
  for (const auto& [name, target] : fuzz::registry()) {
    const int seeds = replay(target, kFuzzDir / "corpus" / name);
    const int findings = replay(target, kFuzzDir / "regressions" / name);
    std::printf("fuzz_%s: %d seeds, %d past findings replayed\n", name.c_str(), seeds, findings);
    EXPECT_GT(seeds, 0) << name << " has no seeds in tests/fuzz/corpus/" << name;
  }
}

TEST(FuzzReplay, AnObjVertexWithoutCoordinatesIsRefusedWithItsLine) {
  // OpenMesh's reader overran its arrays on it (heap-buffer-overflow under ASan).
  const fs::path dir = fuzz::scratch() / "obj-finding";
  fs::create_directories(dir);
  for (const auto& e : fs::directory_iterator(THEAD_FUZZ_GENERIC_HEAD))
    fs::copy_file(e.path(), dir / e.path().filename(), fs::copy_options::overwrite_existing);
  fs::copy_file(kFuzzDir / "regressions/head_obj/vertex-without-coordinates.obj", dir / "mouth.obj",
                fs::copy_options::overwrite_existing);
  const std::string why = refusal([&] { mesh::readHeadModel(dir); });
  std::printf("%s\n", why.c_str());
  EXPECT_NE(why.find("mouth.obj:76"), std::string::npos) << why;
  EXPECT_NE(why.find("three numbers"), std::string::npos) << why;
}

TEST(FuzzReplay, AFaceTrackFrameThatIsNotAWholeNumberIsRefused) {
  // Its NaN frame number was cast to an integer (undefined behaviour under UBSan).
  const std::string why =
      refusal([] { core::readFaceTrackCsv(kFuzzDir / "regressions/face_track/nan-frame-number.csv"); });
  EXPECT_NE(why.find("not a whole number"), std::string::npos) << why;
}

TEST(FuzzReplay, AMotionLibraryThatIsNotAnObjectIsRefused) {
  // nlohmann's type_error escaped the reader, past its error handling.
  const std::string why =
      refusal([] { core::MotionLibrary::read(kFuzzDir / "regressions/motion_library/not-an-object.json"); });
  EXPECT_NE(why.find("not a motion library"), std::string::npos) << why;
}

TEST(FuzzReplay, AnimationParametersWhoseFormatIsANumberAreRefused) {
  // nlohmann's type_error escaped the help-desk client's reader (value("format", "") of a number).
  const std::string why = refusal(
      [] { core::parseAnimationParams(bytesOf(kFuzzDir / "regressions/animation_params/format-a-number.json")); });
  EXPECT_NE(why.find("malformed animation parameters"), std::string::npos) << why;
}

TEST(FuzzReplay, ACalibrationWithAWidthNoIntegerHoldsIsRefused) {
  // nlohmann's get<int>() cast 1e60 to int (undefined behaviour under UBSan); jsonWhole refuses it.
  const std::string why = refusal([] { core::readCalibration(kFuzzDir / "regressions/calibration/huge-width.json"); });
  std::printf("%s\n", why.c_str());
  EXPECT_NE(why.find("huge-width.json"), std::string::npos) << why;
  EXPECT_NE(why.find("out of range"), std::string::npos) << why;
}

TEST(FuzzReplay, ASettingsFileWhoseFormatIsNotAStringIsRefused) {
  // nlohmann's value("format", "") threw a type_error past the reader's checks.
  const std::string why = refusal([] {
    core::SearchSettings s;
    core::readSearchSettings(kFuzzDir / "regressions/search_settings/format-not-a-string.json", s);
  });
  EXPECT_NE(why.find("not a search settings file"), std::string::npos) << why;
}

TEST(Limits, FilesThatAskForTooMuchAreRefusedBeforeMemoryIsSpent) {
  // A TextGrid tier claiming a billion intervals.
  std::string tg = bytesOf(kFuzzDir / "corpus/labels/a-TextGrid").substr(1);
  const size_t at = tg.find("intervals: size = ");
  ASSERT_NE(at, std::string::npos);
  tg.replace(at, tg.find('\n', at) - at, "intervals: size = 1000000000");
  const fs::path big = fuzz::writeScratch("billion.TextGrid", tg);
  std::string why = refusal([&] { core::readLabels(big); });
  std::printf("%s\n", why.c_str());
  EXPECT_NE(why.find("billion.TextGrid:"), std::string::npos) << why;
  // JSON nested a hundred thousand deep (a recursive parser would overflow its stack).
  const std::string deep =
      "{\"format\": \"thead-session\", \"x\": " + std::string(100000, '[') + std::string(100000, ']') + "}";
  fuzz::writeScratch("deep/session.json", deep);
  why = refusal([] { core::Session::open(fuzz::scratch() / "deep"); });
  EXPECT_NE(why.find("session.json"), std::string::npos) << why;
  // A WAV header claiming 4 GB of samples over a file of 100 bytes.
  std::string wav = "RIFF";
  auto u32 = [&](uint32_t v) {
    for (int k = 0; k < 4; ++k) wav += static_cast<char>((v >> (8 * k)) & 0xff);
  };
  auto u16 = [&](uint16_t v) { wav += static_cast<char>(v & 0xff), wav += static_cast<char>(v >> 8); };
  u32(0xFFFFFFF0), wav += "WAVEfmt ", u32(16), u16(1), u16(1), u32(16000), u32(32000), u16(2), u16(16);
  wav += "data", u32(0xFFFFFFE0), wav += std::string(100, '\0');
  const fs::path huge = fuzz::writeScratch("huge.wav", wav);
  try {
    const core::AudioBuffer a = core::readAudioFile(huge);
    EXPECT_LE(a.samples.size(), 100u) << "only the samples the file holds";
  } catch (const core::Error& e) {
    std::printf("%s\n", e.what());  // or refused: either way no 4 GB
  }
}

TEST(FuzzReplay, ASessionWithANumberTooBigForADoubleIsRefused) {
  // nlohmann's parser throws out_of_range (not parse_error) for 1e999: it escaped Session::open.
  fuzz::writeScratch("overflow/session.json", bytesOf(kFuzzDir / "regressions/session/number-overflow.json"));
  const std::string why = refusal([] { core::Session::open(fuzz::scratch() / "overflow"); });
  std::printf("%s\n", why.c_str());
  EXPECT_NE(why.find("not valid JSON"), std::string::npos) << why;
  EXPECT_NE(why.find("session.json"), std::string::npos) << why;
}

TEST(FuzzReplay, ASessionWhoseFrameCountIsNoWholeNumberIsRefused) {
  // "frames": 879999999999999999999 read as an int64 by nlohmann's value() (a double cast out of
  // range: UBSan, found by a 10M-execution run).
  fuzz::writeScratch("frames/session.json", bytesOf(kFuzzDir / "regressions/session/frames-out-of-range.json"));
  const std::string why = refusal([] { core::Session::open(fuzz::scratch() / "frames"); });
  std::printf("%s\n", why.c_str());
  EXPECT_NE(why.find("out of range"), std::string::npos) << why;
  EXPECT_NE(why.find("session.json"), std::string::npos) << why;
}

TEST(FuzzReplay, AVideoIndexClaimingMoreFramesThanItHoldsIsRebuiltNotReserved) {
  // It asked for 8e15 frames' worth of memory before reading one.
  EXPECT_FALSE(core::VideoIndex::load(kFuzzDir / "regressions/video_index/huge-frame-count.thmap").has_value());
}

namespace {

/// A fresh copy of the fuzz targets' tiny model (tests/fuzz/data/tiny-model), the catalog
/// changed by `sql` (run with SQLite's shell-less API); returns its folder.
fs::path damagedTinyModel(const std::string& name, const std::string& sql) {
  const fs::path dir = fuzz::scratch() / name;
  fs::remove_all(dir);
  fs::copy(kFuzzDir / "data/tiny-model", dir, fs::copy_options::recursive);
  if (!sql.empty()) {
    sqlite3* db = nullptr;
    EXPECT_EQ(sqlite3_open((dir / "catalog.sqlite").c_str(), &db), SQLITE_OK);
    char* err = nullptr;
    EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
    sqlite3_free(err);
    sqlite3_close(db);
  }
  return dir;
}

}  // namespace

TEST(FuzzReplay, TheTinyModelReadsAndItsDamageIsToldWithTheFile) {
  {
    // The seed itself: every sample decodes.
    const core::ModelDatabase db = core::ModelDatabase::open(damagedTinyModel("pristine", ""));
    EXPECT_TRUE(db.checkIntegrity().empty());
    for (const auto& f : db.frames()) ASSERT_TRUE(db.sample("mouth", f.id).has_value());
  }
  // What the catalog target found: a negative sample size (a span of 2^64 bytes copied: a
  // crash), a key frame outside the index (both in version 1's sample rows; their analogues in
  // version 2's blocks: a count or a last frame that disagrees with the blob, a place past the
  // archive), a part as large as a billion pixels, JSON in the catalog that nlohmann refuses (its
  // exceptions escaped), a mask image outside the model.
  const std::pair<const char*, const char*> cases[] = {
      {"UPDATE sample_blocks SET samples = samples + 1 WHERE part = 'mouth'", "sample block of \"mouth\""},
      {"UPDATE sample_blocks SET last_frame = last_frame + 5 WHERE part = 'mouth'", "sample block of \"mouth\""},
      {"UPDATE sample_blocks SET first_offset = 9223372036854775000 WHERE part = 'mouth'", "out of range"},
      {"UPDATE sample_blocks SET first_offset = 100000 WHERE part = 'mouth'", "shorter than its index"},
      {"UPDATE sample_blocks SET first_frame = -9223372036854775807, last_frame = 9223372036854775807",
       "frame ids are out of range"},
      {"UPDATE parts SET width = 1000000000 WHERE name = 'mouth'", "part \"mouth\" is damaged (size 1000000000x"},
      {"UPDATE masks SET inner_contour = '[[1e999]]'", "mask's contours in the catalog are malformed"},
      {"UPDATE masks SET png = '../../../etc/passwd'", "is not in the model's masks folder"},
      {"UPDATE meta SET value = '{\"fx\": \"wide\"}' WHERE key = 'camera'", "the model's camera is not readable"},
  };
  int n = 0;
  for (const auto& [sql, told] : cases) {
    const fs::path dir = damagedTinyModel("damaged-" + std::to_string(n++), sql);
    const std::string why = refusal([&] {
      const core::ModelDatabase db = core::ModelDatabase::open(dir);
      (void)db.camera();
      for (const auto& m : db.masks()) (void)db.maskAlpha(m.part);
      for (const auto& f : db.frames()) (void)db.sample("mouth", f.id);
    });
    std::printf("%s\n  -> %s\n", sql, why.c_str());
    EXPECT_NE(why.find(told), std::string::npos) << sql << ": " << why;
    EXPECT_EQ(why.find(dir.string()), 0u) << "names the model's file: " << why;
  }
  // A history entry whose record is not JSON: undo says which entry, and the model is as it was.
  {
    const fs::path dir = damagedTinyModel(
        "history",
        "INSERT INTO history(time, operation, description, params, undo) VALUES ('t', 'discard', 'd', '{', '[')");
    core::ModelDatabase db = core::ModelDatabase::open(dir);
    const std::string why = refusal([&] { db.undo(); });
    EXPECT_NE(why.find("history entry 1 is damaged"), std::string::npos) << why;
    EXPECT_FALSE(db.history().front().undone);
  }
}

TEST(FuzzReplay, APlyElementNamedLikeNoneIsAScanWithoutVerticesNotACrash) {
  // PCL's PLY reader crashed on it (an element ",vertex"); the project's reader names what lacks.
  const std::string bytes = bytesOf(kFuzzDir / "regressions/mesh/ply-element-named-comma-vertex").substr(1);
  const std::string why = refusal([&] { mesh::readScanFromMemory(bytes, "scan.ply"); });
  EXPECT_NE(why.find("scan.ply"), std::string::npos) << why;
  EXPECT_NE(why.find("no vertex element"), std::string::npos) << why;
}

TEST(FuzzReplay, AFaceIndexNoIntegerHoldsIsToldAsItWasWritten) {
  // An ASCII PLY face naming vertex 4.4e112: its message cast it to an integer (undefined
  // behaviour under UBSan).
  const std::string bytes = bytesOf(kFuzzDir / "regressions/mesh/ply-face-index-beyond-int64").substr(1);
  const std::string why = refusal([&] { mesh::readScanFromMemory(bytes, "scan.ply"); });
  EXPECT_NE(why.find("names vertex 4.44"), std::string::npos) << why;
}

TEST(FuzzReplay, AnObjCornerWithoutItsVertexIsRefusedWithItsLine) {
  // "f //1 3//1": the first corner named only a normal; the reader indexed an empty table.
  const std::string bytes = bytesOf(kFuzzDir / "regressions/mesh/obj-corner-without-vertex").substr(1);
  const std::string why = refusal([&] { mesh::readScanFromMemory(bytes, "scan.obj"); });
  EXPECT_NE(why.find("scan.obj:"), std::string::npos) << why;
  EXPECT_NE(why.find("names no vertex"), std::string::npos) << why;
}
