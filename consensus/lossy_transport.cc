#include "consensus/lossy_transport.h"

#include <stdexcept>
#include <string>
#include <utility>

namespace dclipse::consensus {

LossyTransport::LossyTransport(std::unique_ptr<Transport> inner, LossProbabilities loss,
                               std::mt19937_64 rng)
    : inner_(std::move(inner)), loss_(loss), rng_(std::move(rng)) {
  if (inner_ == nullptr) throw std::invalid_argument("LossyTransport: no inner transport");
  for (const auto& [kind, probability] :
       {std::pair{"RMI", loss.rmi}, {"consensus", loss.consensus}}) {
    if (!(probability >= 0.0 && probability <= 1.0)) {
      throw std::invalid_argument(std::string("LossyTransport: the ") + kind +
                                  " loss probability must be in [0, 1], got " +
                                  std::to_string(probability));
    }
  }
}

template <class Message>
Delivery<Message> LossyTransport::Lose(Delivery<Message> delivery, double probability) {
  std::vector<int> arrived;
  arrived.reserve(delivery.receivers.size());
  for (int receiver : delivery.receivers) {
    const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
    if (u < probability) {
      ++lost_;
    } else {
      arrived.push_back(receiver);
    }
  }
  delivery.receivers = std::move(arrived);
  return delivery;
}

Delivery<RmiMessage> LossyTransport::Send(const RmiMessage& message, std::vector<int> receivers) {
  return Lose(inner_->Send(message, std::move(receivers)), loss_.rmi);
}

Delivery<SharedStateMessage> LossyTransport::Send(const SharedStateMessage& message,
                                                  std::vector<int> receivers) {
  return Lose(inner_->Send(message, std::move(receivers)), loss_.consensus);
}

TransportStats LossyTransport::stats() const {
  TransportStats stats = inner_->stats();
  stats.lost += lost_;
  return stats;
}

}  // namespace dclipse::consensus
