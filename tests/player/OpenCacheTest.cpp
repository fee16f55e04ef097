// TalkingHead::open keeps what it reads from a large model's catalog in the open cache
// (core/player/src/OpenCache.h, issue 30): opened from the cache, a model is the same as read
// from its catalog; an edit (by any program) is seen at the next open; a damaged cache file, or
// a catalog without the change token, is read from the catalog as before.
#include <cstdlib>
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>
#include <sqlite3.h>

#include "PlayerFixture.h"
#include "thead/database/ModelDatabase.h"
#include "thead/synthesis/UnitSelection.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

namespace {

/// Sets an environment variable for the test's lifetime.
class Env {
 public:
  Env(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    setenv(name, value.c_str(), 1);
  }
  ~Env() { old_ ? (void)setenv(name_, old_->c_str(), 1) : (void)unsetenv(name_); }
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

template <typename T>
bool sameBytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

void expectSameFrames(const std::vector<ModelFrame>& a, const std::vector<ModelFrame>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    const ModelFrame &x = a[i], &y = b[i];
    ASSERT_EQ(x.id, y.id);
    EXPECT_EQ(x.sentence, y.sentence);
    EXPECT_EQ(x.frame, y.frame);
    EXPECT_EQ(x.time, y.time);
    EXPECT_EQ(x.pose.rotationDeg, y.pose.rotationDeg);
    EXPECT_EQ(x.pose.translationMm, y.pose.translationMm);
    const double xs[] = {x.mouthWidthMm, x.upperLipMm, x.lowerLipMm, x.openingMm, x.eyeHeightMm, x.segmentPosition};
    const double ys[] = {y.mouthWidthMm, y.upperLipMm, y.lowerLipMm, y.openingMm, y.eyeHeightMm, y.segmentPosition};
    EXPECT_EQ(std::memcmp(xs, ys, sizeof xs), 0) << "frame " << x.id;  // NaN where NaN
    EXPECT_EQ(x.phoneme, y.phoneme);
    EXPECT_EQ(x.previous, y.previous);
    EXPECT_EQ(x.next, y.next);
    EXPECT_EQ(x.atCentre, y.atCentre);
    EXPECT_EQ(x.discarded, y.discarded);
    EXPECT_EQ(x.reason, y.reason);
  }
}

void expectSameSelection(const SelectionDatabase& a, const SelectionDatabase& b) {
  EXPECT_TRUE(sameBytes(a.frameId, b.frameId));
  EXPECT_TRUE(sameBytes(a.sequence, b.sequence));
  EXPECT_TRUE(sameBytes(a.frame, b.frame));
  EXPECT_TRUE(sameBytes(a.phoneme, b.phoneme));
  EXPECT_TRUE(sameBytes(a.opening, b.opening));
  EXPECT_EQ(a.sequenceNames, b.sequenceNames);
  EXPECT_TRUE(sameBytes(a.acoustics, b.acoustics));
  EXPECT_EQ(a.acousticMean, b.acousticMean);
  EXPECT_EQ(a.acousticScale, b.acousticScale);
  EXPECT_EQ(a.fps, b.fps);
  EXPECT_EQ(a.featureCount, b.featureCount);
  EXPECT_TRUE(sameBytes(a.features, b.features));
  EXPECT_EQ(std::memcmp(&a.distances, &b.distances, sizeof a.distances), 0);
  ASSERT_EQ(a.lists.size(), b.lists.size());
  for (size_t l = 0; l < a.lists.size(); ++l) {
    EXPECT_EQ(a.lists[l].entries, b.lists[l].entries);
    EXPECT_EQ(a.lists[l].contexts, b.lists[l].contexts);
    EXPECT_EQ(a.lists[l].groupStart, b.lists[l].groupStart);
    EXPECT_EQ(a.lists[l].groupEntries, b.lists[l].groupEntries);
  }
  EXPECT_EQ(a.contexts, b.contexts);
  EXPECT_EQ(a.listOf, b.listOf);
  EXPECT_EQ(a.visemeLevel, b.visemeLevel);
  EXPECT_EQ(a.contextNl, b.contextNl);
  EXPECT_EQ(a.contextNr, b.contextNr);
  for (size_t l = 0; l < 3; ++l) EXPECT_EQ(a.contextOpening[l], b.contextOpening[l]) << "level " << l;
}

/// The model opened with the cache turned off: read from its catalog.
TalkingHead fromCatalog(const fs::path& model, const HeadModel& head) {
  Env off("THEAD_OPEN_CACHE", "off");
  return TalkingHead::open(model, head);
}

void expectSameHead(const TalkingHead& cached, const TalkingHead& read) {
  expectSameFrames(cached.frames(), read.frames());
  expectSameSelection(cached.selection(), read.selection());
  ASSERT_EQ(cached.expressions().size(), read.expressions().size());
  for (size_t i = 0; i < read.expressions().size(); ++i)
    expectSameFrames(cached.expressions()[i].frames, read.expressions()[i].frames);
  std::vector<Phoneme> target;
  for (size_t e = 0; e < 60 && e < read.selection().size(); ++e)
    target.push_back(static_cast<Phoneme>(read.selection().phoneme[e]));
  const SelectionResult x = selectUnits(cached.selection(), target, SelectionOptions{});
  const SelectionResult y = selectUnits(read.selection(), target, SelectionOptions{});
  ASSERT_EQ(x.path.size(), y.path.size());
  for (size_t i = 0; i < x.path.size(); ++i) EXPECT_EQ(x.path[i].entry, y.path[i].entry);
  EXPECT_EQ(x.totalCost, y.totalCost);
}

}  // namespace

