#include "uavpursuit/env/learned_evader.h"

#include <algorithm>
#include <cmath>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/json_file.h"

namespace uavpursuit::env {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr const char* kFormat = "uavpursuit-evader-v1";
}  // namespace

void EvaderNet::Forward(const double* f, double* a) const {
  const int H = hidden, F = kLearnedEvaderInputs;
  const double* W1 = w.data();
  const double* b1 = W1 + H * F;
  const double* W2 = b1 + H;
  const double* b2 = W2 + kLearnedEvaderOutputs * H;
  double h[256];
  for (int j = 0; j < H; ++j) {
    double z = b1[j];
    for (int i = 0; i < F; ++i) z += W1[j * F + i] * f[i];
    h[j] = std::tanh(z);
  }
  for (int o = 0; o < kLearnedEvaderOutputs; ++o) {
    double z = b2[o];
    for (int j = 0; j < H; ++j) z += W2[o * H + j] * h[j];
    a[o] = std::tanh(z);
  }
}

void LearnedEvaderFeatures(const Scenario& sc, const EnvState& state, int k, double* f) {
  const sim::UavState& e = state.uav[k];
  const double A = sc.arena_half_width_m, H = sc.arena_ceiling_m - sc.altitude_floor_m;
  const double vmax = sc.pursuer_type.max_speed_mps, dscale = 2.0 * sc.init.distance_m.second;
  const double cp = std::cos(e.psi_rad), sp = std::sin(e.psi_rad);
  f[0] = e.x_m / A;
  f[1] = e.y_m / A;
  f[2] = (e.z_m - sc.altitude_floor_m) / H;
  f[3] = e.v_mps / vmax;
  f[4] = e.gamma_rad / sc.evader_type.max_gamma_rad;
  f[5] = cp;
  f[6] = sp;
  // The nearest live pursuers, in order of distance (ties: lower index).
  int idx[PursuitEnv::kMaxUavs];
  double dist[PursuitEnv::kMaxUavs];
  int n = 0;
  for (int i = 0; i < sc.num_pursuers; ++i) {
    if (state.status[i] != Status::kActive) continue;
    const sim::UavState& p = state.uav[i];
    const double dx = p.x_m - e.x_m, dy = p.y_m - e.y_m, dz = p.z_m - e.z_m;
    dist[n] = std::sqrt(dx * dx + dy * dy + dz * dz);
    idx[n++] = i;
  }
  const double cg = std::cos(e.gamma_rad), sg = std::sin(e.gamma_rad);
  const double ve[3] = {e.v_mps * cg * cp, e.v_mps * cg * sp, e.v_mps * sg};
  for (int q = 0; q < kLearnedEvaderThreats; ++q) {
    double* b = f + kLearnedEvaderOwn + q * kLearnedEvaderThreatBlock;
    // Selection of the q-th nearest among the remaining (n is small).
    int best = -1;
    for (int r = q; r < n; ++r)
      if (best < 0 || dist[r] < dist[best] || (dist[r] == dist[best] && idx[r] < idx[best])) best = r;
    if (best < 0) {
      std::fill(b, b + kLearnedEvaderThreatBlock, 0.0);
      continue;
    }
    std::swap(idx[q], idx[best]);
    std::swap(dist[q], dist[best]);
    const sim::UavState& p = state.uav[idx[q]];
    const double rx = p.x_m - e.x_m, ry = p.y_m - e.y_m, rz = p.z_m - e.z_m, d = dist[q];
    const double inv = d > 1e-9 ? 1.0 / d : 0.0;
    const double pcg = std::cos(p.gamma_rad);
    const double wx = p.v_mps * pcg * std::cos(p.psi_rad) - ve[0], wy = p.v_mps * pcg * std::sin(p.psi_rad) - ve[1];
    const double wz = p.v_mps * std::sin(p.gamma_rad) - ve[2];
    b[0] = (cp * rx + sp * ry) * inv;
    b[1] = (-sp * rx + cp * ry) * inv;
    b[2] = rz * inv;
    b[3] = d / dscale;
    b[4] = (cp * wx + sp * wy) / vmax;
    b[5] = (-sp * wx + cp * wy) / vmax;
    b[6] = wz / vmax;
    b[7] = 1.0;
  }
}

