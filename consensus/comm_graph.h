// The static communication graph of a team (the paper's G = (V, E), robots
// 1..N) and its fixed schedule: the edges in the order they are cycled
// through, one exchange per exchange slot. It is the protocol's
// configuration (consensus/protocol.h); a simulator or a data set only says
// when the slots are.
//
// Contract: the constructor throws std::invalid_argument naming the edge if
// an edge has an id outside 1..N, is a self-loop or appears twice (in either
// orientation).
#ifndef DCLIPSE_CONSENSUS_COMM_GRAPH_H_
#define DCLIPSE_CONSENSUS_COMM_GRAPH_H_

#include <utility>
#include <vector>

namespace dclipse::consensus {

using Edge = std::pair<int, int>;

class CommGraph {
 public:
  CommGraph(int num_robots, std::vector<Edge> edges);

  // Robot 1 communicates with everyone else (the paper's S1).
  static CommGraph Star(int num_robots);

  int num_robots() const { return num_robots_; }
  // In schedule order.
  const std::vector<Edge>& edges() const { return edges_; }
  bool Connected(int i, int j) const;
  // One-hop neighbours of robot i, ascending.
  std::vector<int> Neighbors(int i) const;
  // Robot i's full state: i and its neighbours, ascending (the paper's X_i).
  std::vector<int> FullState(int i) const;
  // The edge of exchange slot k = 0, 1, ..: the schedule cycled,
  // edges()[k mod |E|]. Throws std::logic_error if the graph has no edge, and
  // std::invalid_argument if k < 0.
  const Edge& EdgeOfSlot(long slot) const;

 private:
  int num_robots_;
  std::vector<Edge> edges_;
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_COMM_GRAPH_H_
