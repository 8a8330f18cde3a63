// The phased-optimisation schedules of training: pure functions of the number of finished episodes, so a
// resumed run continues them exactly. Each is a linear ramp clamped at its end value.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "uavpursuit/report/training_log.h"
#include "uavpursuit/rl/train_config.h"

namespace uavpursuit::rl {

/// a + (b - a) * clamp(frac, 0, 1).
double Lerp(double a, double b, double frac);

/// Gaussian exploration std: noise_start -> noise_end over noise_decay_episodes.
double NoiseSigma(const TrainConfig& cfg, int episodes_done);
/// Factor on both learning rates: 1 -> lr_decay over lr_decay_episodes.
double LrFactor(const TrainConfig& cfg, int episodes_done);
/// Scale of the scenario's init.distance_m: curriculum.start_fraction -> 1 over curriculum.episodes; 1 when
/// the curriculum is off.
double CurriculumScale(const TrainConfig& cfg, int episodes_done);
/// The curriculum's factor on the evader's speeds after `episodes_done` episodes: evader_speed_start ->
/// evader_speed_end over curriculum.episodes (1 when off or both are 1).
double CurriculumSpeedScale(const TrainConfig& cfg, int episodes_done);
/// The episode count the curriculum's ramps read after the training episodes `metrics` (in order): their
/// number, or with curriculum.success_gate > 0 the number of them that ended with the success over the last
/// gate_window episodes (the episode included) at or above the gate. A pure function of the run's metrics,
/// so a resumed run recomputes it exactly.
int CurriculumEpisodes(const TrainConfig& cfg, const std::vector<report::TrainingLogRow>& metrics);
/// Whether the episode metrics[i] advances a success-gated curriculum (CurriculumEpisodes).
bool CurriculumGateOpen(const CurriculumConfig& c, const std::vector<report::TrainingLogRow>& metrics, size_t i);

/// Start replay (StartReplayConfig): records how the training episode from reset seed `seed` ended in `kept`
/// (the failed starts, oldest first: a failure not kept yet is appended, the oldest dropped beyond capacity; a
/// capture drops its start) and returns the start the env's next episode replays, if any: with probability
/// c.prob one of `kept` drawn uniformly, both draws from Rng(draw_seed) (one seed per finished episode).
std::optional<uint64_t> NextStart(const StartReplayConfig& c, uint64_t seed, bool success, uint64_t draw_seed,
                                  std::vector<uint64_t>* kept);

}  // namespace uavpursuit::rl