sim::AutopilotCommand LearnedEvader::Command(const Scenario& sc, const EnvState& state, int k, int* level) const {
  UAVP_CHECK(sc.evader_net != nullptr);
  // The table's command gives the level (for the records); heading, climb and speed are the net's, the
  // overload cap the type's.
  sim::AutopilotCommand c = EvaderCommand(sc, state, k, level);
  double f[kLearnedEvaderInputs], a[kLearnedEvaderOutputs];
  LearnedEvaderFeatures(sc, state, k, f);
  sc.evader_net->Forward(f, a);
  const sim::UavState& e = state.uav[k];
  // Away from the nearest live pursuer (the first threat block's line of sight, in the heading frame), turned.
  double away = e.psi_rad;
  const double* t0 = f + kLearnedEvaderOwn;
  if (t0[7] > 0 && (t0[0] != 0 || t0[1] != 0)) away = e.psi_rad + std::atan2(-t0[1], -t0[0]);
  const double psi = away + a[0] * kPi;
  double hx = std::cos(psi), hy = std::sin(psi);
  BlendInsideArena(sc, e, &hx, &hy);
  const double gamma = LimitGammaNearFloorAndCeiling(sc, e, a[1] * 0.9 * sc.evader_type.max_gamma_rad);
  const double cg = std::cos(gamma);
  c.dx = cg * hx;
  c.dy = cg * hy;
  c.dz = std::sin(gamma);
  const sim::UavType t = ScaledEvaderType(sc, state.draw);
  c.speed_mps = t.min_speed_mps + 0.5 * (a[2] + 1.0) * (t.max_speed_mps - t.min_speed_mps);
  c.max_nz = t.max_nz;
  return c;
}

EvaderNet LoadEvaderFile(const std::string& path, EvaderFileInfo* info) {
  const nlohmann::json j = ReadJsonFile(path, /*warn_if_unchecked=*/true);
  auto fail = [&](const std::string& key, const std::string& rule) -> void {
    throw InputError(path + ": " + key + ": " + rule);
  };
  if (!j.is_object()) fail("(root)", "an evader file is a JSON object");
  if (!j.contains("format") || j["format"] != kFormat)
    fail("format", std::string("must be \"") + kFormat + "\" (an evader file written by `uavpursuit train-evader`)");
  EvaderNet net;
  if (!j.contains("features") || !j["features"].is_number_integer() || j["features"].get<int>() != kLearnedEvaderInputs)
    fail("features", "must be " + std::to_string(kLearnedEvaderInputs) + " (the learned evader's input layout v1)");
  if (!j.contains("hidden") || !j["hidden"].is_number_integer()) fail("hidden", "must be an integer");
  net.hidden = j["hidden"].get<int>();
  if (net.hidden < 1 || net.hidden > 256) fail("hidden", "must be in [1, 256]");
  if (!j.contains("weights") || !j["weights"].is_array()) fail("weights", "must be an array of numbers");
  const size_t n = static_cast<size_t>(EvaderNet::NumWeights(net.hidden));
  if (j["weights"].size() != n)
    fail("weights", "must hold " + std::to_string(n) + " numbers for hidden = " + std::to_string(net.hidden) +
                        ", holds " + std::to_string(j["weights"].size()));
  net.w.reserve(n);
  for (const auto& x : j["weights"]) {
    if (!x.is_number()) fail("weights", "must be numbers");
    const double v = x.get<double>();
    if (!std::isfinite(v) || std::fabs(v) > 1e6) fail("weights", "must be finite numbers of magnitude <= 1e6");
    net.w.push_back(v);
  }
  if (info != nullptr) {
    auto str = [&](const char* key) { return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : ""; };
    info->trained_on = str("trained_on");
    info->trained_against = str("trained_against");
    info->command = str("command");
    info->revision = str("revision");
  }
  return net;
}

void SaveEvaderFile(const std::string& path, const EvaderNet& net, const EvaderFileInfo& info) {
  UAVP_CHECK(static_cast<int>(net.w.size()) == EvaderNet::NumWeights(net.hidden));
  nlohmann::json j;
  j["format"] = kFormat;
  j["features"] = kLearnedEvaderInputs;
  j["hidden"] = net.hidden;
  j["weights"] = net.w;
  j["trained_on"] = info.trained_on;
  j["trained_against"] = info.trained_against;
  j["command"] = info.command;
  j["revision"] = info.revision;
  WriteChecksummedJsonFile(path, j);
}

}  // namespace uavpursuit::env
