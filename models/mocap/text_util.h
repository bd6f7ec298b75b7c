// Small text helpers shared by the ASF, AMC and BVH parsers. Internal to
// models/mocap: not part of the public API.
//
// abseil 20220623 is built with its own absl::string_view (not
// std::string_view), so the parsers work in absl::string_view and convert once
// at the API boundary.
#ifndef STYLEMOTION_MODELS_MOCAP_TEXT_UTIL_H_
#define STYLEMOTION_MODELS_MOCAP_TEXT_UTIL_H_

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"

namespace stylemotion::mocap::internal {

inline absl::string_view ToAbsl(std::string_view s) {
  return absl::string_view(s.data(), s.size());
}

// Reads a whole file. NotFound names the path when it does not exist.
inline absl::StatusOr<std::string> ReadTextFile(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    const int err = errno;
    if (err == ENOENT) {
      return absl::NotFoundError(absl::StrCat("file not found: ", path));
    }
    return absl::UnavailableError(
        absl::StrCat("cannot open ", path, ": ", std::strerror(err)));
  }
  std::string contents;
  char buffer[1 << 16];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), file)) > 0) {
    contents.append(buffer, n);
  }
  const bool failed = std::ferror(file) != 0;
  std::fclose(file);
  if (failed) {
    return absl::DataLossError(absl::StrCat("error reading ", path));
  }
  return contents;
}

// Prefixes a parse error with the file it came from, keeping the code.
inline absl::Status WithPath(const absl::Status& status,
                             const std::string& path) {
  return absl::Status(status.code(),
                      absl::StrCat(path, ": ", status.message()));
}

// Walks text line by line without copying. Each line has its '\r' (CRLF files),
// any '#' comment and surrounding whitespace removed. Line numbers are 1-based.
class LineReader {
 public:
  explicit LineReader(absl::string_view text) : text_(text) {}

  // Returns false at end of text.
  bool Next(absl::string_view* line) {
    if (pos_ >= text_.size()) return false;
    size_t end = text_.find('\n', pos_);
    if (end == absl::string_view::npos) end = text_.size();
    absl::string_view raw = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    ++line_number_;
    const size_t hash = raw.find('#');
    if (hash != absl::string_view::npos) raw = raw.substr(0, hash);
    *line = absl::StripAsciiWhitespace(raw);
    return true;
  }

  int line_number() const { return line_number_; }

 private:
  absl::string_view text_;
  size_t pos_ = 0;
  int line_number_ = 0;
};

// Splits a line on spaces/tabs into `tokens` (cleared first; reuses capacity).
inline void Tokenize(absl::string_view line,
                     std::vector<absl::string_view>* tokens) {
  tokens->clear();
  for (absl::string_view token :
       absl::StrSplit(line, absl::ByAnyChar(" \t\v\f"), absl::SkipEmpty())) {
    tokens->push_back(token);
  }
}

// Parses a finite double; false for anything else (garbage, NaN, Inf,
// overflow).
inline bool ParseFiniteDouble(absl::string_view token, double* out) {
  return absl::SimpleAtod(token, out) && std::isfinite(*out);
}

}  // namespace stylemotion::mocap::internal

#endif  // STYLEMOTION_MODELS_MOCAP_TEXT_UTIL_H_
