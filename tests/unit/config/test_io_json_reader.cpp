// SPDX-License-Identifier: BSD-3-Clause
// io/json_reader: the strict JSON parse of the weights and policy files. Positions are checked
// against a hand-written document whose lines and columns can be counted by eye.

#include <catch2/catch.hpp>
#include <string>

#include "ddpd/config/config_error.hpp"
#include "ddpd/formats/json_reader.hpp"

using namespace ddpd::io;

namespace {

// The single issue of a rejected text.
ConfigIssue RejectionOf(const std::string& text) {
  try {
    ParseJsonDocument(text, "f.json");
  } catch (const ConfigError& e) {
    REQUIRE(e.issues().size() == 1);
    return e.issues()[0];
  }
  FAIL("the text was accepted: " << text);
  return {};
}

const std::string kText =
    "{\n"                                 // line 1
    "  \"a\": 1,\n"                       // line 2: a's value at column 8
    "  \"b\": {\"c\": [10, [20, 30]],\n"  // line 3: b at 8, b.c at 14, [0] at 15, [1] at 19, [1][1]
                                          // at 24
    "         \"d\": \"x\"},\n"           // line 4: b.d at 15
    "  \"e\": [{\"f\": null}, true]\n"    // line 5: e at 8, e[0] at 9, e[0].f at 15, e[1] at 22
    "}\n";

}  // namespace

TEST_CASE("json reader: the same DOM as nlohmann, and the line:column of any value") {
  const JsonDocument d = ParseJsonDocument(kText, "f.json");
  CHECK(d.root == nlohmann::json::parse(kText));
  CHECK(d.Locate("a") == "f.json:2:8");
  CHECK(d.Locate("b") == "f.json:3:8");
  CHECK(d.Locate("b.c") == "f.json:3:14");
  CHECK(d.Locate("b.c[0]") == "f.json:3:15");
  CHECK(d.Locate("b.c[1]") == "f.json:3:19");
  CHECK(d.Locate("b.c[1][1]") == "f.json:3:24");
  CHECK(d.Locate("b.d") == "f.json:4:15");
  CHECK(d.Locate("e") == "f.json:5:8");
  CHECK(d.Locate("e[0]") == "f.json:5:9");
  CHECK(d.Locate("e[0].f") == "f.json:5:15");
  CHECK(d.Locate("e[1]") == "f.json:5:22");
  // Not in the document: the nearest enclosing value; the root is the file itself.
  CHECK(d.Locate("b.c[1][7]") == "f.json:3:19");
  CHECK(d.Locate("b.missing") == "f.json:3:8");
  CHECK(d.Locate("missing") == "f.json");
  CHECK(d.Locate("") == "f.json");
}

TEST_CASE("json reader: a repeated key is an error at the repeat, with the line of the first") {
  const ConfigIssue top = RejectionOf("{\n  \"a\": 1,\n  \"a\": 2\n}\n");
  CHECK(top.location == "f.json:3:3");
  CHECK(top.key == "a");
  CHECK(top.message == "duplicate key (first at line 2)");

  const ConfigIssue nested = RejectionOf("{\"x\": [0, {\"k\": 1,\n \"k\": 1}]}");
  CHECK(nested.location == "f.json:2:2");
  CHECK(nested.key == "x[1].k");
  CHECK(nested.message == "duplicate key (first at line 1)");

  // The same key in different objects is fine.
  CHECK_NOTHROW(ParseJsonDocument(
      "{\"a\": {\"k\": 1}, \"b\": {\"k\": 2}, \"c\": [{\"k\": 1}, {\"k\": 2}]}", "f.json"));
}

TEST_CASE("json reader: a syntax error is at line:column, with the key path being read") {
  const ConfigIssue comma = RejectionOf("{\n  \"a\": [1, 2,, 3]\n}");
  CHECK(comma.location == "f.json:2:14");  // the second comma
  CHECK(comma.key == "a[2]");
  CHECK_THAT(comma.message, Catch::StartsWith("not valid JSON: syntax error while parsing value"));
  CHECK_THAT(comma.message, !Catch::Contains("json.exception"));

  const ConfigIssue truncated = RejectionOf("{\"a\": {\"b\": [1,\n");
  CHECK(truncated.location == "f.json:2:1");  // the end of the text
  CHECK(truncated.key == "a.b[1]");
  CHECK_THAT(truncated.message, Catch::Contains("unexpected end of input"));

  const ConfigIssue overflow = RejectionOf("{\"a\": [0,\n    1e999]}");
  CHECK(overflow.location == "f.json:2:5");  // the start of the number
  CHECK(overflow.key == "a[1]");
  CHECK_THAT(overflow.message, Catch::Contains("number overflow"));

  CHECK(RejectionOf("").location == "f.json:1:1");
}

TEST_CASE(
    "json reader: nesting is bounded at kMaxJsonDepth levels, refused where the limit is passed") {
  const auto nested = [](std::size_t depth) {
    return std::string(depth, '[') + std::string(depth, ']');
  };
  CHECK_NOTHROW(ParseJsonDocument(nested(kMaxJsonDepth), "f.json"));
  const ConfigIssue list = RejectionOf(nested(kMaxJsonDepth + 1));
  CHECK(list.location == "f.json:1:" + std::to_string(kMaxJsonDepth + 1));
  CHECK(list.message ==
        "expected at most 256 levels of nested lists and objects, found a list opening level 257");

  // Deep enough to have crashed nlohmann's recursive copy, and to need gigabytes of key paths:
  // the parse stops at level 257, long before either.
  const ConfigIssue deep_list = RejectionOf(nested(1'000'000));
  CHECK(deep_list.location == "f.json:1:257");
  std::string object;
  for (int i = 0; i < 30'000; ++i) object += "{\"k\": ";
  object += "1" + std::string(30'000, '}');
  const ConfigIssue deep_object = RejectionOf("\n" + object);
  CHECK(deep_object.location == "f.json:2:" + std::to_string(256 * 6 + 1));
  CHECK_THAT(deep_object.key, Catch::StartsWith("k.k.k.k") && Catch::EndsWith("..."));
  CHECK(
      deep_object.message ==
      "expected at most 256 levels of nested lists and objects, found an object opening level 257");
}
