#include "SampleBlocks.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>

#include "BlockCoding.h"
#include "RangeCoder.h"
#include "thead/base/Error.h"

namespace thead::core::catalog {

namespace {

// Format 1 (catalog version 2): each sample's fields as variable-length integers and its
// coefficients as bytes, each coefficient its own step. Format 2 (version 3): the coefficients of
// a part share one step (its widest coefficient's range / 254: the same error in the image for
// each, PCA's basis being orthonormal), and every field is range-coded as its change from the
// sample before (RangeCoder.h). Both are read; format 2 is written.
constexpr uint8_t kOldFormat = 1, kSamplesFormat = 2, kAcousticsFormat = 2;
constexpr int64_t kMaxBlockSamples = int64_t(1) << 20;  // a sentence's: 11.6 hours at 25 fps
constexpr uint8_t kNanCode = 255;                       // a quantized coefficient that is not a number
constexpr int kLevels = 254;                            // codes 0..254 over a coefficient's range in the block
constexpr uint16_t kNanPsnr = 65535;                    // a PSNR that is not a number
constexpr int64_t kMaxSampleBytes = int64_t(1) << 40;
constexpr int64_t kMaxCrop = int64_t(1) << 20;
constexpr uint64_t kMaxComponents = 4096;

/// A coefficient's range in a block: its lowest value and the step between codes.
struct Scale {
  float lo = 0, step = 0;
};

/// Each coefficient's lowest value and step: its range / kLevels, or when shared the widest
/// coefficient's range / kLevels for every one.
std::vector<Scale> scalesOf(const std::vector<const std::vector<float>*>& rows, size_t dims, bool shared) {
  std::vector<Scale> out(dims);
  float widest = 0;
  for (size_t c = 0; c < dims; ++c) {
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (const auto* r : rows)
      if (std::isfinite((*r)[c])) lo = std::min(lo, (*r)[c]), hi = std::max(hi, (*r)[c]);
    if (!(lo <= hi)) lo = hi = 0;  // no finite value
    out[c] = {lo, (hi - lo) / kLevels};
    if (std::isfinite(out[c].step)) widest = std::max(widest, out[c].step);
  }
  if (shared)
    for (Scale& x : out) x.step = widest;
  return out;
}

void putScales(BlockWriter& w, const std::vector<Scale>& s) {
  for (const Scale& x : s) w.f32(x.lo), w.f32(x.step);
}

/// Shared: the lowest values, then the one step.
void putSharedScales(BlockWriter& w, const std::vector<Scale>& s) {
  for (const Scale& x : s) w.f32(x.lo);
  if (!s.empty()) w.f32(s.front().step);
}

std::vector<Scale> getScales(BlockReader& r, size_t dims, bool shared) {
  std::vector<Scale> s(dims);
  for (Scale& x : s) {
    x.lo = r.f32();
    if (!shared) x.step = r.f32();
    if (!std::isfinite(x.lo) || !std::isfinite(x.step) || x.step < 0) r.damaged("a coefficient's range");
  }
  if (shared && dims) {
    const float step = r.f32();
    if (!std::isfinite(step) || step < 0) r.damaged("a coefficient's range");
    for (Scale& x : s) x.step = step;
  }
  return s;
}

uint8_t quantize(float v, const Scale& s) {
  if (!std::isfinite(v)) return kNanCode;
  if (s.step <= 0) return 0;
  return static_cast<uint8_t>(std::clamp<long>(std::lround((v - s.lo) / s.step), 0, kLevels));
}

float dequantize(uint8_t code, const Scale& s) {
  return code == kNanCode ? std::numeric_limits<float>::quiet_NaN() : s.lo + s.step * code;
}

/// Codes of format 2: each coefficient's change from the sample before.
void putCodeChanges(RangeEncoder& e, std::vector<IntModel>& models, std::vector<int>& last, const std::vector<float>& v,
                    const std::vector<Scale>& s) {
  for (size_t c = 0; c < s.size(); ++c) {
    const int code = quantize(v[c], s[c]);
    e.sint(models[c], code - last[c]), last[c] = code;
  }
}

void getCodeChanges(BlockReader& r, RangeDecoder& d, std::vector<IntModel>& models, std::vector<int>& last,
                    const std::vector<Scale>& s, std::vector<float>* out) {
  if (out) out->resize(s.size());
  for (size_t c = 0; c < s.size(); ++c) {
    const int64_t change = d.sint(models[c]);
    if (change < -kNanCode || change > kNanCode || last[c] + change < 0 || last[c] + change > kNanCode)
      r.damaged("a coefficient's code");
    last[c] += static_cast<int>(change);
    if (out) (*out)[c] = dequantize(static_cast<uint8_t>(last[c]), s[c]);
  }
}

void getCodes(BlockReader& r, const std::vector<Scale>& s, std::vector<float>* out) {
  const uint8_t* codes = r.take(s.size());
  if (!out) return;
  out->resize(s.size());
  for (size_t c = 0; c < s.size(); ++c) {
    if (codes[c] > kLevels && codes[c] != kNanCode) r.damaged("a coefficient's code");
    (*out)[c] = dequantize(codes[c], s[c]);
  }
}

/// The adaptive models of a sample block's fields (format 2).
struct SampleModels {
  IntModel step, back, size[2], psnr, cropX, cropY;
  std::vector<IntModel> codes;
  explicit SampleModels(size_t dims) : codes(dims) {}
};

uint16_t psnrCode(float db) {
  if (std::isnan(db)) return kNanPsnr;
  return static_cast<uint16_t>(std::clamp<long>(std::lround(double(db) * 100), 0, kNanPsnr - 1));
}

}  // namespace

std::string encodeSamples(const std::vector<SampleRow>& rows, bool withCrops, BlockPlace* place) {
  if (rows.empty()) throw std::logic_error("encodeSamples: no rows");
  const size_t dims = rows.front().pca.size();
  std::vector<const std::vector<float>*> pcas;
  for (size_t i = 0; i < rows.size(); ++i) {
    const SampleRow& r = rows[i];
    if (r.pca.size() != dims) throw std::logic_error("encodeSamples: rows of different PCA sizes");
    if (r.keyOrdinal > r.ordinal || r.keyOrdinal < rows.front().ordinal || r.size < 0)
      throw std::logic_error("encodeSamples: a key sample outside the block");
    if (i && (r.ordinal != rows[i - 1].ordinal + 1 || r.offset != rows[i - 1].offset + rows[i - 1].size ||
              r.frameId <= rows[i - 1].frameId))
      throw std::logic_error("encodeSamples: rows not consecutive in the archive");
    pcas.push_back(&r.pca);
  }
  if (rows.size() > static_cast<size_t>(kMaxBlockSamples)) throw std::logic_error("encodeSamples: too many rows");
  *place = {rows.front().frameId, rows.back().frameId, rows.front().ordinal, rows.front().offset,
            static_cast<int64_t>(rows.size())};
  BlockWriter w;
  w.byte(kSamplesFormat);
  w.varint(rows.size());
  w.varint(dims);
  w.byte(withCrops ? 1 : 0);
  const std::vector<Scale> scales = scalesOf(pcas, dims, true);
  putSharedScales(w, scales);
  RangeEncoder e;
  SampleModels m(dims);
  int64_t frame = place->firstFrame, cx = 0, cy = 0, lastSize[2] = {0, 0}, psnr = 0;
  std::vector<int> codes(dims, 0);
  for (size_t i = 0; i < rows.size(); ++i) {
    const SampleRow& r = rows[i];
    if (i) e.uint(m.step, static_cast<uint64_t>(r.frameId - frame - 1));
    frame = r.frameId;
    const int64_t back = r.ordinal - r.keyOrdinal;
    e.uint(m.back, static_cast<uint64_t>(back));
    const int key = back == 0 ? 1 : 0;  // key samples are larger: their sizes change from each other's
    e.sint(m.size[key], r.size - lastSize[key]), lastSize[key] = r.size;
    const int64_t q = psnrCode(r.psnr);
    e.sint(m.psnr, q - psnr), psnr = q;
    if (withCrops) e.sint(m.cropX, r.cropX - cx), e.sint(m.cropY, r.cropY - cy), cx = r.cropX, cy = r.cropY;
    putCodeChanges(e, m.codes, codes, r.pca, scales);
  }
  w.out += e.finish();
  return std::move(w.out);
}

namespace {

/// Walks a block's rows, calling visit(row, index) with each (its PCA coefficients filled only
/// when visit's wantPca(index) says so); stops early when visit returns false.
template <class Want, class Visit>
void walkSamples(const void* data, size_t size, const BlockPlace& place, const std::filesystem::path& catalog,
                 const std::string& what, Want wantPca, Visit visit) {
  const auto* b = static_cast<const uint8_t*>(data);
  BlockReader r{b, b + size, catalog, what};
  const uint8_t format = data ? r.byte() : 0;
  if (format != kOldFormat && format != kSamplesFormat) r.damaged("not a sample block");
  const uint64_t count = r.varint(), dims = r.varint();
  if (count == 0 || count != static_cast<uint64_t>(place.count) || count > static_cast<uint64_t>(kMaxBlockSamples) ||
      (format == kOldFormat && count > size))
    r.damaged("its sample count disagrees with its row");
  if (dims > kMaxComponents) r.damaged("too many PCA coefficients");
  const bool crops = r.byte() != 0;
  const std::vector<Scale> scales = getScales(r, dims, format == kSamplesFormat);
  if (place.firstOrdinal < 0 || place.firstOrdinal > kMaxId || place.firstOffset < 0 ||
      place.firstOffset > kMaxSampleBytes)
    r.damaged("its place in the archive is out of range");
  if (place.firstFrame < 0 || place.lastFrame < place.firstFrame || place.lastFrame > kMaxId)
    r.damaged("its frame ids are out of range");
  std::optional<RangeDecoder> d;
  std::optional<SampleModels> m;
  if (format == kSamplesFormat) d.emplace(r), m.emplace(dims);
  std::vector<int> codes(dims, 0);
  int64_t frame = place.firstFrame, offset = place.firstOffset, cx = 0, cy = 0, lastSize[2] = {0, 0}, psnr = 0;
  SampleRow s;
  auto cropStep = [&](int64_t dx, int64_t dy) {
    if (dx > 2 * kMaxCrop || dx < -2 * kMaxCrop || dy > 2 * kMaxCrop || dy < -2 * kMaxCrop)
      r.damaged("a crop origin out of range");
    cx += dx, cy += dy;
    if (cx > kMaxCrop || cx < -kMaxCrop || cy > kMaxCrop || cy < -kMaxCrop) r.damaged("a crop origin out of range");
    s.cropX = static_cast<int>(cx), s.cropY = static_cast<int>(cy);
  };
  for (uint64_t i = 0; i < count; ++i) {
    uint64_t step = 0, bytes = 0, back = 0;
    if (d) {
      if (i) step = d->uint(m->step) + 1;
      back = d->uint(m->back);
      const int key = back == 0 ? 1 : 0;
      const int64_t change = d->sint(m->size[key]);
      if (change < -kMaxSampleBytes || change > kMaxSampleBytes) r.damaged("a sample past the end of any archive");
      lastSize[key] += change;
      if (lastSize[key] < 0) r.damaged("a sample of a negative size");
      bytes = static_cast<uint64_t>(lastSize[key]);
    } else {
      step = r.varint();
      bytes = r.varint();
      back = r.varint();
    }
    if ((i > 0 && step == 0) || (i == 0 && step != 0) || step > static_cast<uint64_t>(place.lastFrame - frame))
      r.damaged("frame ids out of order");
    frame += static_cast<int64_t>(step);
    s.frameId = frame;
    s.ordinal = place.firstOrdinal + static_cast<int64_t>(i);
    s.offset = offset;
    if (bytes > static_cast<uint64_t>(kMaxSampleBytes - offset)) r.damaged("a sample past the end of any archive");
    s.size = static_cast<int64_t>(bytes);
    offset += s.size;
    if (back > i) r.damaged("a key sample outside its sentence");
    s.keyOrdinal = s.ordinal - static_cast<int64_t>(back);
    int64_t q = 0;
    if (d) {
      const int64_t change = d->sint(m->psnr);
      if (change < -kNanPsnr || change > kNanPsnr || psnr + change < 0 || psnr + change > kNanPsnr)
        r.damaged("a PSNR out of range");
      q = psnr += change;
    } else {
      q = r.u16();
    }
    s.psnr = q == kNanPsnr ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(q) / 100.f;
    if (crops) {
      if (d) {
        const int64_t dx = d->sint(m->cropX), dy = d->sint(m->cropY);
        cropStep(dx, dy);
      } else {
        const int64_t dx = r.signedVarint(), dy = r.signedVarint();
        cropStep(dx, dy);
      }
    }
    const bool pca = wantPca(i, frame);
    if (!pca) s.pca.clear();
    if (d)
      getCodeChanges(r, *d, m->codes, codes, scales, pca ? &s.pca : nullptr);
    else
      getCodes(r, scales, pca ? &s.pca : nullptr);
    if (!visit(s, i)) return;
  }
  if (frame != place.lastFrame) r.damaged("its last frame disagrees with its row");
  if (d)
    d->finish();
  else if (r.p != r.end)
    r.damaged("bytes after its rows");
}

}  // namespace

std::vector<SampleRow> decodeSamples(const void* data, size_t size, const BlockPlace& place, bool withPca,
                                     const std::filesystem::path& catalog, const std::string& what) {
  std::vector<SampleRow> out;
  out.reserve(static_cast<size_t>(std::clamp<int64_t>(place.count, 0, static_cast<int64_t>(size))));
  walkSamples(
      data, size, place, catalog, what, [&](uint64_t, int64_t) { return withPca; },
      [&](const SampleRow& s, uint64_t) {
        out.push_back(s);
        return true;
      });
  return out;
}

std::string encodeAcoustics(const std::vector<int64_t>& frameIds, const std::vector<std::vector<float>>& vectors) {
  if (frameIds.size() != vectors.size() || frameIds.empty()) throw std::logic_error("encodeAcoustics: no rows");
  const size_t dims = vectors.front().size();
  std::vector<const std::vector<float>*> rows;
  for (size_t i = 0; i < vectors.size(); ++i) {
    if (vectors[i].size() != dims) throw std::logic_error("encodeAcoustics: vectors of different lengths");
    if (i && frameIds[i] <= frameIds[i - 1]) throw std::logic_error("encodeAcoustics: frames out of order");
    rows.push_back(&vectors[i]);
  }
  if (frameIds.size() > static_cast<size_t>(kMaxBlockSamples)) throw std::logic_error("encodeAcoustics: too many rows");
  BlockWriter w;
  w.byte(kAcousticsFormat);
  w.varint(frameIds.size());
  w.varint(dims);
  const std::vector<Scale> scales = scalesOf(rows, dims, false);
  putScales(w, scales);
  RangeEncoder e;
  IntModel step;
  std::vector<IntModel> models(dims);
  std::vector<int> codes(dims, 0);
  int64_t frame = frameIds.front();
  for (size_t i = 0; i < frameIds.size(); ++i) {
    if (i) e.uint(step, static_cast<uint64_t>(frameIds[i] - frame - 1));
    frame = frameIds[i];
    putCodeChanges(e, models, codes, vectors[i], scales);
  }
  w.out += e.finish();
  return std::move(w.out);
}

void decodeAcoustics(const void* data, size_t size, int64_t firstFrame, std::vector<int64_t>& frameIds,
                     std::vector<std::vector<float>>& vectors, const std::filesystem::path& catalog,
                     const std::string& what) {
  const auto* b = static_cast<const uint8_t*>(data);
  BlockReader r{b, b + size, catalog, what};
  const uint8_t format = data ? r.byte() : 0;
  if (format != kOldFormat && format != kAcousticsFormat) r.damaged("not an acoustic block");
  const uint64_t count = r.varint(), dims = r.varint();
  if (count == 0 || count > static_cast<uint64_t>(kMaxBlockSamples) || (format == kOldFormat && count > size))
    r.damaged("its frame count");
  if (dims > kMaxComponents) r.damaged("too many coefficients");
  const std::vector<Scale> scales = getScales(r, dims, false);
  if (firstFrame < 0 || firstFrame > kMaxId) r.damaged("its first frame id is out of range");
  std::optional<RangeDecoder> d;
  if (format == kAcousticsFormat) d.emplace(r);
  IntModel stepModel;
  std::vector<IntModel> models(dims);
  std::vector<int> codes(dims, 0);
  int64_t frame = firstFrame;
  for (uint64_t i = 0; i < count; ++i) {
    const uint64_t step = d ? (i ? d->uint(stepModel) + 1 : 0) : r.varint();
    if ((i > 0 && step == 0) || (i == 0 && step != 0) || step > static_cast<uint64_t>(kMaxId - frame))
      r.damaged("frame ids out of order");
    frame += static_cast<int64_t>(step);
    frameIds.push_back(frame);
    vectors.emplace_back();
    if (d)
      getCodeChanges(r, *d, models, codes, scales, &vectors.back());
    else
      getCodes(r, scales, &vectors.back());
  }
  if (d)
    d->finish();
  else if (r.p != r.end)
    r.damaged("bytes after its rows");
}

void writeSampleBlock(sql::Database& db, const std::string& part, const std::string& sentence,
                      const std::vector<SampleRow>& rows, bool withCrops) {
  BlockPlace place;
  const std::string blob = encodeSamples(rows, withCrops, &place);
  auto q = db.prepare(
      "INSERT OR REPLACE INTO sample_blocks(part, sentence, first_frame, last_frame, first_ordinal, first_offset, "
      "samples, data) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
  q.bind(1, part).bind(2, sentence).bind(3, place.firstFrame).bind(4, place.lastFrame).bind(5, place.firstOrdinal);
  q.bind(6, place.firstOffset).bind(7, place.count).bindBlob(8, blob.data(), blob.size()).run();
}

void writeAcousticBlock(sql::Database& db, const std::string& sentence, const std::vector<int64_t>& frameIds,
                        const std::vector<std::vector<float>>& vectors) {
  if (frameIds.empty()) return;
  const std::string blob = encodeAcoustics(frameIds, vectors);
  auto q = db.prepare("INSERT OR REPLACE INTO acoustic_blocks(sentence, first_frame, data) VALUES (?, ?, ?)");
  q.bind(1, sentence).bind(2, frameIds.front()).bindBlob(3, blob.data(), blob.size()).run();
}

namespace {

constexpr const char* kBlockColumns =
    "SELECT sentence, first_frame, last_frame, first_ordinal, first_offset, samples, data FROM sample_blocks ";

BlockRead blockOf(sql::Statement& q, const std::string& part, bool withPca, const std::filesystem::path& catalog) {
  BlockRead b;
  b.sentence = q.text(0);
  b.place = {q.integer(1), q.integer(2), q.integer(3), q.integer(4), q.integer(5)};
  int bytes = 0;
  const void* data = q.blob(6, &bytes);
  b.rows = decodeSamples(data, static_cast<size_t>(bytes), b.place, withPca, catalog,
                         "sample block of \"" + part + "\" for sentence " + b.sentence);
  return b;
}

}  // namespace

std::vector<BlockRead> readSampleBlocks(sql::Database& db, const std::string& part, bool withPca) {
  std::vector<BlockRead> out;
  auto q = db.prepare(std::string(kBlockColumns) + "WHERE part = ? ORDER BY first_ordinal");
  q.bind(1, part);
  while (q.step()) out.push_back(blockOf(q, part, withPca, db.path()));
  return out;
}

void forEachSampleBlock(sql::Database& db, const std::string& part, bool withPca,
                        const std::function<void(const BlockRead&)>& visit) {
  auto q = db.prepare(std::string(kBlockColumns) + "WHERE part = ? ORDER BY first_frame");
  q.bind(1, part);
  while (q.step()) visit(blockOf(q, part, withPca, db.path()));
}

std::optional<BlockRead> readSampleBlockOf(sql::Database& db, const std::string& part, int64_t frameId, bool withPca) {
  auto q =
      db.prepare(std::string(kBlockColumns) + "WHERE part = ? AND first_frame <= ? ORDER BY first_frame DESC LIMIT 1");
  q.bind(1, part).bind(2, frameId);
  if (!q.step() || q.integer(2) < frameId) return std::nullopt;
  return blockOf(q, part, withPca, db.path());
}

SampleBlockReader::SampleBlockReader(sql::Database& db, std::string part)
    : db_(db),
      part_(std::move(part)),
      query_(db.prepare(std::string(kBlockColumns) +
                        "WHERE part = ? AND first_frame <= ? ORDER BY first_frame DESC LIMIT 1")) {}

std::optional<SampleRow> SampleBlockReader::find(int64_t frameId, const std::vector<int64_t>* next) {
  if (!(place_.firstFrame <= frameId && frameId <= through_)) {
    query_.bind(1, part_).bind(2, frameId);
    const bool found = query_.step() && query_.integer(2) >= frameId;
    place_ = {0, -1, 0, 0, 0}, rows_.clear(), through_ = -1;
    if (found) {
      try {
        const BlockPlace place{query_.integer(1), query_.integer(2), query_.integer(3), query_.integer(4),
                               query_.integer(5)};
        int64_t through = place.lastFrame;
        if (next) {  // the last frame asked for next that this block holds
          auto it = std::upper_bound(next->begin(), next->end(), place.lastFrame);
          through = std::max(frameId, it == next->begin() ? frameId : *(it - 1));
        }
        int bytes = 0;
        const void* data = query_.blob(6, &bytes);
        walkSamples(
            data, static_cast<size_t>(bytes), place, db_.path(),
            "sample block of \"" + part_ + "\" for sentence " + query_.text(0),
            [&](uint64_t, int64_t frame) {  // (the coefficients of the frames asked for only)
              return frame == frameId || !next || std::binary_search(next->begin(), next->end(), frame);
            },
            [&](const SampleRow& s, uint64_t) {
              if (s.frameId > through) return false;  // (the rest not read)
              rows_.push_back(s);
              return true;
            });
        place_ = place, through_ = through;
      } catch (...) {
        rows_.clear();
        query_.reset();
        throw;
      }
    }
    query_.reset();
    if (!found) return std::nullopt;
  }
  auto it = std::lower_bound(rows_.begin(), rows_.end(), frameId,
                             [](const SampleRow& r, int64_t id) { return r.frameId < id; });
  if (it == rows_.end() || it->frameId != frameId) return std::nullopt;
  return *it;
}

std::vector<BlockRead> readSampleBlocksOf(sql::Database& db, const std::string& part,
                                          const std::vector<std::string>& sentences) {
  std::vector<BlockRead> out;
  auto q = db.prepare(std::string(kBlockColumns) + "WHERE part = ? AND sentence = ?");
  for (const std::string& s : sentences) {
    q.bind(1, part).bind(2, s);
    if (q.step()) out.push_back(blockOf(q, part, true, db.path()));
    q.reset();
  }
  return out;
}

}  // namespace thead::core::catalog
