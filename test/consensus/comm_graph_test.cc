// The communication graph: full states of the paper's scenarios, the
// schedule's slots, and bad edges.
#include "consensus/comm_graph.h"

#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace dclipse::consensus {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Pair;

TEST(CommGraphTest, FullStatesOfThePapersLoopGraph) {
  const CommGraph graph(4, {{1, 2}, {1, 3}, {1, 4}, {2, 4}, {3, 4}});  // S2
  // The paper's Fig. 1: full states 1-4, {1, 2, 4}, {1, 3, 4}, 1-4.
  EXPECT_THAT(graph.FullState(1), ElementsAre(1, 2, 3, 4));
  EXPECT_THAT(graph.FullState(2), ElementsAre(1, 2, 4));
  EXPECT_THAT(graph.FullState(3), ElementsAre(1, 3, 4));
  EXPECT_THAT(graph.FullState(4), ElementsAre(1, 2, 3, 4));
  EXPECT_THAT(graph.Neighbors(2), ElementsAre(1, 4));
  EXPECT_TRUE(graph.Connected(4, 2));
  EXPECT_FALSE(graph.Connected(2, 3));
}

TEST(CommGraphTest, StarConnectsRobotOneWithEveryOther) {
  const CommGraph star = CommGraph::Star(4);
  EXPECT_THAT(star.edges(), ElementsAre(Pair(1, 2), Pair(1, 3), Pair(1, 4)));
  EXPECT_THAT(star.FullState(3), ElementsAre(1, 3));
}

TEST(CommGraphTest, SlotsCycleThroughTheScheduleInOrder) {
  const CommGraph graph(4, {{1, 2}, {1, 3}, {1, 4}, {2, 4}, {3, 4}});
  const std::vector<Edge> expected = {{1, 2}, {1, 3}, {1, 4}, {2, 4}, {3, 4}, {1, 2}, {1, 3}};
  for (long k = 0; k < static_cast<long>(expected.size()); ++k) {
    EXPECT_EQ(graph.EdgeOfSlot(k), expected[static_cast<size_t>(k)]) << "slot " << k;
  }
  EXPECT_THROW(graph.EdgeOfSlot(-1), std::invalid_argument);
  EXPECT_THROW(CommGraph(3, {}).EdgeOfSlot(0), std::logic_error);
}

TEST(CommGraphTest, BadEdgesAreRejectedNamingTheEdge) {
  const auto message = [](int n, std::vector<Edge> edges) {
    try {
      CommGraph(n, std::move(edges));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_THAT(message(3, {{1, 2}, {2, 1}}), HasSubstr("(2, 1) appears twice"));
  EXPECT_THAT(message(3, {{1, 5}}), HasSubstr("(1, 5) names a robot outside 1..3"));
  EXPECT_THAT(message(3, {{2, 2}}), HasSubstr("self-loop (2, 2)"));
  EXPECT_THAT(message(0, {}), HasSubstr("num_robots"));
}

}  // namespace
}  // namespace dclipse::consensus
