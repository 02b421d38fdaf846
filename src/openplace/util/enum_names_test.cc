#include "openplace/util/enum_names.h"

#include <gtest/gtest.h>

namespace openplace {
namespace {

enum class Fruit { kApple, kPear, kPlum, kUnnamed };
constexpr EnumName<Fruit> kFruitNames[] = {{Fruit::kApple, "apple"}, {Fruit::kPear, "pear"}, {Fruit::kPlum, "plum"}};

TEST(EnumNames, NamesAndValuesRoundTrip) {
  for (const auto& entry : kFruitNames) {
    EXPECT_EQ(ParseEnumName<Fruit>(kFruitNames, entry.name, "fruit"), entry.value);
    EXPECT_EQ(NameOfEnum<Fruit>(kFruitNames, entry.value), entry.name);
  }
  EXPECT_EQ(NameOfEnum<Fruit>(kFruitNames, Fruit::kUnnamed), "?");
  EXPECT_EQ(NameOfEnum<Fruit>(kFruitNames, Fruit::kUnnamed, "none"), "none");
  EXPECT_EQ(FindEnumName<Fruit>(kFruitNames, "pear"), Fruit::kPear);
  EXPECT_FALSE(FindEnumName<Fruit>(kFruitNames, "Pear").has_value());  // names are exact
}

TEST(EnumNames, AnUnknownNameIsAnErrorThatListsTheKnownOnes) {
  try {
    ParseEnumName<Fruit>(kFruitNames, "kiwi", "fruit");
    FAIL() << "kiwi was accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "unknown fruit 'kiwi' (apple, pear or plum)");
  }
  EXPECT_EQ(ListEnumNames<Fruit>(std::span(kFruitNames, 1)), "apple");
  EXPECT_EQ(ListEnumNames<Fruit>(std::span(kFruitNames, 2)), "apple or pear");
}

}  // namespace
}  // namespace openplace
