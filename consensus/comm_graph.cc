#include "consensus/comm_graph.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace dclipse::consensus {
namespace {

std::string Name(const Edge& e) {
  return "(" + std::to_string(e.first) + ", " + std::to_string(e.second) + ")";
}

}  // namespace

CommGraph::CommGraph(int num_robots, std::vector<Edge> edges)
    : num_robots_(num_robots), edges_(std::move(edges)) {
  if (num_robots < 1) {
    throw std::invalid_argument("CommGraph: num_robots must be >= 1, got " +
                                std::to_string(num_robots));
  }
  for (size_t k = 0; k < edges_.size(); ++k) {
    const Edge& e = edges_[k];
    if (e.first < 1 || e.first > num_robots || e.second < 1 || e.second > num_robots) {
      throw std::invalid_argument("CommGraph: edge " + Name(e) + " names a robot outside 1.." +
                                  std::to_string(num_robots));
    }
    if (e.first == e.second) throw std::invalid_argument("CommGraph: self-loop " + Name(e));
    for (size_t l = 0; l < k; ++l) {
      const Edge& f = edges_[l];
      if ((f.first == e.first && f.second == e.second) ||
          (f.first == e.second && f.second == e.first)) {
        throw std::invalid_argument("CommGraph: edge " + Name(e) + " appears twice");
      }
    }
  }
}

CommGraph CommGraph::Star(int num_robots) {
  std::vector<Edge> edges;
  for (int j = 2; j <= num_robots; ++j) edges.emplace_back(1, j);
  return CommGraph(num_robots, std::move(edges));
}

bool CommGraph::Connected(int i, int j) const {
  return std::any_of(edges_.begin(), edges_.end(), [i, j](const Edge& e) {
    return (e.first == i && e.second == j) || (e.first == j && e.second == i);
  });
}

std::vector<int> CommGraph::Neighbors(int i) const {
  std::vector<int> neighbors;
  for (const Edge& e : edges_) {
    if (e.first == i) neighbors.push_back(e.second);
    if (e.second == i) neighbors.push_back(e.first);
  }
  std::sort(neighbors.begin(), neighbors.end());
  return neighbors;
}

std::vector<int> CommGraph::FullState(int i) const {
  std::vector<int> robots = Neighbors(i);
  robots.push_back(i);
  std::sort(robots.begin(), robots.end());
  return robots;
}

const Edge& CommGraph::EdgeOfSlot(long slot) const {
  if (edges_.empty()) throw std::logic_error("CommGraph: no edge to schedule");
  if (slot < 0) {
    throw std::invalid_argument("CommGraph: exchange slot " + std::to_string(slot) +
                                " is negative");
  }
  return edges_[static_cast<size_t>(slot) % edges_.size()];
}

}  // namespace dclipse::consensus
