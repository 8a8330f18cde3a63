#include "uavpursuit/rl/train_config.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <sstream>

#include "uavpursuit/common/error.h"
#include "uavpursuit/config/yaml_reader.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/policy/residual.h"
#include "uavpursuit/rl/learned_method.h"

#include <yaml-cpp/yaml.h>

namespace uavpursuit::rl {
namespace {

// The on-policy learned methods, comma-separated.
std::string OnPolicyNames() {
  std::string out;
  for (const policy::MethodInfo* l : policy::MethodRegistry::Global().OfKind(policy::MethodKind::kLearned)) {
    if (l->learned != nullptr && l->learned->OnPolicy()) out += (out.empty() ? "" : ", ") + l->name;
  }
  return out;
}

// Range rules in one place: IsValid and the YAML reader both use them, so a bad value names its key.
struct Rule {
  const char* key;
  double value;
  double lo, hi;
  bool lo_open;
  bool hi_open = false;
};

std::vector<Rule> Rules(const TrainConfig& c) {
  return {
      {"hidden", double(c.net.hidden), 1, 4096, false},
      {"gru_hidden", double(c.net.gru_hidden), 1, 4096, false},
      {"lr_actor", c.lr_actor, 0, 1, true},
      {"lr_critic", c.lr_critic, 0, 1, true},
      {"gamma", c.gamma, 0, 1, false},
      {"tau", c.tau, 0, 1, true},
      {"batch_size", double(c.batch_size), 1, 1 << 20, false},
      {"replay_capacity", double(c.replay_capacity), 1, 1e8, false},
      {"num_envs", double(c.num_envs), 1, 4096, false},
      {"updates_per_step", double(c.updates_per_step), 0, 1000, false},
      {"steps_per_update", double(c.steps_per_update), 1, 1e6, false},
      {"learning_starts", double(c.learning_starts), 0, 1e9, false},
      {"noise_start", c.noise_start, 0, 10, false},
      {"noise_end", c.noise_end, 0, 10, false},
      {"noise_decay_episodes", double(c.noise_decay_episodes), 1, 1e9, false},
      {"critic_warmup_episodes", double(c.critic_warmup_episodes), 0, 1e9, false},
      {"actor_delay", double(c.actor_delay), 1, 1e6, false},
      {"lr_decay", c.lr_decay, 0, 1, true},
      {"lr_decay_episodes", double(c.lr_decay_episodes), 1, 1e9, false},
      {"curriculum.start_fraction", c.curriculum.start_fraction, 0, 1, true},
      {"curriculum.evader_speed_start", c.curriculum.evader_speed_start, 0, 1, true},
      {"curriculum.evader_speed_end", c.curriculum.evader_speed_end, 0, 1.5, true},
      {"curriculum.episodes", double(c.curriculum.episodes), 1, 1e9, false},
      {"curriculum.success_gate", c.curriculum.success_gate, 0, 1, false},
      {"curriculum.gate_window", double(c.curriculum.gate_window), 1, 1e6, false},
      {"grad_clip", c.grad_clip, -1e9, 1e9, false},
      {"reward_scale", c.reward_scale, 0, 1e6, true},
      {"action_l2", c.action_l2, 0, 1e6, false},
      {"residual_scale", c.residual_scale, 0, 10, true},
      {"checkpoint_every_episodes", double(c.checkpoint_every_episodes), 1, 1e9, false},
      {"validation.every_episodes", double(c.validation.every_episodes), 0, 1e9, false},
      {"validation.episodes", double(c.validation.episodes), 1, 1e6, false},
      {"validation.seed", double(c.validation.seed), 0, 2147483647.0, false},
      {"validation.until_success", c.validation.until_success, 0, 1, false},
      {"start_replay.prob", c.start_replay.prob, 0, 1, false, true},
      {"start_replay.capacity", double(c.start_replay.capacity), 1, 1e6, false},
      {"message_dropout", c.message_dropout, 0, 1, false, true},
      {"ppo.rollout_steps", double(c.ppo.rollout_steps), 1, 1e6, false},
      {"ppo.epochs", double(c.ppo.epochs), 1, 1000, false},
      {"ppo.minibatches", double(c.ppo.minibatches), 1, 1e6, false},
      {"ppo.batch_parts", double(c.ppo.batch_parts), 1, 64, false},
      {"ppo.clip", c.ppo.clip, 0, 1, true},
      {"ppo.gae_lambda", c.ppo.gae_lambda, 0, 1, false},
      {"ppo.entropy_coef", c.ppo.entropy_coef, 0, 1e3, false},
      {"ppo.value_coef", c.ppo.value_coef, 0, 1e3, true},
      {"ppo.huber_delta", c.ppo.huber_delta, 0, 1e9, false},
      {"ppo.init_log_std", c.ppo.init_log_std, -10, 2, false},
      {"ppo.log_std_min", c.ppo.log_std_min, -10, 2, false},
      {"ppo.log_std_max", c.ppo.log_std_max, -10, 2, false},
      {"ppo.target_kl", c.ppo.target_kl, 0, 10, false},
      {"ppo.value_warmup_episodes", double(c.ppo.value_warmup_episodes), 0, 1e9, false},
      {"ppo.noise_hold", double(c.ppo.noise_hold), 1, 1e6, false},
  };
}

// The replay learners' own settings, each as a number: read by an on-policy learner's reader but used by
// nothing there, so a value other than the one in force is refused (Read, WithOverrides).
struct ReplayOnlyKey {
  const char* key;
  double (*get)(const TrainConfig&);
  void (*reset)(TrainConfig& c, const TrainConfig& defaults);  ///< back to the default (a stored config)
};
// One entry per key: its name, the value as a number, and setting it back to a default.
#define UAVP_REPLAY_ONLY(field) \
  {#field, [](const TrainConfig& c) { return static_cast<double>(c.field); }, \
   [](TrainConfig& c, const TrainConfig& d) { c.field = d.field; }}
const ReplayOnlyKey kReplayOnly[] = {
    UAVP_REPLAY_ONLY(tau),
    UAVP_REPLAY_ONLY(batch_size),
    UAVP_REPLAY_ONLY(replay_capacity),
    UAVP_REPLAY_ONLY(updates_per_step),
    UAVP_REPLAY_ONLY(steps_per_update),
    UAVP_REPLAY_ONLY(learning_starts),
    UAVP_REPLAY_ONLY(noise_start),
    UAVP_REPLAY_ONLY(noise_end),
    UAVP_REPLAY_ONLY(noise_decay_episodes),
    UAVP_REPLAY_ONLY(critic_warmup_episodes),
    UAVP_REPLAY_ONLY(actor_delay),
    UAVP_REPLAY_ONLY(huber),
    UAVP_REPLAY_ONLY(action_l2),
    UAVP_REPLAY_ONLY(parallel_actor_critic),
    UAVP_REPLAY_ONLY(twin_critic),
};
#undef UAVP_REPLAY_ONLY

std::string ReplayOnlyRule(const std::string& algo) {
  return "a setting of the replay learners, not of " + algo +
         " (an on-policy learner; its own settings are under ppo.)";
}

// The rules that tie keys together for an on-policy learner: (key, value, rule) of the first broken one.
bool OnPolicyBroken(const TrainConfig& c, std::string* key, std::string* value, std::string* rule) {
  if (!IsOnPolicy(c.algo)) return false;
  const std::string learner = c.algo + " is an on-policy learner";
  if (c.overlap_updates) {
    *key = "overlap_updates", *value = "true";
    *rule = "must be false: " + learner + " (overlapped, the envs would act with the pre-update policy for one "
            "more rollout, which is no longer on-policy)";
  } else if (c.parallel_actor_critic) {
    *key = "parallel_actor_critic", *value = "true";
    *rule = "must be false: " + learner + " (its actor and critic already update side by side: ppo.batch_parts)";
  } else if (c.twin_critic) {
    *key = "twin_critic", *value = "true";
    *rule = "must be false: " + learner + " with a state-value critic (clipped double Q is for the replay-based ones)";
  } else if (c.message_dropout != 0) {
    *key = "message_dropout", *value = config::Fmt(c.message_dropout);
    *rule = "must be 0: " + learner + " without message dropout";
  } else if (c.held_message_updates) {
    *key = "held_message_updates", *value = "true";
    *rule = "must be false: " + learner + " (its rollouts already keep the messages each pursuer acted on)";
  } else if (c.ppo.log_std_min >= c.ppo.log_std_max) {
    *key = "ppo.log_std_min", *value = config::Fmt(c.ppo.log_std_min);
    *rule = "must be below ppo.log_std_max (" + config::Fmt(c.ppo.log_std_max) + ")";
  } else if (static_cast<int64_t>(c.num_envs) * c.ppo.rollout_steps < c.ppo.minibatches) {
    *key = "ppo.minibatches", *value = std::to_string(c.ppo.minibatches);
    *rule = "must be <= num_envs x ppo.rollout_steps (" +
            std::to_string(static_cast<int64_t>(c.num_envs) * c.ppo.rollout_steps) + " env steps per rollout)";
  } else {
    return false;
  }
  return true;
}

std::string RangeText(const Rule& r) {
  return std::string("must be in ") + (r.lo_open ? "(" : "[") + config::Fmt(r.lo) + ", " + config::Fmt(r.hi) +
         (r.hi_open ? ")" : "]");
}

bool Broken(const Rule& r) {
  return !std::isfinite(r.value) || (r.hi_open ? r.value >= r.hi : r.value > r.hi) ||
         (r.lo_open ? r.value <= r.lo : r.value < r.lo);
}

// `stored`: a configuration this program wrote (a checkpoint's, a study's resolved one), where a replay learner's
// key of an on-policy learner is set back to its default instead of refused (older versions accepted and
// ignored it, so old runs and studies still continue).
TrainConfig Read(const config::MapReader& m, const std::string& algo_default, bool stored = false) {
  TrainConfig c = DefaultTrainConfig(algo_default);
  std::vector<std::string> learners;
  for (const policy::MethodInfo* l : policy::MethodRegistry::Global().OfKind(policy::MethodKind::kLearned))
    learners.push_back(l->name);
  c.algo = m.Enum("algo", learners, algo_default);
  if (c.algo != algo_default) m.Fail("algo", c.algo, "disagrees with --algo " + algo_default);
  c.net.hidden = m.Int("hidden", c.net.hidden);
  c.net.gru_hidden = m.Int("gru_hidden", c.net.gru_hidden);
  nn::ParseCommLayer(m.Enum("comm_layer", {"bigru", "mean", "none"}, nn::CommLayerName(c.net.comm)), &c.net.comm);
  c.message_dropout = m.Double("message_dropout", c.message_dropout);
  c.held_message_updates = m.Bool("held_message_updates", c.held_message_updates);
  c.lr_actor = m.Double("lr_actor", c.lr_actor);
  c.lr_critic = m.Double("lr_critic", c.lr_critic);
  c.gamma = m.Double("gamma", c.gamma);
  c.tau = m.Double("tau", c.tau);
  c.batch_size = m.Int("batch_size", c.batch_size);
  c.replay_capacity = m.Int("replay_capacity", c.replay_capacity);
  c.num_envs = m.Int("num_envs", c.num_envs);
  c.updates_per_step = m.Int("updates_per_step", c.updates_per_step);
  c.steps_per_update = m.Int("steps_per_update", c.steps_per_update);
  c.learning_starts = m.Int("learning_starts", c.learning_starts);
  c.noise_start = m.Double("noise_start", c.noise_start);
  c.noise_end = m.Double("noise_end", c.noise_end);
  c.noise_decay_episodes = m.Int("noise_decay_episodes", c.noise_decay_episodes);
  c.critic_warmup_episodes = m.Int("critic_warmup_episodes", c.critic_warmup_episodes);
  c.actor_delay = m.Int("actor_delay", c.actor_delay);
  c.lr_decay = m.Double("lr_decay", c.lr_decay);
  c.lr_decay_episodes = m.Int("lr_decay_episodes", c.lr_decay_episodes);
  if (m.Has("curriculum")) {
    const config::MapReader cm = m.Map("curriculum");
    c.curriculum.enabled = cm.Bool("enabled", c.curriculum.enabled);
    c.curriculum.start_fraction = cm.Double("start_fraction", c.curriculum.start_fraction);
    c.curriculum.evader_speed_start = cm.Double("evader_speed_start", c.curriculum.evader_speed_start);
    c.curriculum.evader_speed_end = cm.Double("evader_speed_end", c.curriculum.evader_speed_end);
    c.curriculum.episodes = cm.Int("episodes", c.curriculum.episodes);
    c.curriculum.success_gate = cm.Double("success_gate", c.curriculum.success_gate);
    c.curriculum.gate_window = cm.Int("gate_window", c.curriculum.gate_window);
    cm.CheckNoUnknownKeys();
  }
  c.grad_clip = m.Double("grad_clip", c.grad_clip);
  c.huber = m.Bool("huber", c.huber);
  c.reward_scale = m.Double("reward_scale", c.reward_scale);
  c.action_l2 = m.Double("action_l2", c.action_l2);
  c.checkpoint_every_episodes = m.Int("checkpoint_every_episodes", c.checkpoint_every_episodes);
  c.overlap_updates = m.Bool("overlap_updates", c.overlap_updates);
  c.parallel_actor_critic = m.Bool("parallel_actor_critic", c.parallel_actor_critic);
  c.residual_on_heuristic = m.Bool("residual_on_heuristic", c.residual_on_heuristic);
  c.residual_on_intercept = m.Bool("residual_on_intercept", c.residual_on_intercept);
  if (c.residual_on_heuristic && c.residual_on_intercept)
    m.Fail("residual_on_intercept", "true", "at most one of residual_on_heuristic and residual_on_intercept");
  c.residual_on = m.String("residual_on", c.residual_on);
  if (!c.residual_on.empty()) {
    if (policy::ResidualRuleMethod(c.residual_on) == nullptr)
      m.Fail("residual_on", c.residual_on,
             "a registered rule, with its parameters as in --policy (" +
                 policy::MethodRegistry::Global().Names(policy::MethodKind::kRule) + ")");
    if (c.residual_on_heuristic || c.residual_on_intercept)
      m.Fail("residual_on", c.residual_on,
             "at most one of residual_on, residual_on_heuristic and residual_on_intercept");
  }
  c.residual_scale = m.Double("residual_scale", c.residual_scale);
  c.twin_critic = m.Bool("twin_critic", c.twin_critic);
  if (m.Has("validation")) {
    const config::MapReader vm = m.Map("validation");
    c.validation.every_episodes = vm.Int("every_episodes", c.validation.every_episodes);
    c.validation.episodes = vm.Int("episodes", c.validation.episodes);
    c.validation.seed = vm.Int("seed", c.validation.seed);
    c.validation.until_success = vm.Double("until_success", c.validation.until_success);
    c.validation.scenario = vm.String("scenario", c.validation.scenario);
    // Written back quoted (TrainConfigToYaml): nothing that would need escaping.
    if (c.validation.scenario.find_first_of("\"\\\n\r\t") != std::string::npos)
      vm.Fail("scenario", c.validation.scenario, "a path without quotes, backslashes or control characters");
    vm.CheckNoUnknownKeys();
  }
  if (m.Has("start_replay")) {
    const config::MapReader sm = m.Map("start_replay");
    c.start_replay.prob = sm.Double("prob", c.start_replay.prob);
    c.start_replay.capacity = sm.Int("capacity", c.start_replay.capacity);
    sm.CheckNoUnknownKeys();
  }
  if (m.Has("ppo")) {
    if (!IsOnPolicy(c.algo)) {
      m.Fail("ppo", "{...}", "only for the on-policy learners (" + OnPolicyNames() + "), not " + c.algo);
    }
    const config::MapReader pm = m.Map("ppo");
    c.ppo.rollout_steps = pm.Int("rollout_steps", c.ppo.rollout_steps);
    c.ppo.epochs = pm.Int("epochs", c.ppo.epochs);
    c.ppo.minibatches = pm.Int("minibatches", c.ppo.minibatches);
    c.ppo.batch_parts = pm.Int("batch_parts", c.ppo.batch_parts);
    c.ppo.clip = pm.Double("clip", c.ppo.clip);
    c.ppo.gae_lambda = pm.Double("gae_lambda", c.ppo.gae_lambda);
    c.ppo.entropy_coef = pm.Double("entropy_coef", c.ppo.entropy_coef);
    c.ppo.entropy = pm.Enum("entropy", {"gaussian", "squashed"}, c.ppo.entropy);
    c.ppo.value_coef = pm.Double("value_coef", c.ppo.value_coef);
    c.ppo.clip_value = pm.Bool("clip_value", c.ppo.clip_value);
    c.ppo.huber_delta = pm.Double("huber_delta", c.ppo.huber_delta);
    c.ppo.value_norm = pm.Bool("value_norm", c.ppo.value_norm);
    c.ppo.init_log_std = pm.Double("init_log_std", c.ppo.init_log_std);
    c.ppo.log_std_min = pm.Double("log_std_min", c.ppo.log_std_min);
    c.ppo.log_std_max = pm.Double("log_std_max", c.ppo.log_std_max);
    c.ppo.target_kl = pm.Double("target_kl", c.ppo.target_kl);
    c.ppo.value_warmup_episodes = pm.Int("value_warmup_episodes", c.ppo.value_warmup_episodes);
    c.ppo.noise_hold = pm.Int("noise_hold", c.ppo.noise_hold);
    pm.CheckNoUnknownKeys();
  }
  if (m.Has("reward")) c.reward = env::ReadRewardConfig(m.Map("reward"));
  m.CheckNoUnknownKeys();
  for (const Rule& r : Rules(c)) {
    if (Broken(r)) throw InputError(m.file() + ": " + r.key + " = " + config::Fmt(r.value) + ": " + RangeText(r));
  }
  std::string key, value, rule;
  if (OnPolicyBroken(c, &key, &value, &rule)) throw InputError(m.file() + ": " + key + " = " + value + ": " + rule);
  if (IsOnPolicy(c.algo)) {
    // Read but unused by an on-policy learner: only its default passes (a resolved config carries it).
    const TrainConfig d = DefaultTrainConfig(c.algo);
    for (const ReplayOnlyKey& r : kReplayOnly) {
      if (!m.Has(r.key) || r.get(c) == r.get(d)) continue;
      if (stored) r.reset(c, d);
      else m.Fail(r.key, m.String(r.key), ReplayOnlyRule(c.algo));
    }
  }
  if (c.replay_capacity < c.batch_size) {
    throw InputError(m.file() + ": replay_capacity = " + std::to_string(c.replay_capacity) +
                     ": must be >= batch_size (" + std::to_string(c.batch_size) + ")");
  }
  if (c.validation.until_success > 0 && c.validation.every_episodes <= 0) {
    throw InputError(m.file() + ": validation.until_success = " + config::Fmt(c.validation.until_success) +
                     ": needs validation.every_episodes > 0 (the success rate is measured on the validation episodes)");
  }
  return c;
}

// Shortest of %.15g / %.17g that reads back to the same double (config.yaml stays readable and exact).
struct Num {
  double v;
};
std::ostream& operator<<(std::ostream& os, Num n) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.15g", n.v);
  if (std::strtod(buf, nullptr) != n.v) std::snprintf(buf, sizeof buf, "%.17g", n.v);
  return os << buf;
}

}  // namespace

