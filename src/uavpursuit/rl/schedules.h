// The phased-optimisation schedules of training: pure functions of the number of finished episodes, so a
// resumed run continues them exactly. Each is a linear ramp clamped at its end value.
#pragma once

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

}  // namespace uavpursuit::rl
