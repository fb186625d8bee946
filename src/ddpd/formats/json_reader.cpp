// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/formats/json_reader.hpp"

#include <iterator>
#include <memory>
#include <vector>

#include "ddpd/config/config_error.hpp"

namespace ddpd::io {
namespace {

using nlohmann::json;

// An input iterator over the text that publishes how far nlohmann's lexer has read. The lexer
// takes one character at a time and, when the parser calls the SAX handler, has read exactly
// to the end of the token the callback is about (a number is read one character beyond and
// "ungot", but that character is whitespace, ',', ']' or '}', never the start of a value), so
// *consumed at a callback is the end of the current token.
class CountingIterator {
 public:
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;
  CountingIterator(const char* p, std::size_t* consumed) : p_(p), consumed_(consumed) {}
  reference operator*() const { return *p_; }
  CountingIterator& operator++() {
    ++p_;
    ++*consumed_;
    return *this;
  }
  CountingIterator operator++(int) {
    CountingIterator before = *this;
    ++*this;
    return before;
  }
  bool operator==(const CountingIterator& other) const { return p_ == other.p_; }
  bool operator!=(const CountingIterator& other) const { return p_ != other.p_; }

 private:
  const char* p_;
  std::size_t* consumed_;
};

// "lag_weights[2][5]" has 3 segments: one frame (object or list) per segment.
std::size_t Segments(const std::string& path) {
  std::size_t segments = 1;
  for (char c : path) segments += c == '[' || c == '.';
  return segments;
}

// The parse: builds the DOM through nlohmann's own builder (when dom is given) while tracking
// the key path and the byte offset where each value starts. With a target path it only looks
// for that value and stops there.
class TrackingSax {
 public:
  TrackingSax(const std::string& text, const std::size_t* consumed, json* dom,
              std::map<std::string, std::size_t>* member_offsets,
              const std::string* target = nullptr)
      : text_(text), consumed_(consumed), member_offsets_(member_offsets), target_(target) {
    if (dom) dom_ = std::make_unique<nlohmann::detail::json_sax_dom_parser<json>>(*dom, false);
    if (target) target_depth_ = Segments(*target);
  }

  bool null() { return Scalar() && (!dom_ || dom_->null()); }
  bool boolean(bool v) { return Scalar() && (!dom_ || dom_->boolean(v)); }
  bool number_integer(json::number_integer_t v) {
    return Scalar() && (!dom_ || dom_->number_integer(v));
  }
  bool number_unsigned(json::number_unsigned_t v) {
    return Scalar() && (!dom_ || dom_->number_unsigned(v));
  }
  bool number_float(json::number_float_t v, const json::string_t& s) {
    return Scalar() && (!dom_ || dom_->number_float(v, s));
  }
  bool string(json::string_t& v) { return Scalar() && (!dom_ || dom_->string(v)); }
  bool binary(json::binary_t& v) { return Scalar() && (!dom_ || dom_->binary(v)); }
  bool start_object(std::size_t size) { return Open(false) && (!dom_ || dom_->start_object(size)); }
  bool start_array(std::size_t size) { return Open(true) && (!dom_ || dom_->start_array(size)); }
  bool end_object() { return Close() && (!dom_ || dom_->end_object()); }
  bool end_array() { return Close() && (!dom_ || dom_->end_array()); }

  bool key(json::string_t& k) {
    const std::size_t at = TokenStart();
    last_end_ = *consumed_;
    Frame& frame = frames_.back();
    frame.key = k;
    if (member_offsets_) {
      // A second value for the same key would silently replace the first one in the DOM.
      const auto [first, inserted] = frame.seen.emplace(k, at);
      if (!inserted) {
        failed_ = true;
        error_offset_ = at;
        error_path_ = Path();
        const std::string first_at = JsonLineColumn(text_, first->second);
        error_message_ =
            "duplicate key (first at line " + first_at.substr(0, first_at.find(':')) + ")";
        return false;
      }
    }
    return !dom_ || dom_->key(k);
  }

  template <typename Exception>
  bool parse_error(std::size_t position, const std::string& /*token*/, const Exception& ex) {
    failed_ = true;
    // position counts the characters read, the offending one included.
    error_offset_ = position > 0 ? position - 1 : 0;
    if (ex.id == 406) error_offset_ = TokenStart();  // an overflowing number: point at its start
    // Inside an array the value being read when the error struck is the next element.
    if (!frames_.empty() && frames_.back().is_array) ++frames_.back().index;
    error_path_ = Path();
    // nlohmann's text is "[json.exception.parse_error.101] parse error at line 3, column 5:
    // syntax error while ..."; the position is in the location already.
    std::string message = ex.what();
    if (message.rfind("[json.exception.", 0) == 0 && message.find("] ") != std::string::npos)
      message.erase(0, message.find("] ") + 2);
    if (message.rfind("parse error", 0) == 0 && message.find(": ") != std::string::npos)
      message.erase(0, message.find(": ") + 2);
    // nlohmann quotes the last token read ("last read: '...'"), which may be huge or hold
    // control characters.
    error_message_ = "not valid JSON: " + Excerpt(message, 240);
    if (ex.id == 406) error_message_ += " (a number must fit a double; JSON has no infinity)";
    return false;
  }

  bool failed() const { return failed_; }
  std::size_t error_offset() const { return error_offset_; }
  const std::string& error_path() const { return error_path_; }
  const std::string& error_message() const { return error_message_; }
  bool found() const { return found_; }
  std::size_t found_offset() const { return found_offset_; }

