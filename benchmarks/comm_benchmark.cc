// The DDS transport's cost on the loopback interface (comm/loopback.xml,
// selected here unless CYCLONEDDS_URI is set): one send of a consensus
// message, the pair shared state of S1 (two SE(2) poses, 260 bytes), from
// robot 1 to the other N - 1 robots of a team of N nodes in this process
// (partner and listeners), until every node has taken it, for N = 3 and 17,
// beside the in-process bus. items_per_second is the number of sends per
// second. The round trip between two processes: comm_roundtrip.cc.
#include <cstdlib>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "benchmarks/shared_state_messages.h"
#include "comm/dds_transport.h"
#include "consensus/bus.h"

namespace dclipse::comm {
namespace {

using benchmarks::PairSharedState;

template <class Transport>
void SendToTeam(benchmark::State& state, Transport& transport) {
  const int n = static_cast<int>(state.range(0));
  std::vector<int> receivers;
  for (int r = 2; r <= n; ++r) receivers.push_back(r);
  const consensus::SharedStateMessage message = PairSharedState();
  for (auto _ : state) {
    benchmark::DoNotOptimize(transport.Send(message, receivers));
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_DdsSharedStateSend(benchmark::State& state) {
  std::vector<int> robots;
  for (int r = 1; r <= state.range(0); ++r) robots.push_back(r);
  DdsTransport dds(robots);
  SendToTeam(state, dds);
  state.counters["lost"] = static_cast<double>(dds.stats().lost);
}
BENCHMARK(BM_DdsSharedStateSend)->Arg(3)->Arg(17)->Unit(benchmark::kMicrosecond);

void BM_BusSharedStateSend(benchmark::State& state) {
  consensus::MessageBus bus;
  SendToTeam(state, bus);
}
BENCHMARK(BM_BusSharedStateSend)->Arg(3)->Arg(17)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace dclipse::comm

int main(int argc, char** argv) {
  setenv("CYCLONEDDS_URI", DCLIPSE_DDS_LOOPBACK_URI, /*overwrite=*/0);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