bool TrainConfig::IsValid(std::string* error) const {
  for (const Rule& r : Rules(*this)) {
    if (Broken(r)) {
      if (error) *error = std::string(r.key) + " = " + config::Fmt(r.value) + ": " + RangeText(r);
      return false;
    }
  }
  const policy::MethodInfo* method = policy::MethodRegistry::Global().Find(algo);
  if (method == nullptr || method->kind != policy::MethodKind::kLearned) {
    if (error) {
      *error = "algo = " + algo + ": must be a learned method (" +
               policy::MethodRegistry::Global().Names(policy::MethodKind::kLearned) + ")";
    }
    return false;
  }
  if (replay_capacity < batch_size) {
    if (error) *error = "replay_capacity: must be >= batch_size";
    return false;
  }
  if (validation.until_success > 0 && validation.every_episodes <= 0) {
    if (error) *error = "validation.until_success: needs validation.every_episodes > 0";
    return false;
  }
  std::string key, value, rule;
  if (OnPolicyBroken(*this, &key, &value, &rule)) {
    if (error) *error = key + " = " + value + ": " + rule;
    return false;
  }
  return reward.IsValid(error);
}

std::string ResidualRuleSpec(const TrainConfig& c) {
  if (c.residual_on_heuristic) return "heuristic";
  if (c.residual_on_intercept) return "intercept";
  return c.residual_on;
}

