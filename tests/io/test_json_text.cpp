// The one JSON reader (io/json_text.hpp, issue 10): its limits, checked at their edges.
#include <gtest/gtest.h>

#include <string>

#include "io/json_text.hpp"

namespace {

using auvtune::io::JsonTextError;
using auvtune::io::kMaxJsonDepth;
using auvtune::io::parse_json;
using Kind = JsonTextError::Kind;

std::string Nested(int levels, char open, char close) {
  return std::string(levels, open) + std::string(levels, close);
}

Kind KindOf(const std::string& text) {
  try {
    parse_json(text);
  } catch (const JsonTextError& e) {
    return e.kind();
  }
  ADD_FAILURE() << "accepted: " << text.substr(0, 80);
  return Kind::kSyntax;
}

TEST(JsonText, DepthLimitAtItsEdge) {
  EXPECT_NO_THROW(parse_json(Nested(kMaxJsonDepth, '[', ']')));
  EXPECT_EQ(KindOf(Nested(kMaxJsonDepth + 1, '[', ']')), Kind::kTooDeep);
  // Objects and arrays count alike.
  std::string mixed;
  for (int i = 0; i < kMaxJsonDepth; ++i) mixed += i % 2 ? "[" : "{\"k\":";
  mixed += "1";
  for (int i = kMaxJsonDepth - 1; i >= 0; --i) mixed += i % 2 ? "]" : "}";
  EXPECT_NO_THROW(parse_json(mixed));
  EXPECT_EQ(KindOf("[" + mixed + "]"), Kind::kTooDeep);
  // 100,000 levels (the probe's crash) are refused while parsing, in well under the stack.
  EXPECT_EQ(KindOf(Nested(100000, '[', ']')), Kind::kTooDeep);
  EXPECT_EQ(KindOf(std::string(100000, '[')), Kind::kTooDeep) << "unterminated, too";
  try {
    parse_json(Nested(65, '[', ']'));
  } catch (const JsonTextError& e) {
    EXPECT_STREQ(e.what(), "the JSON nests deeper than 64 levels; valid: at most 64");
  }
  // A limit of its own: 3 levels pass, 4 do not.
  EXPECT_NO_THROW(parse_json(Nested(3, '[', ']'), 3));
  EXPECT_THROW(parse_json(Nested(4, '[', ']'), 3), JsonTextError);
}

TEST(JsonText, DuplicateKeysAtAnyLevel) {
  EXPECT_EQ(KindOf(R"({"a": 1, "a": 2})"), Kind::kDuplicateKey);
  EXPECT_EQ(KindOf(R"({"a": 1, "a": 1})"), Kind::kDuplicateKey) << "even with the same value";
  EXPECT_EQ(KindOf(R"({"x": [{"b": 1, "c": 2, "b": 3}]})"), Kind::kDuplicateKey);
  // The same key in sibling or nested objects is not a duplicate.
  const auto j = parse_json(R"({"a": {"a": 1}, "b": [{"a": 2}, {"a": 3}]})");
  EXPECT_EQ(j["b"][1]["a"], 3);
  try {
    parse_json(R"({"kp": 1, "kp": 2})");
  } catch (const JsonTextError& e) {
    EXPECT_STREQ(e.what(), "the key \"kp\" appears twice in one object; valid: each key once");
  }
}

TEST(JsonText, NulNumbersAndSyntax) {
  // nlohmann stops at a NUL and would ignore the rest.
  EXPECT_EQ(KindOf(std::string("{}\0{\"a\": 1}", 11)), Kind::kSyntax);
  EXPECT_EQ(KindOf(std::string("\"a\0b\"", 5)), Kind::kSyntax);
  EXPECT_EQ(KindOf("[1e400]"), Kind::kNotFinite);
  EXPECT_EQ(KindOf("{\"a\": 1,}"), Kind::kSyntax);
  EXPECT_EQ(KindOf(""), Kind::kSyntax);
  EXPECT_EQ(KindOf("[1] [2]"), Kind::kSyntax);
  EXPECT_DOUBLE_EQ(parse_json("1e308").get<double>(), 1e308);
  // Order of keys is kept (ordered_json), as the config files are written.
  EXPECT_EQ(parse_json(R"({"z": 1, "a": 2})").begin().key(), "z");
}

}  // namespace
