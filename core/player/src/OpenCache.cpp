#include "thead/player/OpenCache.h"

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <system_error>
#include <type_traits>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "thead/base/CacheDir.h"
#include "thead/phonetics/VisemeHierarchy.h"

namespace thead::core::opencache {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'T', 'H', 'O', 'P', 'E', 'N', 'C', '1'};
/// What the file holds and how: raise it whenever ModelDatabase::frames(),
/// SelectionDatabase::fromModel or the layout below change what they give.
constexpr uint32_t kFormat = 1;

// The fields written below are every field of these types: a new field must be written too.
static_assert(sizeof(ModelFrame) == 200, "ModelFrame changed: write its new fields in OpenCache.cpp, raise kFormat");
static_assert(sizeof(SelectionDatabase) == 6240,
              "SelectionDatabase changed: write its new fields in OpenCache.cpp, raise kFormat");

/// A context's mean opening as the file keeps it.
struct OpeningItem {
  uint32_t key;
  float mean;
  int count;
};

/// A frame as the file keeps it: its strings as indices into the file's string tables.
struct PackedFrame {
  int64_t id, frame;
  double time, rotation[3], translation[3], mouthWidth, upperLip, lowerLip, opening, eyeHeight, segmentPosition;
  int32_t sentence, reason;
  uint8_t phoneme, previous, next, flags;  // flags: 1 at the centre, 2 discarded
  uint8_t pad[4];
};
static_assert(std::is_trivially_copyable_v<PackedFrame>);

class Writer {
 public:
  explicit Writer(const fs::path& file) : out_(file, std::ios::binary | std::ios::trunc) {}
  bool good() const { return static_cast<bool>(out_); }
  template <typename T>
  void pod(const T& x) {
    static_assert(std::is_trivially_copyable_v<T>);
    write(&x, sizeof x);
  }
  template <typename T>
  void vec(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    pod(static_cast<uint64_t>(v.size()));
    align();
    write(v.data(), v.size() * sizeof(T));
  }
  void str(const std::string& s) {
    pod(static_cast<uint64_t>(s.size()));
    write(s.data(), s.size());
  }
  void close() { out_.close(); }

 private:
  void write(const void* p, size_t n) {
    out_.write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
    offset_ += n;
  }
  /// Arrays start at a multiple of 8 bytes of the file, so that they are read in place.
  void align() {
    static constexpr char zeros[8] = {};
    if (offset_ % 8) write(zeros, 8 - offset_ % 8);
  }
  std::ofstream out_;
  size_t offset_ = 0;
};