bool IsOnPolicy(const std::string& algo) {
  const policy::MethodInfo* m = policy::MethodRegistry::Global().Find(algo);
  return m != nullptr && m->learned != nullptr && m->learned->OnPolicy();
}

TrainConfig DefaultTrainConfig(const std::string& algo) { return GetLearnedMethod(algo, "algo").DefaultConfig(); }

TrainConfig TrainCommandConfig(const std::string& algo, const std::string& context) {
  return GetLearnedMethod(algo, context).TrainCommandConfig();
}

TrainConfig WithOverrides(const TrainConfig& base, const std::vector<std::string>& sets) {
  if (sets.empty()) return base;
  YAML::Node root = YAML::Load(TrainConfigToYaml(base));
  for (const std::string& kv : sets) {
    const size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == kv.size())
      throw InputError("--set " + kv + ": expected KEY=VALUE (nested keys with dots: curriculum.enabled=true)");
    const std::string key = kv.substr(0, eq), value = kv.substr(eq + 1);
    // A replay learner's setting on an on-policy learner would be accepted and do nothing (the reverse, ppo.*
    // on a replay learner, is refused by the reader); a value equal to the one in force changes nothing.
    if (IsOnPolicy(base.algo))
      for (const ReplayOnlyKey& r : kReplayOnly) {
        if (key != r.key) continue;
        char* end = nullptr;
        double x = std::strtod(value.c_str(), &end);
        bool read = end == value.c_str() + value.size(), b = false;
        try {
          if (!read && YAML::convert<bool>::decode(YAML::Load(value), b)) x = b ? 1 : 0, read = true;
        } catch (const YAML::Exception&) {
        }
        if (read && x == r.get(base)) break;
        throw InputError("--set " + kv + ": " + key + " is " + ReplayOnlyRule(base.algo));
      }
    std::vector<std::string> parts;
    std::stringstream ks(key);
    for (std::string part; std::getline(ks, part, '.');) {
      if (part.empty()) throw InputError("--set " + kv + ": empty key component");
      parts.push_back(part);
    }
    YAML::Node value_node;
    try {
      value_node = YAML::Load(value);
    } catch (const YAML::Exception&) {
      throw InputError("--set " + kv + ": value is not a YAML scalar");
    }
    // Walk (and create) the nested maps with fresh handles: yaml-cpp's operator= on a Node handle would
    // rebind the handle, so each level is reached from the root.
    std::vector<YAML::Node> path{root};
    for (size_t i = 0; i + 1 < parts.size(); ++i) {
      YAML::Node next = path.back()[parts[i]];
      if (next.IsDefined() && !next.IsMap()) throw InputError("--set " + kv + ": '" + parts[i] + "' is not a map");
      path.push_back(next);
    }
    path.back()[parts.back()] = value_node;
  }
  YAML::Emitter em;
  em << root;
  return ParseTrainConfig(em.c_str(), "--set (config + overrides)", base.algo);
}

