// SPDX-License-Identifier: BSD-3-Clause
// Error messages quote user input in short, escaped excerpts (Excerpt, Quoted): a 50 MB CSV
// cell, a 20 MB key name or a NUL or terminal escape in a value never reach the terminal whole.
// And a config nests at most kMaxYamlDepth levels, also when --set builds the nesting.

#include <catch2/catch.hpp>
#include <sstream>
#include <string>

#include "ddpd/config/config_document.hpp"
#include "ddpd/config/problem_config.hpp"
#include "ddpd/formats/controls_csv.hpp"
#include "ddpd/formats/rnn_weights_file.hpp"

using namespace ddpd;
using namespace ddpd::io;

namespace {

const std::string kCstr =
    "model: {type: cstr, dt: 0.05, delay: 0.5}\n"
    "initial_state: [0.15, -0.03, 0.1, 0]\n"
    "horizon: 10\n"
    "cost: {state_weight: 1, control_weight: 0.1, terminal_weight: 1}\n";

// The whole text of the error (every issue, as printed), or "" if there was none.
template <class Read>
std::string ErrorOf(Read&& read) {
  try {
    read();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// Bounded and printable: no byte below 0x20 but the newline between two issues, no DEL, no C1
// control (U+0080..U+009F, e.g. CSI U+009B, as UTF-8 0xC2 0x80..0x9F).
void CheckPrintable(const std::string& message, std::size_t max_bytes) {
  INFO(message.substr(0, 300));
  CHECK(!message.empty());
  CHECK(message.size() <= max_bytes);
  for (std::size_t i = 0; i < message.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(message[i]);
    CHECK((c >= 0x20 || c == '\n'));
    CHECK(c != 0x7F);
    if (c == 0xC2 && i + 1 < message.size())
      CHECK(!(static_cast<unsigned char>(message[i + 1]) >= 0x80 &&
              static_cast<unsigned char>(message[i + 1]) <= 0x9F));
  }
}

}  // namespace

TEST_CASE("Excerpt escapes control characters and cuts long text, never inside a character") {
  CHECK(Excerpt("plain") == "plain");
  CHECK(Excerpt(std::string("a\0b\nc\r\td\x1b[31m\x7f", 14)) == "a\\0b\\nc\\r\\td\\x1b[31m\\x7f");
  CHECK(Excerpt("\xff\xfe") == "\\xff\\xfe");  // not UTF-8: the bytes
  CHECK(Excerpt("\xc2\x9b"
                "2J") == "\\u009b2J");                             // CSI, a C1 control, as UTF-8
  CHECK(Excerpt("\xce\xb8 = \xcf\x80") == "\xce\xb8 = \xcf\x80");  // "θ = π" stays as it is
  const std::string big(50'000'000, 'x');
  CHECK(Excerpt(big) == std::string(80, 'x') + "\xe2\x80\xa6 (50000000 bytes)");
  CHECK(Quoted(big) == "'" + std::string(80, 'x') + "\xe2\x80\xa6' (50000000 bytes)");
  CHECK(Quoted("ok") == "'ok'");
  // 79 ASCII bytes and then a 2-byte character: the character is kept whole (81 bytes).
  CHECK(Excerpt(std::string(79, 'a') + "\xce\xb8" + "b") ==
        std::string(79, 'a') + "\xce\xb8\xe2\x80\xa6 (82 bytes)");
}

TEST_CASE("config errors quote huge or binary keys and values as bounded, escaped excerpts") {
  // A 20 MB key name ending in a NUL and a terminal escape (an explicit key: yaml-cpp takes
  // implicit keys up to 1024 characters). Before: the message held the whole key (20 MB) and
  // the raw bytes. 4 KiB bounds the few issues of this config, each with its 80-byte excerpt.
  const std::string key(20'000'000, 'k');
  const std::string with_key = kCstr + "solver:\n  ? \"" + key + "\\0\\e[31m\"\n  : 1\n";
  const std::string unknown = ErrorOf([&] { ParseProblemConfig(with_key, "big.yaml"); });
  CheckPrintable(unknown, 4096);
  CHECK(unknown.find("(20000006 bytes): unknown key") != std::string::npos);
  // A 50 MB value and a value with control characters.
  const std::string value(50'000'000, 'v');
  CheckPrintable(ErrorOf([&] {
                   ParseProblemConfig(kCstr + "solver: {method: \"" + value + "\"}\n", "v.yaml");
                 }),
                 4096);
  const std::string control = ErrorOf(
      [&] { ParseProblemConfig(kCstr + "solver: {method: \"dd\\0p\\e[2J\"}\n", "c.yaml"); });
  CheckPrintable(control, 1024);
  CHECK(control.find("found 'dd\\0p\\x1b[2J'") != std::string::npos);
  // A --set whose key path and value are huge.
  CheckPrintable(ErrorOf([&] {
                   ParseProblemConfig(kCstr, "s.yaml", {ParseOverride("solver." + key + "=1")});
                 }),
                 4096);
  CheckPrintable(ErrorOf([&] {
                   ParseProblemConfig(kCstr, "s.yaml", {ParseOverride("solver.method=" + value)});
                 }),
                 4096);
}

TEST_CASE("CSV, weights file and expression errors quote bounded, escaped excerpts") {
  // A 50 MB cell with a terminal escape in an initial controls CSV (before: echoed whole).
  std::istringstream csv("u1,u2\n" + std::string(50'000'000, '9') + "x\x1b[2J,1\n");
  CheckPrintable(ErrorOf([&] { ReadControlsCsv(csv, "u.csv", 2, 3); }), 1024);
  std::istringstream header("\x1b]0;title\x07" + std::string(1'000'000, 'h') + "\n1,2\n");
  CheckPrintable(ErrorOf([&] { ReadControlsCsv(header, "u.csv", 2, 3); }), 1024);
  // A weights file whose "format" is a huge string with control characters, and one that is not
  // JSON at a huge token.
  CheckPrintable(ErrorOf([&] {
                   ParseRnnWeightsText(
                       "{\"format\": \"" + std::string(1'000'000, 'f') + "\\u0000\\u001b[2J\"}",
                       "w.json");
                 }),
                 2048);
  CheckPrintable(ErrorOf([&] {
                   ParseRnnWeightsText("{\"format\": " + std::string(1'000'000, 'z') + "}",
                                       "w.json");
                 }),
                 2048);
  // An expression with a 1 MB unknown name.
  const std::string name(1'000'000, 'q');
  const std::string ode =
      "model:\n  type: ode\n  dt: 0.1\n  states: [x]\n  controls: [u]\n  equations:\n    x: " +
      name +
      " + u\ninitial_state: [0]\nhorizon: 3\n"
      "cost: {state_weight: 1, control_weight: 1, terminal_weight: 1}\n";
  CheckPrintable(ErrorOf([&] { ParseProblemConfig(ode, "e.yaml"); }), 4096);
}

TEST_CASE("a config nests at most 256 levels, in the file and through --set (exit 2, not memory)") {
  const auto nested = [](int levels) {  // the deepest mapping at level `levels`
    std::string text = kCstr + "solver: ";
    for (int l = 2; l <= levels; ++l) text += "{a: ";
    text += "1";
    for (int l = 2; l <= levels; ++l) text += "}";
    return text + "\n";
  };
  // 256 levels pass the depth check (the unknown key is the only problem), 257 do not.
  CHECK(ErrorOf([&] { ParseProblemConfig(nested(256), "d.yaml"); }).find("levels deep") ==
        std::string::npos);
  const std::string deep = ErrorOf([&] { ParseProblemConfig(nested(257), "d.yaml"); });
  CHECK(deep.find("d.yaml:5:") == 0);  // at the mapping that opens level 257
  CHECK(deep.find("more than 256 levels deep") != std::string::npos);
  // Deeper than yaml-cpp's own recursion bound (about 500 levels): the same message, not
  // yaml-cpp's "bad file".
  const std::string deeper = ErrorOf([&] { ParseProblemConfig(nested(30'000), "d.yaml"); });
  CHECK(deeper.find("more than 256 levels deep") != std::string::npos);
  CHECK(deeper.size() < 1024);
  // --set a.a.a...=1 with 30,000 parts would build a 30,000-deep tree (its key paths alone
  // O(depth^2) bytes): refused at once, and the message is bounded.
  std::string parts = "solver";
  for (int l = 0; l < 30'000; ++l) parts += ".a";
  const std::string set = ErrorOf([&] { ParseOverride(parts + "=1"); });
  CHECK(set.find("more than 255 parts") != std::string::npos);
  CheckPrintable(set, 2048);
  std::string fine = "solver";
  for (int l = 0; l < 200; ++l) fine += ".a";
  CHECK(ErrorOf([&] { ParseOverride(fine + "=1"); }).empty());
}
