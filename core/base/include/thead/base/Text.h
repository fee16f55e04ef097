#pragma once
// Text helpers shared by every file reader: encodings, trimming, splitting, strict number
// parsing. Text inside the project is always UTF-8 in std::string.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace thead::core {

/// Encodings of text files we read and write.
enum class TextEncoding { Utf8, Utf8WithBom, Utf16LE, Utf16BE };

/// A text file decoded to UTF-8, with the encoding it was found in.
struct DecodedText {
  std::string utf8;
  TextEncoding encoding = TextEncoding::Utf8;
};

/// Reads a whole file and decodes it: UTF-16 (by BOM, or by a zero byte pattern without BOM),
/// UTF-8 with or without BOM; Windows line ends are kept (splitLines strips them).
/// Throws IoError if it can't be read, DataError if it isn't valid UTF-8/UTF-16.
DecodedText readTextFile(const std::filesystem::path& path);

/// Writes UTF-8 text to a file in the given encoding (UTF-16 variants get a BOM).
/// Throws IoError on failure. The file is written to a temporary beside it and renamed, so a
/// crash never leaves half a file.
void writeTextFile(const std::filesystem::path& path, std::string_view utf8,
                   TextEncoding encoding = TextEncoding::Utf8);

/// Converts between UTF-8 and UTF-16 code units. Throw DataError on invalid input.
std::u16string utf8ToUtf16(std::string_view utf8);
std::string utf16ToUtf8(std::u16string_view utf16);
/// True if the bytes are well-formed UTF-8.
bool isValidUtf8(std::string_view bytes);

/// Splits text into lines on \n, removing a trailing \r from each; a final empty line after a
/// last newline is not returned.
std::vector<std::string_view> splitLines(std::string_view text);
/// Splits on runs of ASCII whitespace; no empty fields.
std::vector<std::string_view> splitWhitespace(std::string_view text);
/// Splits on a separator character; keeps empty fields.
std::vector<std::string_view> splitOn(std::string_view text, char separator);
std::string_view trim(std::string_view text);
/// The lines of a sentence list: trimmed, without empty lines and without lines starting
/// with '#' (comments).
std::vector<std::string> sentenceLines(std::string_view text);
/// Lower-cases ASCII letters, leaves other bytes (UTF-8 sequences) as they are.
std::string toLowerAscii(std::string_view text);

/// Parses the whole string as a number; nullopt if anything but the number is there.
std::optional<double> parseDouble(std::string_view text);
std::optional<int64_t> parseInt(std::string_view text);

/// Formats a double in the shortest form that reads back to the same value ("0.5", "1.09").
std::string formatShortest(double value);

/// Formats seconds with up to 6 decimals, trailing zeros removed ("1.09", "0", "2.5").
std::string formatSeconds(double seconds);

}  // namespace thead::core
