#include "lie/inline_vector.h"

#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace dclipse::lie {
namespace {

using Strings = InlineVector<std::string, 2>;

std::vector<std::string> Contents(const Strings& v) { return {v.begin(), v.end()}; }

// Every length from empty through inline to heap holds what was pushed, in
// order, contiguously; the element that crosses the boundary moves the
// inline ones with it.
TEST(InlineVectorTest, HoldsWhatIsPushedAcrossTheInlineCapacity) {
  Strings v;
  std::vector<std::string> want;
  EXPECT_TRUE(v.empty());
  for (int k = 0; k < 6; ++k) {
    const std::string item = "item" + std::to_string(k);
    v.push_back(item);
    want.push_back(item);
    ASSERT_EQ(v.size(), want.size());
    EXPECT_EQ(Contents(v), want);
    EXPECT_EQ(v.front(), want.front());
    EXPECT_EQ(v.back(), want.back());
    EXPECT_EQ(&v[v.size() - 1], v.data() + v.size() - 1);  // contiguous
  }
  v.clear();
  EXPECT_TRUE(v.empty());
  v.push_back("again");
  EXPECT_EQ(Contents(v), std::vector<std::string>{"again"});
}

// Pushing one of its own elements, inline or on the heap, pushes its value.
TEST(InlineVectorTest, PushingAnOwnElementPushesItsValue) {
  Strings v{"a", "b"};
  v.push_back(v[0]);  // at the boundary: the inline elements move to the heap
  v.push_back(v[2]);  // on the heap
  EXPECT_EQ(Contents(v), (std::vector<std::string>{"a", "b", "a", "a"}));
}

// A copy or a move owns its elements: changing or destroying the source
// leaves it as it was, for an inline and a heap length alike; a moved-from
// vector is empty and usable.
TEST(InlineVectorTest, CopiesAndMovesOwnTheirElements) {
  for (const std::vector<std::string>& items :
       {std::vector<std::string>{"x"}, std::vector<std::string>{"x", "y", "z"}}) {
    auto source = std::make_unique<Strings>(items.begin(), items.end());
    const Strings copy = *source;
    Strings moved = std::move(*source);
    EXPECT_TRUE(source->empty());  // and usable again
    source->push_back("again");
    EXPECT_EQ(Contents(*source), std::vector<std::string>{"again"});
    Strings assigned;
    assigned = std::move(*source);
    EXPECT_TRUE(source->empty());
    EXPECT_EQ(Contents(assigned), std::vector<std::string>{"again"});
    source.reset();
    EXPECT_EQ(Contents(copy), items);
    EXPECT_EQ(Contents(moved), items);
    moved[0] = "changed";
    EXPECT_EQ(copy[0], "x");
    EXPECT_EQ(copy, Strings(items.begin(), items.end()));
    EXPECT_NE(copy, moved);
  }
}

TEST(InlineVectorTest, AtThrowsPastTheEnd) {
  const Strings v{"a", "b", "c"};
  EXPECT_EQ(v.at(2), "c");
  try {
    v.at(3);
    FAIL() << "at(3) of 3 elements did not throw";
  } catch (const std::out_of_range& e) {
    EXPECT_STREQ(e.what(), "InlineVector::at: index 3 of 3 elements");
  }
}

}  // namespace
}  // namespace dclipse::lie
