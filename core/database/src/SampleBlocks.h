#pragma once
// Internal: the catalog's compact binary columns (catalog versions 2 and 3). A sentence's samples
// of one part are one row of sample_blocks, its frames' cepstra one row of acoustic_blocks,
// instead of a row per sample: the PCA coefficients and the cepstra quantized to 8 bits (a part's
// coefficients over its widest one's range in the block, each cepstrum over its own), every field
// range-coded as its change from the sample before (format 2, written by version 3; format 1,
// version 2's plain variable-length integers, still read for the upgrade).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "Sqlite.h"

namespace thead::core::catalog {

/// One part's sample of one frame.
struct SampleRow {
  int64_t frameId = 0;
  int64_t ordinal = 0;       ///< the sample's place in the part's archive
  int64_t keyOrdinal = 0;    ///< the key sample its decoding starts from (in the same block)
  int64_t offset = 0;        ///< bytes from the archive's start
  int64_t size = 0;          ///< bytes
  float psnr = 0;            ///< dB, kept to 0.01 dB
  int cropX = 0, cropY = 0;  ///< the crop's origin in the frame, px (parts that are crops of it)
  std::vector<float> pca;    ///< the part's PCA coefficients; empty for a part without a basis
};

/// A block's place: the columns of its row beside the blob.
struct BlockPlace {
  int64_t firstFrame = 0, lastFrame = 0;  ///< frame ids
  int64_t firstOrdinal = 0, firstOffset = 0;
  int64_t count = 0;
};

/// Encodes a sentence's samples of one part (rows by ordinal: consecutive ordinals, each sample
/// right after the previous one in the archive, frame ids ascending, key samples inside the
/// block). Throws std::logic_error for rows that are not so. The quantization step of the PCA
/// coefficients is the widest one's range in the block / 254.
std::string encodeSamples(const std::vector<SampleRow>& rows, bool withCrops, BlockPlace* place);

/// Decodes a block, the PCA coefficients only when withPca. Throws DataError (naming the catalog
/// and the part's block) for a blob that is damaged or that disagrees with its columns.
std::vector<SampleRow> decodeSamples(const void* data, size_t size, const BlockPlace& place, bool withPca,
                                     const std::filesystem::path& catalog, const std::string& what);

/// Encodes a sentence's frames' cepstra (frame ids ascending; vectors of one length).
std::string encodeAcoustics(const std::vector<int64_t>& frameIds, const std::vector<std::vector<float>>& vectors);
/// Decodes an acoustic block whose first frame is firstFrame. Throws DataError when damaged.
void decodeAcoustics(const void* data, size_t size, int64_t firstFrame, std::vector<int64_t>& frameIds,
                     std::vector<std::vector<float>>& vectors, const std::filesystem::path& catalog,
                     const std::string& what);

/// Writes (replacing) a part's block of a sentence.
void writeSampleBlock(sql::Database& db, const std::string& part, const std::string& sentence,
                      const std::vector<SampleRow>& rows, bool withCrops);
/// Writes (replacing) a sentence's acoustic block; nothing when frameIds is empty.
void writeAcousticBlock(sql::Database& db, const std::string& sentence, const std::vector<int64_t>& frameIds,
                        const std::vector<std::vector<float>>& vectors);

/// A part's samples of a frame id through the blocks, read as they are first needed.
struct BlockRead {
  BlockPlace place;
  std::string sentence;
  std::vector<SampleRow> rows;
};
/// Reads every block of a part, by ordinal, with or without the PCA coefficients.
std::vector<BlockRead> readSampleBlocks(sql::Database& db, const std::string& part, bool withPca);
/// Calls visit with each block of a part in frame-id order, one decoded block in memory at a time.
void forEachSampleBlock(sql::Database& db, const std::string& part, bool withPca,
                        const std::function<void(const BlockRead&)>& visit);
/// The block of a part that holds a frame id, if any.
std::optional<BlockRead> readSampleBlockOf(sql::Database& db, const std::string& part, int64_t frameId, bool withPca);
/// One part's blocks read by frame id through one prepared statement, the last block decoded
/// (with its PCA coefficients) kept until another is asked for: frame ids asked in order decode
/// each block once.
class SampleBlockReader {
 public:
  SampleBlockReader(sql::Database& db, std::string part);
  /// The part's sample of a frame, with its PCA coefficients, if it has one. With the frame ids
  /// that will be asked for next (sorted), a block is decoded only as far as the last of them it
  /// holds.
  std::optional<SampleRow> find(int64_t frameId, const std::vector<int64_t>* next = nullptr);

 private:
  sql::Database& db_;
  std::string part_;
  sql::Statement query_;
  BlockPlace place_{0, -1, 0, 0, 0};  // of the rows kept (none: lastFrame < firstFrame)
  int64_t through_ = -1;              // the last frame id decoded into rows_
  std::vector<SampleRow> rows_;
};

/// A part's blocks of some sentences (those that have one), with the PCA coefficients.
std::vector<BlockRead> readSampleBlocksOf(sql::Database& db, const std::string& part,
                                          const std::vector<std::string>& sentences);

}  // namespace thead::core::catalog
