// SPDX-License-Identifier: BSD-3-Clause
// The streamed result.json writer (formats/json_stream.hpp) against the document it replaces: the
// same bytes as DumpIndented of the same nlohmann document, and numbers with nlohmann's text.

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "ddpd/formats/json_layout.hpp"
#include "ddpd/formats/json_stream.hpp"
#include "ddpd/output/text_sink.hpp"

namespace {

namespace fs = std::filesystem;
using cli::TempDir;

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

TEST_CASE("AppendJsonNumber writes the bytes nlohmann's dump writes, and they read back exactly") {
  std::mt19937_64 bits(17);
  std::vector<double> values = {0.0,
                                -0.0,
                                1.0,
                                -1.0,
                                0.1,
                                1e-5,
                                1e-4,
                                1e15,
                                1e16,
                                1e17,
                                123456789012345678.0,
                                5e-324,
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::epsilon(),
                                0.5011872336272722,
                                1.0 / 3.0};
  for (int i = 0; i < 20000; ++i) {  // random bit patterns: every exponent, every mantissa shape
    const std::uint64_t word = bits();
    double value;
    std::memcpy(&value, &word, sizeof value);
    if (std::isfinite(value)) values.push_back(value);
  }
  std::uniform_real_distribution<double> uniform(-10.0, 10.0);  // the values results hold
  for (int i = 0; i < 20000; ++i) values.push_back(uniform(bits));
  for (double value : values) {
    std::string text;
    ddpd::io::AppendJsonNumber(text, value);
    INFO(text);
    CHECK(text == nlohmann::json(value).dump());
    const double back = std::strtod(text.c_str(), nullptr);
    CHECK(std::memcmp(&back, &value, sizeof value) == 0);  // bit for bit, -0.0 included
  }
  std::string text;
  ddpd::io::AppendJsonNumber(text, std::nan(""));
  CHECK(text == "null");  // as dump() writes a NaN (results refuse them before writing)
}

TEST_CASE("JsonStream lays a document out exactly as DumpIndented does") {
  const std::vector<double> short_list = {1.5, -0.25, 3.0};
  std::vector<double> long_list;
  for (int i = 0; i < 11; ++i) long_list.push_back(0.1 * i);
  // matrix: 2 rows x 3 columns, column-major; rows go out with stride 2
  const std::vector<double> matrix = {1, 2, 3, 4, 5, 6};
  const nlohmann::json small = {
      {"s", "text"}, {"o", nlohmann::json::object()}, {"n", {{"x", 1}, {"y", {1, 2}}}}};

  nlohmann::json document = small;
  document["a_short"] = short_list;
  document["b_long"] = long_list;
  document["c_rows"] = {{1.0, 3.0, 5.0}, {2.0, 4.0, 6.0}};
  document["d_empty"] = nlohmann::json::array();
  document["e_nested"] =
      nlohmann::json::array({nlohmann::json::array({short_list}), nlohmann::json::array(),
                             nlohmann::json::array({nlohmann::json::array()})});
  document["f_long_in_array"] = {long_list};

  TempDir tmp;
  const fs::path path = tmp.path / "streamed.json";
  {
    ddpd::io::TextSink sink(path.string());
    ddpd::io::JsonStream json(sink);
    json.BeginObject();
    json.Key("a_short").Numbers(short_list.data(), 3);
    json.Key("b_long").Numbers(long_list.data(), static_cast<std::ptrdiff_t>(long_list.size()));
    json.Key("c_rows").BeginArray();
    for (int r = 0; r < 2; ++r) json.Numbers(matrix.data() + r, 3, 2);
    json.End();
    json.Key("d_empty").BeginArray();
    json.End();
    json.Key("e_nested").BeginArray();
    json.BeginArray();
    json.Numbers(short_list.data(), 3);
    json.End();
    json.BeginArray();
    json.End();
    json.BeginArray();
    json.Numbers(matrix.data(), 0);  // count 0: "[]"
    json.End();
    json.End();
    json.Key("f_long_in_array").BeginArray();
    json.Numbers(long_list.data(), static_cast<std::ptrdiff_t>(long_list.size()));
    json.End();
    for (const char* key : {"n", "o", "s"}) json.Key(key).Value(small[key]);
    json.End();
    sink.Close();
  }
  CHECK(ReadAll(path) == ddpd::io::DumpIndented(document));
}

TEST_CASE("TextSink writes every chunk of a text larger than its buffer") {
  TempDir tmp;
  const fs::path path = tmp.path / "big.txt";
  std::string expected;
  {
    ddpd::io::TextSink sink(path.string());
    for (int i = 0; i < 50000; ++i) {  // ~0.5 MB: several chunks of kChunkBytes
      const std::string line = std::to_string(i) + "\n";
      sink.text() += line;
      expected += line;
      sink.Chunk();
    }
    sink.Close();
  }
  CHECK(ReadAll(path) == expected);
  CHECK_THROWS_AS(ddpd::io::TextSink((tmp.path / "missing" / "x").string()), std::runtime_error);
}

TEST_CASE("DumpIndented writes every scalar as dump() does") {
  const std::vector<nlohmann::json> scalars = {
      nlohmann::json(0),
      nlohmann::json(-7),
      nlohmann::json(std::numeric_limits<std::int64_t>::min()),
      nlohmann::json(std::numeric_limits<std::uint64_t>::max()),
      nlohmann::json(3.0),
      nlohmann::json(-0.0),
      nlohmann::json(1e-300),
      nlohmann::json(std::nan("")),
      nlohmann::json(true),
      nlohmann::json(false),
      nlohmann::json(nullptr),
      nlohmann::json("a \"quoted\"\n text"),
      nlohmann::json::array(),
      nlohmann::json::object()};
  nlohmann::json row = nlohmann::json::array();
  std::string expected_row = "[";
  for (const auto& value : scalars) {
    INFO(value.dump());
    CHECK(ddpd::io::DumpIndented(value) == value.dump());
    if (value.is_structured()) continue;
    expected_row += (row.empty() ? "" : ", ") + value.dump();
    row.push_back(value);
  }
  CHECK(ddpd::io::DumpIndented(nlohmann::json::array({row})) == "[\n  " + expected_row + "]\n]");
}
