#include "imualign/io/yaml/yaml_util.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace imualign {
namespace {

using ::testing::HasSubstr;

template <class F>
InputError error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError";
  return InputError("no error");
}

const char* kText =
    "a: 1\n"
    "b: 2.5\n"
    "c: text\n"
    "d: [1, 2, 3]\n"
    "e:\n"
    "  f: true\n"
    "  g: x\n"
    "h: .inf\n"
    "i: 99999999999\n";

TEST(YamlUtil, TypedGettersAndLines) {
  const YamlDocument doc = YamlDocument::parse(kText, "k.yaml");
  const YAML::Node& r = doc.root();
  EXPECT_EQ(doc.get_int(r["a"], "a"), 1);
  EXPECT_EQ(doc.get_double(r["a"], "a"), 1.0);
  EXPECT_EQ(doc.get_double(r["b"], "b"), 2.5);
  EXPECT_EQ(doc.get_string(r["c"], "c"), "text");
  EXPECT_EQ(doc.get_vector3(r["d"], "d"), Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(doc.get_bool(r["e"]["f"], "e.f"));
  EXPECT_EQ(doc.get_choice(r["e"]["g"], "e.g", {"x", "y"}), "x");
  EXPECT_EQ(yaml_line(r["d"]), 4);
  EXPECT_EQ(yaml_line(r["e"]["g"]), 7);
  EXPECT_EQ(yaml_line(r["missing"]), 0);
  EXPECT_FALSE(doc.optional(r, "missing").has_value());
  EXPECT_EQ(yaml_line(doc.required(r, "e", "")), 6);
}

TEST(YamlUtil, ErrorsNameFileLineAndExpectation) {
  const YamlDocument doc = YamlDocument::parse(kText, "k.yaml");
  const YAML::Node& r = doc.root();
  InputError e = error_of([&] { doc.get_int(r["b"], "b"); });
  EXPECT_EQ(e.file(), "k.yaml");
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.message(), "b: expected an integer, found '2.5'");
  EXPECT_EQ(std::string(e.what()), "k.yaml:2: b: expected an integer, found '2.5'");
  e = error_of([&] { doc.get_double(r["h"], "h"); });
  EXPECT_EQ(e.message(), "h: expected a number, found '.inf'");
  e = error_of([&] { doc.get_int(r["i"], "i"); });
  EXPECT_THAT(e.message(), HasSubstr("integer out of range"));
  e = error_of([&] { doc.get_double(r["e"], "e"); });
  EXPECT_EQ(e.line(), 6);
  EXPECT_EQ(e.message(), "e: expected a number, found a mapping");
  e = error_of([&] { doc.get_bool(r["c"], "c"); });
  EXPECT_EQ(e.message(), "c: expected true or false, found 'text'");
  e = error_of([&] { doc.get_choice(r["e"]["g"], "e.g", {"y", "z"}); });
  EXPECT_EQ(e.message(), "e.g: expected one of y, z, found 'x'");
  e = error_of([&] { doc.get_vector3(r["a"], "a"); });
  EXPECT_THAT(e.message(), HasSubstr("a: expected a list of three numbers [x, y, z], found '1'"));
  e = error_of([&] { doc.required(r["e"], "q", "e"); });
  EXPECT_EQ(e.line(), 6);
  EXPECT_EQ(e.message(), "missing key 'e.q'");
}

TEST(YamlUtil, CheckKeys) {
  const YamlDocument doc = YamlDocument::parse(kText, "k.yaml");
  EXPECT_NO_THROW(doc.check_keys(doc.root(), {"a", "b", "c", "d", "e", "h", "i"}, ""));
  InputError e = error_of([&] { doc.check_keys(doc.root()["e"], {"f", "gg"}, "e"); });
  EXPECT_EQ(e.line(), 7);
  EXPECT_EQ(e.message(), "unknown key 'g' in e; did you mean 'gg'? allowed keys: f, gg");
  e = error_of([&] { doc.check_keys(doc.root()["e"], {"f", "something_else"}, "e"); });
  EXPECT_EQ(e.line(), 7);
  const YamlDocument dup = YamlDocument::parse("x: 1\ny: 2\nx: 3\n", "d.yaml");
  e = error_of([&] { dup.check_keys(dup.root(), {"x", "y"}, ""); });
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.message(), "duplicate key 'x'");
  e = error_of([&] { doc.check_keys(doc.root()["d"], {"x"}, "d"); });
  EXPECT_THAT(e.message(), HasSubstr("d: expected a mapping of keys to values, found a list"));
}

TEST(YamlUtil, SyntaxErrorHasTheLine) {
  const InputError e = error_of([] { YamlDocument::parse("a: 1\nb: [1, 2\nc: 3\n", "bad.yaml"); });
  EXPECT_EQ(e.file(), "bad.yaml");
  EXPECT_GE(e.line(), 2);
  EXPECT_THAT(e.message(), HasSubstr("invalid YAML"));
}

}  // namespace
}  // namespace imualign