/// Asks for huge pages for a large array not yet written (a fault every 2 MB, not every 4 KB:
/// most of the time of filling a new array of hundreds of MB in a virtual machine).
void adviseHugePages(const void* p, size_t bytes) {
  constexpr uintptr_t kHuge = 2u << 20;
  if (bytes < 4 * kHuge) return;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

/// Reads from a mapped file; any read past its end makes it bad (and reads zeros).
class Reader {
 public:
  Reader(const uint8_t* data, size_t size) : begin_(data), p_(data), end_(data + size) {}
  bool good() const { return good_; }
  template <typename T>
  T pod() {
    static_assert(std::is_trivially_copyable_v<T>);
    T x{};
    if (!take(sizeof x)) return x;
    std::memcpy(&x, p_ - sizeof x, sizeof x);
    return x;
  }
  template <typename T>
  void vec(std::vector<T>& v) {
    const uint64_t n = pod<uint64_t>();
    const T* at = span<T>(n);
    if (!at) return;
    v.clear();
    v.reserve(n);
    adviseHugePages(v.data(), n * sizeof(T));
    v.assign(at, at + n);  // one copy, no zeroing first
  }
  std::string str() {
    const uint64_t n = pod<uint64_t>();
    if (!good_ || n > static_cast<uint64_t>(end_ - p_)) return fail(), std::string();
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return s;
  }
  /// The next n packed items in place (valid while the file is mapped), or null.
  template <typename T>
  const T* span(uint64_t n) {
    static_assert(alignof(T) <= 8);
    align();
    if (!good_ || n > static_cast<uint64_t>(end_ - p_) / sizeof(T)) return fail(), nullptr;
    const T* at = reinterpret_cast<const T*>(p_);
    p_ += n * sizeof(T);
    return at;
  }
  bool atEnd() const { return p_ == end_; }
  size_t remaining() const { return static_cast<size_t>(end_ - p_); }

 private:
  void align() {
    const size_t off = static_cast<size_t>(p_ - begin_);
    if (off % 8) take(8 - off % 8);
  }
  bool take(size_t n) {
    if (!good_ || n > static_cast<size_t>(end_ - p_)) return fail(), false;
    p_ += n;
    return true;
  }
  void fail() { good_ = false; }
  const uint8_t* begin_;
  const uint8_t* p_;
  const uint8_t* end_;
  bool good_ = true;
};

/// A read-only mapping of a whole file.
class Mapping {
 public:
  explicit Mapping(const fs::path& file) {
    const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return;
    struct stat st {};
    if (::fstat(fd, &st) == 0 && st.st_size > 0) {
      // (populated at once: one pass over the page cache rather than a fault a page)
      void* p = ::mmap(nullptr, static_cast<size_t>(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (p != MAP_FAILED) data_ = static_cast<const uint8_t*>(p), size_ = static_cast<size_t>(st.st_size);
    }
    ::close(fd);
  }
  ~Mapping() {
    if (data_) ::munmap(const_cast<uint8_t*>(data_), size_);
  }
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
  const uint8_t* data() const { return data_; }
  size_t size() const { return size_; }

 private:
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace

// Four independent multiply-rotate lanes.
uint64_t checksum(const uint8_t* p, size_t n) {
  constexpr uint64_t kMul = 0x9E3779B97F4A7C15ull;
  uint64_t h[4] = {0x243F6A8885A308D3ull, 0x13198A2E03707344ull, 0xA4093822299F31D0ull, 0x082EFA98EC4E6C89ull};
  auto mix = [&](uint64_t& x, uint64_t w) { x = std::rotl(x ^ w, 31) * kMul; };
  size_t i = 0;
  for (; i + 32 <= n; i += 32)
    for (int k = 0; k < 4; ++k) {
      uint64_t w;
      std::memcpy(&w, p + i + 8 * k, 8);
      mix(h[k], w);
    }
  for (; i < n; ++i) mix(h[i % 4], p[i]);
  uint64_t out = n;
  for (uint64_t x : h) mix(out, x);
  return out ^ (out >> 32);
}

namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

int64_t envNumber(const char* name, int64_t fallback) {
  const std::string v = env(name);
  if (v.empty()) return fallback;
  char* end = nullptr;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  return end && *end == 0 && x >= 0 ? x : fallback;
}

fs::path cacheFolder() {
  if (const std::string d = env("THEAD_CACHE_DIR"); !d.empty()) return fs::path(d);
  return userCacheDir();
}

void writeFrames(Writer& w, const std::vector<ModelFrame>& frames) {
  std::vector<std::string> strings;
  std::map<std::string, int32_t> indexOf;
  auto intern = [&](const std::string& s) {
    auto [it, added] = indexOf.emplace(s, static_cast<int32_t>(strings.size()));
    if (added) strings.push_back(s);
    return it->second;
  };
  std::vector<PackedFrame> packed(frames.size());  // (written as one array: the strings first)
  for (size_t i = 0; i < frames.size(); ++i) {
    const ModelFrame& f = frames[i];
    PackedFrame& p = packed[i];
    p = PackedFrame{};
    p.id = f.id, p.frame = f.frame, p.time = f.time;
    for (int k = 0; k < 3; ++k) p.rotation[k] = f.pose.rotationDeg[k], p.translation[k] = f.pose.translationMm[k];
    p.mouthWidth = f.mouthWidthMm, p.upperLip = f.upperLipMm, p.lowerLip = f.lowerLipMm;
    p.opening = f.openingMm, p.eyeHeight = f.eyeHeightMm, p.segmentPosition = f.segmentPosition;
    p.sentence = intern(f.sentence), p.reason = intern(f.reason);
    p.phoneme = static_cast<uint8_t>(index(f.phoneme));
    p.previous = static_cast<uint8_t>(index(f.previous)), p.next = static_cast<uint8_t>(index(f.next));
    p.flags = static_cast<uint8_t>((f.atCentre ? 1 : 0) | (f.discarded ? 2 : 0));
  }
  w.pod(static_cast<uint64_t>(strings.size()));
  for (const auto& s : strings) w.str(s);
  w.vec(packed);
}

bool readFrames(Reader& r, std::vector<ModelFrame>& frames) {
  const uint64_t n = r.pod<uint64_t>();
  if (!r.good() || n > r.remaining() / sizeof(uint64_t)) return false;  // each string has its 8-byte length
  std::vector<std::string> strings;
  strings.reserve(n);
  for (uint64_t i = 0; i < n && r.good(); ++i) strings.push_back(r.str());
  const uint64_t count = r.pod<uint64_t>();
  const PackedFrame* packed = r.span<PackedFrame>(count);
  if (!packed) return false;
  frames.clear();
  frames.reserve(count);
  adviseHugePages(frames.data(), count * sizeof(ModelFrame));
  auto phoneme = [](uint8_t p) { return static_cast<Phoneme>(std::min<int>(p, kPhonemeCount - 1)); };
  for (uint64_t i = 0; i < count; ++i) {
    const PackedFrame& p = packed[i];
    if (p.sentence < 0 || p.reason < 0 || static_cast<uint64_t>(p.sentence) >= n ||
        static_cast<uint64_t>(p.reason) >= n || p.phoneme >= kPhonemeCount)
      return false;
    ModelFrame& f = frames.emplace_back();
    f.id = p.id, f.frame = p.frame, f.time = p.time;
    f.pose.rotationDeg = {p.rotation[0], p.rotation[1], p.rotation[2]};
    f.pose.translationMm = {p.translation[0], p.translation[1], p.translation[2]};
    f.mouthWidthMm = p.mouthWidth, f.upperLipMm = p.upperLip, f.lowerLipMm = p.lowerLip;
    f.openingMm = p.opening, f.eyeHeightMm = p.eyeHeight, f.segmentPosition = p.segmentPosition;
    f.sentence = strings[static_cast<size_t>(p.sentence)];
    f.reason = strings[static_cast<size_t>(p.reason)];
    f.phoneme = phoneme(p.phoneme), f.previous = phoneme(p.previous), f.next = phoneme(p.next);
    f.atCentre = (p.flags & 1) != 0, f.discarded = (p.flags & 2) != 0;
  }
  return true;
}

void writeSelection(Writer& w, const SelectionDatabase& s) {
  w.vec(s.frameId), w.vec(s.sequence), w.vec(s.frame), w.vec(s.phoneme), w.vec(s.opening);
  w.pod(static_cast<uint64_t>(s.sequenceNames.size()));
  for (const auto& n : s.sequenceNames) w.str(n);
  w.vec(s.acoustics), w.pod(s.acousticMean), w.pod(s.acousticScale);
  w.pod(s.fps), w.pod(s.featureCount), w.vec(s.features), w.pod(s.distances);
  w.pod(static_cast<uint64_t>(s.lists.size()));
  for (const auto& l : s.lists) w.vec(l.entries), w.vec(l.contexts), w.vec(l.groupStart), w.vec(l.groupEntries);
  w.vec(s.contexts), w.pod(s.listOf), w.pod(s.visemeLevel), w.pod(s.contextNl), w.pod(s.contextNr);
  for (const auto& m : s.contextOpening) {
    std::vector<OpeningItem> items;
    for (const auto& [key, v] : m) items.push_back({key, v.first, v.second});
    w.vec(items);
  }
}

bool readSelection(Reader& r, SelectionDatabase& s) {
  r.vec(s.frameId), r.vec(s.sequence), r.vec(s.frame), r.vec(s.phoneme), r.vec(s.opening);
  const uint64_t names = r.pod<uint64_t>();
  if (!r.good() || names > r.remaining() / sizeof(uint64_t)) return false;
  for (uint64_t i = 0; i < names && r.good(); ++i) s.sequenceNames.push_back(r.str());
  r.vec(s.acoustics);
  s.acousticMean = r.pod<SelectionDatabase::AcousticFrame>();
  s.acousticScale = r.pod<SelectionDatabase::AcousticFrame>();
  s.fps = r.pod<double>(), s.featureCount = r.pod<int>();
  r.vec(s.features);
  s.distances = r.pod<VisemeDistanceMatrix>();
  const uint64_t lists = r.pod<uint64_t>();
  if (!r.good() || lists > 4096) return false;
  s.lists.resize(lists);
  for (auto& l : s.lists) r.vec(l.entries), r.vec(l.contexts), r.vec(l.groupStart), r.vec(l.groupEntries);
  r.vec(s.contexts);
  s.listOf = r.pod<std::array<int16_t, kPhonemeCount>>();
  s.visemeLevel = r.pod<int>(), s.contextNl = r.pod<int>(), s.contextNr = r.pod<int>();
  for (auto& m : s.contextOpening) {
    std::vector<OpeningItem> items;
    r.vec(items);
    m.clear();
    for (const auto& i : items) m[i.key] = {i.mean, i.count};
  }
  if (!r.good()) return false;
  // What the search indexes by must agree, or it would read past its arrays.
  const size_t n = s.frameId.size();
  if (s.contextNl < 0 || s.contextNr < 0 || s.contextNl > 255 || s.contextNr > 255) return false;
  const size_t span = static_cast<size_t>(s.contextNl + s.contextNr + 1);
  if (s.sequence.size() != n || s.frame.size() != n || s.phoneme.size() != n || s.opening.size() != n ||
      s.featureCount < 0 || s.features.size() != n * static_cast<size_t>(s.featureCount) ||
      (!s.acoustics.empty() && s.acoustics.size() != n * SelectionDatabase::kAcousticDims) ||
      s.contexts.size() != n * span || s.visemeLevel < 0 || s.visemeLevel >= VisemeHierarchy::builtin().levelCount() ||
      !(s.fps > 0 && s.fps < 1000))
    return false;
  auto phonemes = [](const std::vector<uint8_t>& v) {
    return std::all_of(v.begin(), v.end(), [](uint8_t p) { return p < kPhonemeCount; });
  };
  if (!phonemes(s.phoneme) || !phonemes(s.contexts)) return false;
  for (int32_t f : s.frame)
    if (f < 0) return false;  // frame numbers within their recording
  for (const auto& l : s.lists)
    if (!phonemes(l.contexts)) return false;
  for (int16_t l : s.listOf)
    if (l < 0 || static_cast<size_t>(l) >= s.lists.size()) return false;
  for (const auto& l : s.lists) {
    if (l.groupStart.empty() || l.groupStart.back() != l.groupEntries.size() || l.contexts.size() != l.groups() * span)
      return false;
    for (int32_t e : l.entries)
      if (e < 0 || static_cast<size_t>(e) >= n) return false;
    for (int32_t e : l.groupEntries)
      if (e < 0 || static_cast<size_t>(e) >= n) return false;
    for (size_t g = 0; g + 1 < l.groupStart.size(); ++g)
      if (l.groupStart[g] > l.groupStart[g + 1]) return false;
  }
  for (int32_t q : s.sequence)
    if (q < 0 || static_cast<size_t>(q) >= s.sequenceNames.size()) return false;
  return true;
}

/// Removes the least recently used files of the cache folder until it holds at most the limit.
void trim(const fs::path& folder, const fs::path& keep) {
  const uint64_t limit = static_cast<uint64_t>(envNumber("THEAD_CACHE_LIMIT_MB", 8192)) << 20;
  std::vector<std::pair<fs::file_time_type, fs::path>> files;
  uint64_t total = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    if (!e.is_regular_file(ec) || e.path().extension() != ".open") continue;
    total += e.file_size(ec);
    files.emplace_back(e.last_write_time(ec), e.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& [t, f] : files) {
    if (total <= limit) break;
    if (f == keep) continue;
    const uint64_t size = fs::file_size(f, ec);
    if (fs::remove(f, ec)) total -= std::min(total, size);
  }
}

}  // namespace

int64_t minFrames() { return envNumber("THEAD_OPEN_CACHE_MIN_FRAMES", 100000); }

fs::path fileFor(const fs::path& model) {
  if (env("THEAD_OPEN_CACHE") == "off") return {};
  const fs::path folder = cacheFolder();
  if (folder.empty()) return {};
  std::error_code ec;
  const fs::path absolute = fs::weakly_canonical(fs::absolute(model, ec), ec);
  const size_t h = std::hash<std::string>{}(absolute.string());
  char name[40];
  std::snprintf(name, sizeof name, "%016zx.open", h);
  return folder / "open" / name;
}

std::optional<Contents> read(const fs::path& file, int64_t token) {
  if (file.empty()) return std::nullopt;
  const Mapping m(file);
  if (!m.data()) return std::nullopt;
  // The last 8 bytes: the checksum of all before them.
  if (m.size() < 8) return std::nullopt;
  uint64_t sum = 0;
  std::memcpy(&sum, m.data() + m.size() - 8, 8);
  if (checksum(m.data(), m.size() - 8) != sum) return std::nullopt;
  Reader r(m.data(), m.size() - 8);
  const auto magic = r.pod<std::array<char, 8>>();
  if (!r.good() || std::memcmp(magic.data(), kMagic, 8) != 0 || r.pod<uint32_t>() != kFormat ||
      r.pod<int64_t>() != token)
    return std::nullopt;
  Contents c;
  if (!readFrames(r, c.frames) || !readSelection(r, c.selection) || !r.atEnd()) return std::nullopt;
  std::error_code ec;
  fs::last_write_time(file, fs::file_time_type::clock::now(), ec);  // used: the last to be trimmed
  return c;
}

void write(const fs::path& file, int64_t token, const Contents& contents) {
  if (file.empty()) return;
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  const fs::path temp = file.string() + "." + std::to_string(std::random_device{}()) + ".part";
  {
    Writer w(temp);
    if (!w.good()) return;
    w.pod(kMagic), w.pod(kFormat), w.pod(token);
    writeFrames(w, contents.frames);
    writeSelection(w, contents.selection);
    w.close();
    if (!w.good()) return (void)fs::remove(temp, ec);
  }
  {
    uint64_t sum = 0;
    {
      const Mapping m(temp);
      if (!m.data()) return (void)fs::remove(temp, ec);
      sum = checksum(m.data(), m.size());
    }
    std::ofstream out(temp, std::ios::binary | std::ios::app);
    out.write(reinterpret_cast<const char*>(&sum), sizeof sum);
    out.close();
    if (!out) return (void)fs::remove(temp, ec);
  }
  fs::rename(temp, file, ec);
  if (ec) return (void)fs::remove(temp, ec);
  trim(file.parent_path(), file);
}

}  // namespace thead::core::opencache
