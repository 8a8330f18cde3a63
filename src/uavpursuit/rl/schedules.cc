#include "uavpursuit/rl/schedules.h"

#include <algorithm>

#include "uavpursuit/common/rng.h"

namespace uavpursuit::rl {

double Lerp(double a, double b, double frac) { return a + (b - a) * std::min(1.0, std::max(0.0, frac)); }

double NoiseSigma(const TrainConfig& cfg, int episodes_done) {
  return Lerp(cfg.noise_start, cfg.noise_end, static_cast<double>(episodes_done) / cfg.noise_decay_episodes);
}

double LrFactor(const TrainConfig& cfg, int episodes_done) {
  return Lerp(1.0, cfg.lr_decay, static_cast<double>(episodes_done) / cfg.lr_decay_episodes);
}

double CurriculumScale(const TrainConfig& cfg, int episodes_done) {
  if (!cfg.curriculum.enabled) return 1.0;
  return Lerp(cfg.curriculum.start_fraction, 1.0, static_cast<double>(episodes_done) / cfg.curriculum.episodes);
}

double CurriculumSpeedScale(const TrainConfig& cfg, int episodes_done) {
  const CurriculumConfig& c = cfg.curriculum;
  if (!c.enabled || (c.evader_speed_start == 1.0 && c.evader_speed_end == 1.0)) return 1.0;
  return Lerp(c.evader_speed_start, c.evader_speed_end, static_cast<double>(episodes_done) / c.episodes);
}

bool CurriculumGateOpen(const CurriculumConfig& c, const std::vector<report::TrainingLogRow>& metrics, size_t i) {
  const size_t w = static_cast<size_t>(std::max(1, c.gate_window));
  const size_t lo = i + 1 >= w ? i + 1 - w : 0;
  int won = 0;
  for (size_t k = lo; k <= i; ++k) won += metrics[k].success ? 1 : 0;
  return won >= c.success_gate * static_cast<double>(i + 1 - lo);
}

int CurriculumEpisodes(const TrainConfig& cfg, const std::vector<report::TrainingLogRow>& metrics) {
  if (cfg.curriculum.success_gate <= 0) return static_cast<int>(metrics.size());
  int n = 0;
  for (size_t i = 0; i < metrics.size(); ++i) n += CurriculumGateOpen(cfg.curriculum, metrics, i) ? 1 : 0;
  return n;
}

std::optional<uint64_t> NextStart(const StartReplayConfig& c, uint64_t seed, bool success, uint64_t draw_seed,
                                  std::vector<uint64_t>* kept) {
  const auto it = std::find(kept->begin(), kept->end(), seed);
  if (success) {
    if (it != kept->end()) kept->erase(it);
  } else if (it == kept->end()) {
    kept->push_back(seed);
    if (static_cast<int>(kept->size()) > c.capacity) kept->erase(kept->begin());
  }
  if (kept->empty()) return std::nullopt;
  Rng draw(draw_seed);
  if (draw.Uniform() >= c.prob) return std::nullopt;
  return (*kept)[draw.Below(kept->size())];
}

}  // namespace uavpursuit::rl
