#include "consensus/lossy_transport.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace dclipse::consensus {

double Uniform53(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double DrawDelay(const DelayModel& delay, std::mt19937_64& rng) {
  if (!(delay.mean_s > 0.0)) return 0.0;
  return -delay.mean_s * std::log1p(-Uniform53(rng));
}

void CheckLinkFaults(const LossProbabilities& loss, const DelayModel& delay) {
  for (const auto& [kind, probability] :
       {std::pair{"RMI", loss.rmi}, {"consensus", loss.consensus}}) {
    if (!(probability >= 0.0 && probability <= 1.0)) {
      throw std::invalid_argument(std::string("the ") + kind +
                                  " loss probability must be in [0, 1], got " +
                                  std::to_string(probability));
    }
  }
  if (!(delay.mean_s >= 0.0 && std::isfinite(delay.mean_s))) {
    throw std::invalid_argument("the mean delay must be >= 0, got " + std::to_string(delay.mean_s));
  }
  if (!(delay.deadline_s > 0.0 && std::isfinite(delay.deadline_s))) {
    throw std::invalid_argument("the deadline must be > 0, got " +
                                std::to_string(delay.deadline_s));
  }
}

LossyTransport::LossyTransport(std::unique_ptr<Transport> inner, LossProbabilities loss,
                               std::mt19937_64 rng, DelayModel delay)
    : inner_(std::move(inner)), loss_(loss), delay_(delay), rng_(std::move(rng)) {
  if (inner_ == nullptr) throw std::invalid_argument("LossyTransport: no inner transport");
  try {
    CheckLinkFaults(loss, delay);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("LossyTransport: ") + e.what());
  }
}

template <class Message>
Delivery<Message> LossyTransport::Lose(Delivery<Message> delivery, double probability) {
  std::vector<int> arrived;
  arrived.reserve(delivery.receivers.size());
  for (int receiver : delivery.receivers) {
    if (Uniform53(rng_) < probability || DrawDelay(delay_, rng_) > delay_.deadline_s) {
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