std::string TrainConfigAlgo(const std::string& path, const std::string& fallback) {
  const config::MapReader m = config::LoadYamlFile(path);
  std::vector<std::string> learners;
  for (const policy::MethodInfo* l : policy::MethodRegistry::Global().OfKind(policy::MethodKind::kLearned))
    learners.push_back(l->name);
  return m.Enum("algo", learners, fallback);
}

TrainConfig LoadTrainConfig(const std::string& path, const std::string& algo_default) {
  return Read(config::LoadYamlFile(path), algo_default);
}

TrainConfig ParseTrainConfig(const std::string& yaml_text, const std::string& label, const std::string& algo_default) {
  return Read(config::ParseYaml(yaml_text, label), algo_default);
}

std::string TrainConfigToYaml(const TrainConfig& c) {
  std::ostringstream os;
  os << "# Resolved training configuration (every value; `uavpursuit train --config` reads it back).\n";
  os << "algo: " << c.algo << "\n";
  os << "hidden: " << c.net.hidden << "\n";
  os << "gru_hidden: " << c.net.gru_hidden << "\n";
  // The communication keys are written only away from their defaults: the resolved text of every config
  // without them (shipped experiment fixtures, existing run directories) stays byte for byte what it was.
  if (c.net.comm != nn::CommLayer::kBiGru) os << "comm_layer: " << nn::CommLayerName(c.net.comm) << "\n";
  if (c.message_dropout != 0) os << "message_dropout: " << Num{c.message_dropout} << "\n";
  if (c.held_message_updates) os << "held_message_updates: true\n";
  os << "lr_actor: " << Num{c.lr_actor} << "\n";
  os << "lr_critic: " << Num{c.lr_critic} << "\n";
  os << "gamma: " << Num{c.gamma} << "\n";
  os << "tau: " << Num{c.tau} << "\n";
  os << "batch_size: " << c.batch_size << "\n";
  os << "replay_capacity: " << c.replay_capacity << "\n";
  os << "num_envs: " << c.num_envs << "\n";
  os << "updates_per_step: " << c.updates_per_step << "\n";
  os << "steps_per_update: " << c.steps_per_update << "\n";
  os << "learning_starts: " << c.learning_starts << "\n";
  os << "noise_start: " << Num{c.noise_start} << "\n";
  os << "noise_end: " << Num{c.noise_end} << "\n";
  os << "noise_decay_episodes: " << c.noise_decay_episodes << "\n";
  os << "critic_warmup_episodes: " << c.critic_warmup_episodes << "\n";
  os << "actor_delay: " << c.actor_delay << "\n";
  os << "lr_decay: " << Num{c.lr_decay} << "\n";
  os << "lr_decay_episodes: " << c.lr_decay_episodes << "\n";
  os << "curriculum:\n";
  os << "  enabled: " << (c.curriculum.enabled ? "true" : "false") << "\n";
  os << "  start_fraction: " << Num{c.curriculum.start_fraction} << "\n";
  // Only when set, so configs written before the key (and their canonical comparison) are unchanged.
  if (c.curriculum.evader_speed_start != 1.0)
    os << "  evader_speed_start: " << Num{c.curriculum.evader_speed_start} << "\n";
  if (c.curriculum.evader_speed_end != 1.0)
    os << "  evader_speed_end: " << Num{c.curriculum.evader_speed_end} << "\n";
  os << "  episodes: " << c.curriculum.episodes << "\n";
  if (c.curriculum.success_gate != CurriculumConfig{}.success_gate)
    os << "  success_gate: " << Num{c.curriculum.success_gate} << "\n";
  if (c.curriculum.gate_window != CurriculumConfig{}.gate_window)
    os << "  gate_window: " << c.curriculum.gate_window << "\n";
  os << "grad_clip: " << Num{c.grad_clip} << "\n";
  os << "huber: " << (c.huber ? "true" : "false") << "\n";
  os << "reward_scale: " << Num{c.reward_scale} << "\n";
  os << "action_l2: " << Num{c.action_l2} << "\n";
  os << "checkpoint_every_episodes: " << c.checkpoint_every_episodes << "\n";
  os << "overlap_updates: " << (c.overlap_updates ? "true" : "false") << "\n";
  os << "residual_on_heuristic: " << (c.residual_on_heuristic ? "true" : "false") << "\n";
  os << "residual_on_intercept: " << (c.residual_on_intercept ? "true" : "false") << "\n";
  // Only when set, so every config written before the keys reads back as it was written.
  if (!c.residual_on.empty()) os << "residual_on: \"" << c.residual_on << "\"\n";  // ResidualRuleMethod: nothing to escape
  if (c.residual_scale != TrainConfig{}.residual_scale) os << "residual_scale: " << Num{c.residual_scale} << "\n";
  os << "twin_critic: " << (c.twin_critic ? "true" : "false") << "\n";
  if (c.parallel_actor_critic) os << "parallel_actor_critic: true\n";
  os << "validation:\n";
  os << "  every_episodes: " << c.validation.every_episodes << "\n";
  os << "  episodes: " << c.validation.episodes << "\n";
  os << "  seed: " << c.validation.seed << "\n";
  if (c.validation.until_success != 0) os << "  until_success: " << Num{c.validation.until_success} << "\n";
  if (!c.validation.scenario.empty()) os << "  scenario: \"" << c.validation.scenario << "\"\n";
  // Only when on, so every config written before the key reads back as it was written.
  if (c.start_replay.prob > 0) {
    os << "start_replay:\n";
    os << "  prob: " << Num{c.start_replay.prob} << "\n";
    os << "  capacity: " << c.start_replay.capacity << "\n";
  }
  if (IsOnPolicy(c.algo)) {  // the replay-based learners' resolved configs stay as they were
    const PpoConfig& p = c.ppo;
    os << "ppo:\n";
    os << "  rollout_steps: " << p.rollout_steps << "\n";
    os << "  epochs: " << p.epochs << "\n";
    os << "  minibatches: " << p.minibatches << "\n";
    os << "  clip: " << Num{p.clip} << "\n";
    os << "  gae_lambda: " << Num{p.gae_lambda} << "\n";
    os << "  entropy_coef: " << Num{p.entropy_coef} << "\n";
    os << "  value_coef: " << Num{p.value_coef} << "\n";
    os << "  clip_value: " << (p.clip_value ? "true" : "false") << "\n";
    os << "  huber_delta: " << Num{p.huber_delta} << "\n";
    os << "  value_norm: " << (p.value_norm ? "true" : "false") << "\n";
    os << "  init_log_std: " << Num{p.init_log_std} << "\n";
    // Only when set, so configs written before the keys (and their canonical comparison) are unchanged.
    if (p.log_std_min != PpoConfig{}.log_std_min) os << "  log_std_min: " << Num{p.log_std_min} << "\n";
    if (p.log_std_max != PpoConfig{}.log_std_max) os << "  log_std_max: " << Num{p.log_std_max} << "\n";
    if (p.batch_parts != PpoConfig{}.batch_parts) os << "  batch_parts: " << p.batch_parts << "\n";
    if (p.target_kl != PpoConfig{}.target_kl) os << "  target_kl: " << Num{p.target_kl} << "\n";
    if (p.entropy != PpoConfig{}.entropy) os << "  entropy: " << p.entropy << "\n";
    if (p.value_warmup_episodes != PpoConfig{}.value_warmup_episodes)
      os << "  value_warmup_episodes: " << p.value_warmup_episodes << "\n";
    if (p.noise_hold != PpoConfig{}.noise_hold) os << "  noise_hold: " << p.noise_hold << "\n";
  }
  const env::RewardConfig& r = c.reward;
  os << "reward:\n";
  os << "  approach: " << Num{r.approach} << "\n";
  os << "  encircle: " << Num{r.encircle} << "\n";
  os << "  approach_close: " << Num{r.approach_close} << "\n";
  os << "  encircle_range_m: " << Num{r.encircle_range_m} << "\n";
  os << "  capture_team: " << Num{r.capture_team} << "\n";
  os << "  capture_own: " << Num{r.capture_own} << "\n";
  os << "  success: " << Num{r.success} << "\n";
  os << "  collision: " << Num{r.collision} << "\n";
  os << "  crash: " << Num{r.crash} << "\n";
  os << "  time: " << Num{r.time} << "\n";
  os << "  proximity: " << Num{r.proximity} << "\n";
  os << "  proximity_range_m: " << Num{r.proximity_range_m} << "\n";
  os << "  vertical: " << Num{r.vertical} << "\n";
  os << "  encircle_shaping: " << (r.encircle_shaping == env::EncircleShaping::kPotential ? "potential" : "level")
     << "\n";
  // Only when set, so configs written before the key (and their canonical comparison) are unchanged.
  if (r.closing == env::ClosingTarget::kSameTarget) os << "  closing: same_target\n";
  return os.str();
}

std::string CanonicalTrainConfigYaml(const std::string& yaml_text, const std::string& label,
                                     const std::string& algo_default) {
  return TrainConfigToYaml(Read(config::ParseYaml(yaml_text, label), algo_default, /*stored=*/true));
}

}  // namespace uavpursuit::rl