 private:
  struct Frame {
    bool is_array;
    long index;                               // element being read (arrays)
    std::string key;                          // key being read (objects)
    std::map<std::string, std::size_t> seen;  // keys so far and their offsets (objects)
  };

  // The first character of the token that ends at *consumed: between two tokens there is only
  // whitespace, ',' and ':' (every other token has a callback that moved last_end_).
  std::size_t TokenStart() const {
    std::size_t i = last_end_;
    while (i < text_.size() && (text_[i] == ' ' || text_[i] == '\t' || text_[i] == '\r' ||
                                text_[i] == '\n' || text_[i] == ',' || text_[i] == ':'))
      ++i;
    return i;
  }

  // A value starts at offset at. False stops the parse (the target was found).
  bool Begin(std::size_t at) {
    if (!frames_.empty() && frames_.back().is_array) ++frames_.back().index;
    if (target_) {
      if (frames_.size() == target_depth_ && Path() == *target_) {
        found_ = true;
        found_offset_ = at;
        return false;
      }
      return true;
    }
    if (member_offsets_ && !frames_.empty() && !frames_.back().is_array)
      (*member_offsets_)[Path()] = at;
    return true;
  }
  bool Scalar() {
    const bool go = Begin(TokenStart());
    last_end_ = *consumed_;
    return go;
  }
  bool Open(bool is_array) {
    if (!Begin(*consumed_ - 1)) return false;  // the '{' or '[' just read
    // Checked before the level exists, so no later step (the DOM, Path(), a copy) ever sees it.
    if (frames_.size() >= kMaxJsonDepth) {
      failed_ = true;
      error_offset_ = *consumed_ - 1;
      error_path_ = Path();
      // A path through 256 levels is mostly "[0]" repeated: its start is what helps.
      constexpr std::size_t kShownPath = 80;
      if (error_path_.size() > kShownPath)
        error_path_ = error_path_.substr(0, error_path_.find_last_of(".[", kShownPath)) + "...";
      error_message_ = "expected at most " + std::to_string(kMaxJsonDepth) +
                       " levels of nested lists and objects, found " +
                       (is_array ? "a list" : "an object") + " opening level " +
                       std::to_string(kMaxJsonDepth + 1);
      return false;
    }
    frames_.push_back({is_array, -1, "", {}});
    last_end_ = *consumed_;
    return true;
  }
  bool Close() {
    frames_.pop_back();
    last_end_ = *consumed_;
    return true;
  }

  std::string Path() const {
    std::string path;
    for (const Frame& f : frames_) {
      if (f.is_array) {
        if (f.index >= 0) path += "[" + std::to_string(f.index) + "]";
      } else if (!f.key.empty()) {
        path += (path.empty() ? "" : ".") + f.key;
      }
    }
    return path;
  }

  const std::string& text_;
  const std::size_t* consumed_;
  std::unique_ptr<nlohmann::detail::json_sax_dom_parser<json>> dom_;
  std::map<std::string, std::size_t>* member_offsets_;
  const std::string* target_;
  std::size_t target_depth_ = 0;
  std::vector<Frame> frames_;
  std::size_t last_end_ = 0;
  bool failed_ = false, found_ = false;
  std::size_t error_offset_ = 0, found_offset_ = 0;
  std::string error_path_, error_message_;
};

// Runs sax over text, counting into *consumed.
template <typename Sax>
void Run(const std::string& text, std::size_t& consumed, Sax& sax) {
  consumed = 0;
  const CountingIterator first(text.data(), &consumed), last(text.data() + text.size(), &consumed);
  json::sax_parse(first, last, &sax, json::input_format_t::json, /*strict=*/true);
}

// Offset of the value at path, if the text has it.
bool FindOffset(const std::string& text, const std::string& path, std::size_t& offset) {
  std::size_t consumed = 0;
  TrackingSax finder(text, &consumed, nullptr, nullptr, &path);
  Run(text, consumed, finder);
  offset = finder.found_offset();
  return finder.found();
}

}  // namespace

std::string JsonLineColumn(const std::string& text, std::size_t offset) {
  if (offset > text.size()) offset = text.size();
  std::size_t line = 1, line_start = 0;
  for (std::size_t i = 0; i < offset; ++i)
    if (text[i] == '\n') ++line, line_start = i + 1;
  return std::to_string(line) + ":" + std::to_string(offset - line_start + 1);
}

std::string JsonDocument::Locate(const std::string& path) const {
  std::string at = path;
  while (!at.empty()) {
    std::size_t offset = 0;
    if (const auto member = member_offsets.find(at); member != member_offsets.end())
      return file + ":" + JsonLineColumn(text, member->second);
    // Only list elements are not recorded: find them in the text (error path only).
    if (at.back() == ']' && FindOffset(text, at, offset))
      return file + ":" + JsonLineColumn(text, offset);
    // Not in the document (a missing key, an index past the end): its enclosing value.
    const std::size_t cut = at.back() == ']' ? at.rfind('[') : at.find_last_of(".[");
    at = cut == std::string::npos ? "" : at.substr(0, cut);
  }
  return file;
}

JsonDocument ParseJsonDocument(std::string text, const std::string& file) {
  JsonDocument document;
  document.file = file;
  document.text = std::move(text);
  std::size_t consumed = 0;
  TrackingSax sax(document.text, &consumed, &document.root, &document.member_offsets);
  Run(document.text, consumed, sax);
  if (sax.failed())
    throw ConfigError({{file + ":" + JsonLineColumn(document.text, sax.error_offset()),
                        sax.error_path(), sax.error_message()}});
  return document;
}

}  // namespace ddpd::io