TEST(OpenCache, AModelOpenedFromTheCacheIsTheModelItsCatalogGivesAndAnEditIsSeenAtTheNextOpen) {
  test::Fixture& f = test::fixture();
  const fs::path model = f.dir.path() / "cached-model";
  fs::remove_all(model);
  fs::copy(f.model, model, fs::copy_options::recursive);
  const Env dir("THEAD_CACHE_DIR", (f.dir.path() / "cache").string());
  const Env small("THEAD_OPEN_CACHE_MIN_FRAMES", "0");  // the fixture is small: cache it anyway
  ASSERT_TRUE(ModelDatabase::open(model).changeToken().has_value()) << "a model built now has the change token";

  const fs::path file = f.dir.path() / "cache";
  (void)TalkingHead::open(model, f.head);  // reads the catalog, keeps it
  size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(file)) files += e.is_regular_file() ? 1 : 0;
  ASSERT_EQ(files, 1u) << "one cache file for the model";
  {
    const TalkingHead cached = TalkingHead::open(model, f.head);
    expectSameHead(cached, fromCatalog(model, f.head));
  }
  // An edit by another program: the token changes, the next open reads the catalog again.
  {
    ModelDatabase db = ModelDatabase::open(model);
    const std::string s = db.sentences().front().id;
    const int64_t before = *db.changeToken();
    db.discard(s, FrameRange{0, 10}, "test");
    EXPECT_NE(*db.changeToken(), before);
  }
  const TalkingHead edited = TalkingHead::open(model, f.head);
  const TalkingHead read = fromCatalog(model, f.head);
  EXPECT_EQ(edited.frames().size() + 11, f.th->frames().size());
  expectSameHead(edited, read);
  expectSameHead(TalkingHead::open(model, f.head), read);  // kept anew, read from the cache
}

TEST(OpenCache, ADamagedCacheFileOrACatalogWithoutTheTokenIsReadFromTheCatalog) {
  test::Fixture& f = test::fixture();
  const fs::path model = f.dir.path() / "damaged-model";
  fs::remove_all(model);
  fs::copy(f.model, model, fs::copy_options::recursive);
  const fs::path cacheDir = f.dir.path() / "cache-damaged";
  const Env dir("THEAD_CACHE_DIR", cacheDir.string());
  const Env small("THEAD_OPEN_CACHE_MIN_FRAMES", "0");
  (void)TalkingHead::open(model, f.head);
  fs::path file;
  for (const auto& e : fs::recursive_directory_iterator(cacheDir))
    if (e.is_regular_file()) file = e.path();
  ASSERT_FALSE(file.empty());
  const TalkingHead read = fromCatalog(model, f.head);
  const auto size = fs::file_size(file);
  for (const std::string how : {"truncated", "scribbled", "empty"}) {
    if (how == "truncated") fs::resize_file(file, size / 2);
    if (how == "empty") fs::resize_file(file, 0);
    if (how == "scribbled") {
      std::fstream io(file, std::ios::in | std::ios::out | std::ios::binary);
      io.seekp(static_cast<std::streamoff>(size / 3));
      const std::string junk(4096, '\xff');
      io.write(junk.data(), static_cast<std::streamsize>(junk.size()));
    }
    expectSameHead(TalkingHead::open(model, f.head), read);  // and kept anew
    EXPECT_EQ(fs::file_size(file), size) << how;
  }
  // A catalog without the token (built before it): never cached.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((model / ModelDatabase::kCatalogName).c_str(), &db), SQLITE_OK);
  std::string drop;
  {
    sqlite3_stmt* q = nullptr;
    sqlite3_prepare_v2(db, "SELECT name FROM sqlite_schema WHERE type = 'trigger' AND name LIKE 'catalog_change_%'", -1,
                       &q, nullptr);
    while (sqlite3_step(q) == SQLITE_ROW)
      drop += "DROP TRIGGER \"" + std::string(reinterpret_cast<const char*>(sqlite3_column_text(q, 0))) + "\";";
    sqlite3_finalize(q);
  }
  drop += "DROP TABLE catalog_change;";
  ASSERT_EQ(sqlite3_exec(db, drop.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  fs::remove_all(cacheDir);
  EXPECT_FALSE(ModelDatabase::open(model).changeToken().has_value());
  expectSameHead(TalkingHead::open(model, f.head), read);
  EXPECT_FALSE(fs::exists(cacheDir));
}
